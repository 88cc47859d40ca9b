//! `omninav._core`: the OmniWheel environment for Python, the Rust half of the `omninav`
//! package (its Gymnasium classes are in `python/omninav/`).
//!
//! This crate owns the boundary: configs found on disk or among the bundled ones and
//! overridden from Python keyword arguments, one environment (`Env`) and a vector of them
//! stepped in one call with the GIL released (`VecEnv`, Gymnasium's next-step autoreset),
//! numpy arrays in and out, every error raised as a Python exception with the Rust side's
//! message, and the map rendered as an RGB array ([`render`]).
//!
//! It wraps the env crate only: no learning, no burn. The numbers are the Rust
//! environment's own; nothing here changes a step.

mod configs;
mod render;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use numpy::{PyUntypedArrayMethods, ndarray::Array3};
use omninav_env::{
    ACTION_DIM, Env as _, EnvError, OmniWheel, OmniWheelConfig, RewardTerms, StepInfo,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;

pyo3::create_exception!(
    _core,
    ConfigError,
    PyValueError,
    "A configuration that cannot be used: the message names the file, line and field."
);

/// An environment error as the Python exception a caller expects: a bad action is a
/// `ValueError`, stepping a finished episode a `RuntimeError`, a bad scenario or config a
/// `ConfigError`.
fn env_err(e: EnvError) -> PyErr {
    match e {
        EnvError::ActionSize { .. } | EnvError::NonFiniteAction { .. } => {
            PyValueError::new_err(e.to_string())
        }
        EnvError::EpisodeOver => PyRuntimeError::new_err(e.to_string()),
        EnvError::Config(_) | EnvError::Scenario(_) | EnvError::World(_) => {
            ConfigError::new_err(e.to_string())
        }
    }
}

/// The config at `path` with `overrides` (a JSON object of sections, e.g.
/// `{"episode": {"max_steps": 300}}`) merged in, checked as a whole.
fn load_config(path: &str, overrides: Option<&str>) -> PyResult<OmniWheelConfig> {
    let file = configs::resolve(path).map_err(ConfigError::new_err)?;
    let config = OmniWheelConfig::load(&file).map_err(|e| ConfigError::new_err(e.to_string()))?;
    let Some(text) = overrides else {
        return Ok(config);
    };
    let err = |m: String| ConfigError::new_err(format!("overrides of {path}: {m}"));
    let patch: serde_json::Value = serde_json::from_str(text).map_err(|e| err(e.to_string()))?;
    if !patch.is_object() {
        return Err(err(
            "expected keyword arguments naming config sections".into()
        ));
    }
    let mut value = serde_json::to_value(&config).map_err(|e| err(e.to_string()))?;
    merge(&mut value, patch);
    let merged: OmniWheelConfig = serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        err(format!("field `{field}`: {}", e.into_inner()))
    })?;
    merged.validate().map_err(|e| err(e.to_string()))?;
    Ok(merged)
}

