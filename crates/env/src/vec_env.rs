//! N environment copies stepped together, with automatic reset.

use crate::interface::{Env, EnvError, Snapshot};
use rayon::prelude::*;

/// A well-mixed seed for copy `index` of a run seeded with `base` (SplitMix64), so
/// neighbouring copies get unrelated RNG streams.
pub fn derive_seed(base: u64, index: u64) -> u64 {
    let mut z = base.wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(index.wrapping_add(1)));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

struct Slot<E: Env> {
    env: E,
    observation: Vec<f32>,
    reward: f32,
    terminated: bool,
    truncated: bool,
    final_observation: Option<Vec<f32>>,
    info: Option<E::Info>,
}

impl<E: Env> Slot<E> {
    fn step(&mut self, action: &[f32]) -> Result<(), EnvError> {
        let s = self.env.step(action)?;
        self.reward = s.reward;
        self.terminated = s.terminated;
        self.truncated = s.truncated;
        self.info = Some(s.info);
        if s.terminated || s.truncated {
            self.final_observation = Some(s.observation);
            let (obs, _) = self.env.reset(None)?;
            self.observation = obs;
        } else {
            self.final_observation = None;
            self.observation = s.observation;
        }
        Ok(())
    }
}

/// N copies of an environment. After [`VecEnv::step`], copies whose episode ended have
/// already been reset: [`VecEnv::observations`] holds the new episode's first
/// observation and [`VecEnv::final_observation`] the last one of the ended episode
/// (for bootstrapping a truncation).
///
/// Copy `i` is seeded with `derive_seed(seed, i)` and then follows its own RNG
/// stream, so results are identical whether copies are stepped serially or in
/// parallel, on any number of threads.
pub struct VecEnv<E: Env> {
    slots: Vec<Slot<E>>,
    obs_dim: usize,
    act_dim: usize,
    parallel: bool,
    observations: Vec<f32>,
}

impl<E: Env + Send> VecEnv<E>
where
    E::Info: Send,
{
    /// Resets every copy and returns the vectorised environment.
    pub fn new(envs: Vec<E>, seed: u64) -> Result<Self, EnvError> {
        assert!(!envs.is_empty(), "VecEnv needs at least one environment");
        let obs_dim = envs[0].observation_dim();
        let act_dim = envs[0].action_dim();
        let mut slots = Vec::with_capacity(envs.len());
        for (i, mut env) in envs.into_iter().enumerate() {
            let (observation, info) = env.reset(Some(derive_seed(seed, i as u64)))?;
            slots.push(Slot {
                env,
                observation,
                reward: 0.0,
                terminated: false,
                truncated: false,
                final_observation: None,
                info: Some(info),
            });
        }
        let mut v = Self {
            slots,
            obs_dim,
            act_dim,
            parallel: false,
            observations: Vec::new(),
        };
        v.gather();
        Ok(v)
    }

    /// Steps copies on rayon's thread pool. Results do not change, only speed.
    pub fn with_parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn action_dim(&self) -> usize {
        self.act_dim
    }

    /// Steps every copy with its slice of `actions` (`len() × action_dim()`, row-major).
    pub fn step(&mut self, actions: &[f32]) -> Result<(), EnvError> {
        if actions.len() != self.slots.len() * self.act_dim {
            return Err(EnvError::ActionSize {
                expected: self.slots.len() * self.act_dim,
                got: actions.len(),
            });
        }
        let d = self.act_dim;
        if self.parallel {
            self.slots
                .par_iter_mut()
                .zip(actions.par_chunks(d))
                .try_for_each(|(s, a)| s.step(a))?;
        } else {
            for (s, a) in self.slots.iter_mut().zip(actions.chunks(d)) {
                s.step(a)?;
            }
        }
        self.gather();
        Ok(())
    }

    fn gather(&mut self) {
        self.observations.clear();
        for s in &self.slots {
            self.observations.extend_from_slice(&s.observation);
        }
    }

    /// Current observations, `len() × observation_dim()`, row-major.
    pub fn observations(&self) -> &[f32] {
        &self.observations
    }

    pub fn reward(&self, i: usize) -> f32 {
        self.slots[i].reward
    }

    pub fn rewards(&self) -> Vec<f32> {
        self.slots.iter().map(|s| s.reward).collect()
    }

    pub fn terminated(&self, i: usize) -> bool {
        self.slots[i].terminated
    }

    pub fn truncated(&self, i: usize) -> bool {
        self.slots[i].truncated
    }

    /// The last observation of the episode copy `i` ended in the latest step.
    pub fn final_observation(&self, i: usize) -> Option<&[f32]> {
        self.slots[i].final_observation.as_deref()
    }

    /// The info of copy `i`'s latest step (of the ended episode's last step when it
    /// just ended).
    pub fn info(&self, i: usize) -> &E::Info {
        self.slots[i].info.as_ref().expect("info is set at reset")
    }

    pub fn env(&self, i: usize) -> &E {
        &self.slots[i].env
    }
}

/// A saved [`VecEnv`]: every copy's state and current observation.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct VecEnvState<S> {
    pub envs: Vec<S>,
    pub observations: Vec<Vec<f32>>,
}

impl<E: Env + Snapshot + Send> VecEnv<E>
where
    E::Info: Send,
{
    pub fn snapshot(&self) -> VecEnvState<E::State> {
        VecEnvState {
            envs: self.slots.iter().map(|s| s.env.snapshot()).collect(),
            observations: self.slots.iter().map(|s| s.observation.clone()).collect(),
        }
    }

    /// Restores a snapshot taken from a `VecEnv` of the same size and config.
    pub fn restore(&mut self, state: VecEnvState<E::State>) -> Result<(), EnvError> {
        if state.envs.len() != self.slots.len() || state.observations.len() != self.slots.len() {
            return Err(EnvError::ActionSize {
                expected: self.slots.len(),
                got: state.envs.len(),
            });
        }
        for ((slot, env), obs) in self
            .slots
            .iter_mut()
            .zip(state.envs)
            .zip(state.observations)
        {
            slot.env.restore(env)?;
            slot.observation = obs;
            slot.final_observation = None;
        }
        self.gather();
        Ok(())
    }
}