/// Recursive object merge: `patch`'s keys replace or descend into `base`'s.
fn merge(base: &mut serde_json::Value, patch: serde_json::Value) {
    match (base, patch) {
        (serde_json::Value::Object(b), serde_json::Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    // Unknown keys stay in, so that deserialising names them.
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// A step's info as a Python dict: every reward term, the events and the counters. Kept
/// flat and small: Stable-Baselines3 deep-copies every info of every step.
fn info_dict<'py>(py: Python<'py>, i: &StepInfo, target: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = &i.terms;
    // Interned keys (one Python string each for the process): building this dict is
    // most of a step's cost from Python.
    d.set_item(intern!(py, "attraction"), t.attraction)?;
    d.set_item(intern!(py, "repulsion"), t.repulsion)?;
    d.set_item(intern!(py, "dynamic"), t.dynamic)?;
    d.set_item(intern!(py, "heading"), t.heading)?;
    d.set_item(intern!(py, "smoothness"), t.smoothness)?;
    d.set_item(intern!(py, "yaw"), t.yaw)?;
    d.set_item(intern!(py, "time"), t.time)?;
    d.set_item(intern!(py, "event"), t.event)?;
    d.set_item(intern!(py, "step"), i.step)?;
    d.set_item(intern!(py, "targets_reached"), i.targets_reached)?;
    d.set_item(intern!(py, "target_index"), target)?;
    d.set_item(
        intern!(py, "target_reached"),
        i.events.target_reached.is_some(),
    )?;
    d.set_item(intern!(py, "collision"), i.events.collision)?;
    d.set_item(intern!(py, "collisions"), i.collisions)?;
    d.set_item(intern!(py, "contact_steps"), i.contact_steps)?;
    let success = i.success();
    d.set_item(intern!(py, "success"), success)?;
    // The key Stable-Baselines3 reads for its success-rate log.
    d.set_item(intern!(py, "is_success"), success)?;
    d.set_item(intern!(py, "clearance"), i.clearance)?;
    d.set_item(intern!(py, "pose"), (i.pose.x, i.pose.y, i.pose.theta))?;
    d.set_item(intern!(py, "episode_return"), i.episode_return)?;
    Ok(d)
}

/// An action from Python: any 1-D sequence of numbers; its length is checked by the
/// environment, which names what it expected.
fn action_of(action: &Bound<'_, PyAny>) -> PyResult<Vec<f32>> {
    if let Ok(a) = action.cast::<numpy::PyArray1<f32>>() {
        return Ok(a.readonly().as_slice()?.to_vec());
    }
    if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().iter().map(|x| *x as f32).collect());
    }
    if let Ok(a) = action.extract::<Vec<f32>>() {
        return Ok(a);
    }
    let shape = action
        .getattr("shape")
        .map(|s| s.to_string())
        .unwrap_or_else(|_| action.get_type().to_string());
    Err(PyValueError::new_err(format!(
        "action must be a 1-D sequence of {ACTION_DIM} numbers, got {shape}"
    )))
}

/// One OmniWheel environment.
#[pyclass(module = "omninav._core")]
struct Env {
    env: OmniWheel,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (config, overrides=None))]
    fn new(config: &str, overrides: Option<&str>) -> PyResult<Self> {
        let config = load_config(config, overrides)?;
        Ok(Self {
            env: OmniWheel::new(config).map_err(env_err)?,
        })
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.env.observation_dim()
    }

    #[getter]
    fn action_dim(&self) -> usize {
        ACTION_DIM
    }

    /// The resolved config as JSON (every section, after overrides).
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(self.env.config()).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The current scenario's name (a generated one names its seed).
    #[getter]
    fn scenario_name(&self) -> String {
        self.env.scenario().name.clone()
    }

    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let (obs, info) = self.env.reset(seed).map_err(env_err)?;
        let info = info_dict(py, &info, self.env.current_target())?;
        Ok((PyArray1::from_vec(py, obs), info))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let a = action_of(action)?;
        let s = self.env.step(&a).map_err(env_err)?;
        let info = info_dict(py, &s.info, self.env.current_target())?;
        Ok((
            PyArray1::from_vec(py, s.observation),
            s.reward as f64,
            s.terminated,
            s.truncated,
            info,
        ))
    }

    /// The map seen from above, `(height, width, 3)` uint8.
    #[pyo3(signature = (width=480, height=480))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        rgb_array(py, &self.env, width, height)
    }
}

fn rgb_array<'py>(
    py: Python<'py>,
    env: &OmniWheel,
    width: u32,
    height: u32,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    let px = render::render(env, width, height);
    let a = Array3::from_shape_vec((height as usize, width as usize, 3), px)
        .map_err(|_| PyValueError::new_err(format!("cannot render a {width}×{height} image")))?;
    Ok(a.into_pyarray(py))
}

/// One environment's part of a [`VecEnv`] step: reset it if its episode ended in the
/// previous call (next-step autoreset), else step it.
fn step_one(
    env: &mut OmniWheel,
    ended: &mut bool,
    action: &[f32],
) -> Result<(Vec<f32>, Slot), EnvError> {
    if *ended {
        let (o, info) = env.reset(None)?;
        *ended = false;
        return Ok((o, Slot::reset(info)));
    }
    let s = env.step(action)?;
    *ended = s.terminated || s.truncated;
    Ok((
        s.observation,
        Slot {
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            info: s.info,
        },
    ))
}

/// What one environment of a [`VecEnv`] did in one call.
struct Slot {
    reward: f32,
    terminated: bool,
    truncated: bool,
    info: StepInfo,
}

impl Slot {
    /// An environment just reset: no reward, the episode running.
    fn reset(info: StepInfo) -> Self {
        Self {
            reward: 0.0,
            terminated: false,
            truncated: false,
            info,
        }
    }
}

/// `num_envs` environments stepped together, Gymnasium's next-step autoreset: an
/// environment whose episode ended in one call is reset in the next (its action then
/// ignored, reward 0, neither terminated nor truncated), from its own seed stream.
#[pyclass(module = "omninav._core")]
struct VecEnv {
    envs: Vec<OmniWheel>,
    ended: Vec<bool>,
    obs_dim: usize,
    /// Step the environments on rayon's pool (identical results either way).
    parallel: bool,
}

impl VecEnv {
    /// The batch's arrays and infos from the slots: each info key an `[N]` array (the
    /// reward terms one `[N, 8]` array `terms`; then `step`, `targets_reached`,
    /// `collisions`, `success`, `episode_return`), with Gymnasium's `_key` masks, all true
    /// because every environment reports every key. Fewer keys than a single env's info:
    /// each costs an array per step.
    #[allow(clippy::type_complexity)]
    fn outputs<'py>(
        &self,
        py: Python<'py>,
        obs: Vec<f32>,
        slots: &[Slot],
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = slots.len();
        let obs = Array2::from_shape_vec((n, self.obs_dim), obs)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py);
        let col = |f: &dyn Fn(&Slot) -> f32| slots.iter().map(f).collect::<Vec<f32>>();
        let flags = |f: &dyn Fn(&Slot) -> bool| slots.iter().map(f).collect::<Vec<bool>>();
        let rewards: Vec<f64> = slots.iter().map(|s| s.reward as f64).collect();
        let infos = PyDict::new(py);
        let all = PyArray1::from_vec(py, vec![true; n]);
        let mut terms = Vec::with_capacity(n * 8);
        for s in slots {
            terms.extend_from_slice(&s.info.terms.values());
        }
        let terms = Array2::from_shape_vec((n, 8), terms)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        infos.set_item(intern!(py, "terms"), terms.into_pyarray(py))?;
        let ints = |f: &dyn Fn(&Slot) -> i64| slots.iter().map(f).collect::<Vec<i64>>();
        let step = PyArray1::from_vec(py, ints(&|s| s.info.step as i64));
        let reached = PyArray1::from_vec(py, ints(&|s| s.info.targets_reached as i64));
        let collisions = PyArray1::from_vec(py, ints(&|s| s.info.collisions as i64));
        let success = PyArray1::from_vec(py, flags(&|s| s.info.success()));
        let ret = PyArray1::from_vec(py, col(&|s| s.info.episode_return));
        // Interned keys: the vector step is a few microseconds of Python objects on top of
        // the environments' own, and key strings are a good part of them.
        infos.set_item(intern!(py, "step"), step)?;
        infos.set_item(intern!(py, "targets_reached"), reached)?;
        infos.set_item(intern!(py, "collisions"), collisions)?;
        infos.set_item(intern!(py, "success"), success)?;
        infos.set_item(intern!(py, "episode_return"), ret)?;
        for mask in [
            intern!(py, "_terms"),
            intern!(py, "_step"),
            intern!(py, "_targets_reached"),
            intern!(py, "_collisions"),
            intern!(py, "_success"),
            intern!(py, "_episode_return"),
        ] {
            infos.set_item(mask, &all)?;
        }
        Ok((
            obs,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, flags(&|s| s.terminated)),
            PyArray1::from_vec(py, flags(&|s| s.truncated)),
            infos,
        ))
    }
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (config, num_envs, overrides=None, parallel=true))]
    fn new(
        config: &str,
        num_envs: usize,
        overrides: Option<&str>,
        parallel: bool,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let config = load_config(config, overrides)?;
        let envs = (0..num_envs)
            .map(|_| OmniWheel::new(config.clone()).map_err(env_err))
            .collect::<PyResult<Vec<_>>>()?;
        let obs_dim = envs[0].observation_dim();
        Ok(Self {
            ended: vec![false; num_envs],
            envs,
            obs_dim,
            parallel,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Resets every environment; `seeds` gives each its own (Gymnasium's `seed + i`
    /// convention is applied by the Python class), `None` continues each one's stream.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        if let Some(s) = &seeds
            && s.len() != self.envs.len()
        {
            return Err(PyValueError::new_err(format!(
                "{} seeds for {} environments",
                s.len(),
                self.envs.len()
            )));
        }
        let n = self.envs.len();
        let dim = self.obs_dim;
        let envs = &mut self.envs;
        let result = py.detach(move || -> Result<(Vec<f32>, Vec<Slot>), EnvError> {
            let mut obs = Vec::with_capacity(n * dim);
            let mut slots = Vec::with_capacity(n);
            for (i, env) in envs.iter_mut().enumerate() {
                let (o, info) = env.reset(seeds.as_ref().map(|s| s[i]))?;
                obs.extend_from_slice(&o);
                slots.push(Slot::reset(info));
            }
            Ok((obs, slots))
        });
        let (obs, slots) = result.map_err(env_err)?;
        self.ended.iter_mut().for_each(|e| *e = false);
        let (obs, _, _, _, infos) = self.outputs(py, obs, &slots)?;
        Ok((obs, infos))
    }

    /// Steps every environment with its row of `actions` (`[num_envs, 3]`, float32).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.envs.len();
        // A float32 array is read in place; anything else array-like is converted once.
        let a = numpy::PyArrayLike2::<f32, numpy::AllowTypeChange>::extract(actions.as_borrowed())
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "actions must be a [{n}, {ACTION_DIM}] array of numbers"
                ))
            })?;
        let shape = a.shape();
        if shape != [n, ACTION_DIM] {
            return Err(PyValueError::new_err(format!(
                "actions have shape {shape:?}, expected [{n}, {ACTION_DIM}]"
            )));
        }
        let actions: Vec<f32> = a.as_array().iter().copied().collect();
        let dim = self.obs_dim;
        let parallel = self.parallel;
        let (envs, ended) = (&mut self.envs, &mut self.ended);
        let result = py.detach(move || -> Result<(Vec<f32>, Vec<Slot>), EnvError> {
            // Each environment's step reads and writes only its own state, so the threads
            // change where a step runs, never what it computes.
            let run = |first: usize, envs: &mut [OmniWheel], ended: &mut [bool]| {
                envs.iter_mut()
                    .zip(ended.iter_mut())
                    .enumerate()
                    .map(|(k, (env, ended))| {
                        let i = first + k;
                        step_one(env, ended, &actions[i * ACTION_DIM..(i + 1) * ACTION_DIM])
                    })
                    .collect::<Result<Vec<_>, EnvError>>()
            };
            let done = if parallel && n > 1 {
                // The calling thread steps the first half while one pool thread steps the
                // second: a par_iter from outside the pool would hand both halves to pool
                // threads and wait for them to wake, which costs what it saves here (a
                // step is about two microseconds).
                let half = n / 2;
                let (envs_a, envs_b) = envs.split_at_mut(half);
                let (ended_a, ended_b) = ended.split_at_mut(half);
                let mut second = None;
                let first = rayon::in_place_scope(|scope| {
                    scope.spawn(|_| second = Some(run(half, envs_b, ended_b)));
                    run(0, envs_a, ended_a)
                });
                let mut done = first?;
                done.extend(second.expect("the scope joined its task")?);
                done
            } else {
                run(0, envs, ended)?
            };
            let mut obs = Vec::with_capacity(n * dim);
            let mut slots = Vec::with_capacity(n);
            for (o, slot) in done {
                obs.extend_from_slice(&o);
                slots.push(slot);
            }
            Ok((obs, slots))
        });
        let (obs, slots) = result.map_err(env_err)?;
        self.outputs(py, obs, &slots)
    }

    /// Environment `index`'s map, `(height, width, 3)` uint8.
    #[pyo3(signature = (index=0, width=480, height=480))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let env = self.envs.get(index).ok_or_else(|| {
            PyValueError::new_err(format!("no environment {index} of {}", self.envs.len()))
        })?;
        rgb_array(py, env, width, height)
    }
}

/// The names of the configs bundled into the module.
#[pyfunction]
fn bundled_configs() -> Vec<&'static str> {
    configs::names()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(bundled_configs, m)?)?;
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("REWARD_TERMS", RewardTerms::NAMES.to_vec())?;
    Ok(())
}
