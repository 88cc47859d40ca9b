//! The paper's experiments (SPEC §8) as commands: what they share.
//!
//! Every experiment reads one profile (`configs/experiments/<profile>.ron`), trains or
//! reuses the learned policies under `<out>/policies/<profile>/`, scores every planner
//! with the one harness on the same seeded episodes, and writes
//! `<out>/<experiment>/<profile>/` with CSV, figures, `report.md` and — last, so that
//! its presence means the folder is complete — `summary.json`.
//!
//! Work is kept, not redone: a policy whose checkpoint is complete and whose config is
//! unchanged is reused (a partial one is resumed), each evaluation's records are cached
//! under `work/` keyed by everything they depend on (planner, model-file hash, resolved
//! environment config, seeds), and an experiment whose summary.json records the same
//! inputs and whose files all exist is skipped.

pub mod ablation;
pub mod compare;
pub mod dynamic;
pub mod profile;
pub mod protocol;
pub mod sweep;

use crate::plot;
use crate::runner::{self, ActionsArg, Planner, PolicyRef};
use anyhow::Context;
use omninav_agent::{ActionMode, Backend, TrainConfig};
use omninav_env::OmniWheelConfig;
use omninav_env::config::load_ron;
use omninav_env::harness::{EpisodeRecord, Stat, Summary, TrajectoryStep, evaluate};
use omninav_env::{Env, OmniWheel};
use omninav_world::{Part, Scenario};
use profile::Profile;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::cell::{Cell, RefCell};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileName {
    /// Seconds: checks the pipeline (tests, CI).
    Smoke,
    /// Minutes per experiment on 2 cores.
    Quick,
    /// The paper's budgets (hours).
    Paper,
}

/// Flags every experiment command takes.
#[derive(Clone, Debug, clap::Args)]
pub struct ExperimentArgs {
    /// Budget profile: configs/experiments/<profile>.ron.
    #[arg(long, value_enum, default_value = "quick")]
    pub profile: ProfileName,
    /// A profile file of your own instead; outputs are named after its file stem.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Training seeds per learned policy (overrides the profile's `seeds`).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Results root: <out>/<experiment>/<profile>/ and <out>/policies/<profile>/
    /// [default: the workspace's results/, whatever the current directory].
    #[arg(long, default_value_os_t = default_results())]
    pub out: PathBuf,
    /// CPU backend for the policies: flex (default) or ndarray (needs `--features ndarray`).
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// Train the policies again even when complete ones exist.
    #[arg(long)]
    pub retrain: bool,
    /// Rewrite an experiment's figures, tables and report even when its folder is
    /// complete (evaluations whose inputs are unchanged still come from work/).
    #[arg(long)]
    pub force: bool,
    /// Evaluation threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Score the learned policies with their mean action or with sampled actions
    /// (overrides the profile's `policy_actions`). Sampled results go to
    /// `<out>/<experiment>/<profile>-sampled/`; the policies are the same.
    #[arg(long, value_enum)]
    pub actions: Option<ActionsArg>,
}

/// The project's root folder, wherever the command runs from.
pub fn repo_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.canonicalize().unwrap_or(root)
}

/// The default results root: `<workspace>/results`.
pub fn default_results() -> PathBuf {
    repo_root().join("results")
}

/// The project's `configs/` folder.
pub fn configs_dir() -> PathBuf {
    repo_root().join("configs")
}

/// `p` relative to the project root when it lies inside it, so that reports written
/// on one machine read the same on another.
pub fn shown(p: &Path) -> String {
    let abs = p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    abs.strip_prefix(repo_root())
        .map(Path::to_path_buf)
        .unwrap_or(abs)
        .display()
        .to_string()
}

pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The two learned policies of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Agent {
    Ppo,
    PpoGru,
}

impl Agent {
    pub fn label(self) -> &'static str {
        match self {
            Agent::Ppo => "PPO",
            Agent::PpoGru => "PPO-GRU",
        }
    }

    pub fn slug(self) -> &'static str {
        match self {
            Agent::Ppo => "ppo",
            Agent::PpoGru => "ppo-gru",
        }
    }
}

/// What a policy folder on disk holds, against the config and environment wanted.
struct Found {
    /// It has a readable state.json.
    started: bool,
    same_config: bool,
    same_env: bool,
    /// Trained to the config's total steps.
    complete: bool,
}

impl Found {
    fn read(state: &Path, env_file: &Path, config: &TrainConfig, env: &OmniWheelConfig) -> Self {
        // Compared as values, not as text: a field added to a config struct since the
        // policy was trained reads back with its default and must not force retraining.
        // (Plain `ron::from_str`: the file is ron's own output, newtype variants wrapped.)
        let same_env = std::fs::read_to_string(env_file)
            .ok()
            .and_then(|t| ron::from_str::<OmniWheelConfig>(&t).ok())
            .is_some_and(|e| e == *env);
        let head: Option<Value> = std::fs::read(state)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok());
        let same_config = head.as_ref().is_some_and(|h| {
            serde_json::from_value::<TrainConfig>(h["config"].clone()).is_ok_and(|c| c == *config)
        });
        let complete = head
            .as_ref()
            .is_some_and(|h| h["steps"].as_u64().unwrap_or(0) >= config.total_steps);
        Self {
            started: head.is_some(),
            same_config,
            same_env,
            complete,
        }
    }
}

/// One trained policy of one seed, with the folder its training wrote.
#[derive(Clone, Debug)]
pub struct Trained {
    pub train_seed: u64,
    pub dir: PathBuf,
    pub policy: PolicyRef,
}

impl Trained {
    pub fn planner(&self) -> Planner {
        Planner::Policy(self.policy.clone())
    }
}

/// What an experiment run knows: the profile, where things go, which policies exist.
pub struct Ctx {
    pub args: ExperimentArgs,
    pub profile: Profile,
    pub profile_path: PathBuf,
    pub profile_name: String,
    pub jobs: usize,
    /// Policy folders already (re)trained by this process, so `--retrain` under
    /// `reproduce` trains each once and the later experiments reuse it.
    retrained: RefCell<HashSet<PathBuf>>,
    /// Seconds of evaluation behind the current experiment's numbers, cached or not, so
    /// that a report rebuilt from cached episodes still says what its numbers cost.
    work_s: Cell<f64>,
}

impl Ctx {
    pub fn new(args: &ExperimentArgs) -> anyhow::Result<Self> {
        if !args.backend.available() {
            anyhow::bail!(
                "backend {:?} is not compiled in: run with `cargo run --release -p xtask --features {} -- ...`",
                args.backend,
                args.backend.feature()
            );
        }
        let (profile_path, profile_name) = match &args.config {
            Some(p) => (
                p.clone(),
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "custom".into()),
            ),
            None => {
                let name = format!("{:?}", args.profile).to_lowercase();
                (configs_dir().join(format!("experiments/{name}.ron")), name)
            }
        };
        let mut profile = Profile::load(&profile_path)?;
        if let Some(s) = args.seeds {
            anyhow::ensure!(s >= 1, "--seeds must be at least 1");
            profile.seeds = s;
        }
        if let Some(a) = args.actions {
            profile.policy_actions = a.into();
        }
        Ok(Self {
            args: args.clone(),
            profile,
            profile_path,
            profile_name,
            jobs: args.jobs.unwrap_or_else(default_jobs).max(1),
            retrained: RefCell::new(HashSet::new()),
            work_s: Cell::new(0.0),
        })
    }

    /// A path named in the profile, relative to the profile file.
    pub fn resolve(&self, rel: &str) -> PathBuf {
        self.profile_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(rel)
    }

    /// An environment file named in the profile, with the profile's step cap applied.
    pub fn env(&self, rel: &str) -> anyhow::Result<OmniWheelConfig> {
        let mut c = OmniWheelConfig::load(&self.resolve(rel))?;
        if let Some(m) = self.profile.max_steps {
            c.episode.max_steps = c.episode.max_steps.min(m);
        }
        Ok(c)
    }

    pub fn baseline<T: DeserializeOwned>(&self, rel: &str) -> anyhow::Result<T> {
        Ok(load_ron(&self.resolve(rel))?)
    }

    pub fn apf(&self) -> anyhow::Result<Planner> {
        Ok(Planner::Apf(self.baseline(&self.profile.baselines.apf)?))
    }

    pub fn astar(&self) -> anyhow::Result<Planner> {
        Ok(Planner::AStar(
            self.baseline(&self.profile.baselines.astar)?,
        ))
    }

    pub fn dwa(&self) -> anyhow::Result<Planner> {
        Ok(Planner::Dwa(self.baseline(&self.profile.baselines.dwa)?))
    }

    pub fn out_dir(&self, experiment: &str) -> PathBuf {
        self.args.out.join(experiment).join(self.results_name())
    }

    /// The name of this run's result folders: the profile's, with `-sampled` when the
    /// learned policies are scored with sampled actions, so the two protocols' results
    /// never overwrite each other.
    pub fn results_name(&self) -> String {
        match self.profile.policy_actions {
            ActionMode::Mean => self.profile_name.clone(),
            ActionMode::Sampled => format!("{}-sampled", self.profile_name),
        }
    }

    /// Episode seeds `first_seed .. first_seed + n`, the same for every planner.
    pub fn seeds(&self, n: u64) -> Vec<u64> {
        (0..n).map(|k| self.profile.first_seed + k).collect()
    }

    /// The trained policies of `agent`, one per training seed, training or resuming
    /// whatever is missing.
    pub fn policies(&self, agent: Agent) -> anyhow::Result<Vec<Trained>> {
        (0..self.profile.seeds)
            .map(|k| self.policy(agent, k))
            .collect()
    }

    /// Records that `dir` is retrained by this process; false when it already was.
    pub fn mark_retrained(&self, dir: &Path) -> bool {
        self.retrained.borrow_mut().insert(dir.to_path_buf())
    }

    fn policy(&self, agent: Agent, k: usize) -> anyhow::Result<Trained> {
        let rel = match agent {
            Agent::Ppo => &self.profile.policies.ppo,
            Agent::PpoGru => &self.profile.policies.ppo_gru,
        };
        let cfg_path = self.resolve(rel);
        let mut config = TrainConfig::load(&cfg_path)?;
        config.seed += k as u64;
        let env_config = OmniWheelConfig::load(&config.env_path(&cfg_path))?;
        let dir = self
            .args
            .out
            .join("policies")
            .join(&self.profile_name)
            .join(format!("{}-seed{}", agent.slug(), config.seed));
        if self.args.retrain && self.mark_retrained(&dir) && dir.exists() {
            std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
        }
        let checkpoint = dir.join("checkpoint");
        let state = omninav_agent::train::checkpoint_to_read(&checkpoint).join("state.json");
        let found = Found::read(&state, &dir.join("env.ron"), &config, &env_config);
        let (same_config, same_env, complete, head) = (
            found.same_config,
            found.same_env,
            found.complete,
            found.started,
        );
        let seed = config.seed;
        let label = format!("{} seed {seed}", agent.label());
        let own_complete = same_config && same_env && complete;
        if !own_complete
            && !self.args.retrain
            && let Some(shipped) = self.shipped(agent, &config, &env_config)
        {
            println!(
                "{label}: reusing the pretrained policy shipped in {} (no training; --retrain trains it here)",
                shown(&shipped)
            );
            return Ok(Trained {
                train_seed: seed,
                dir: shipped.clone(),
                policy: PolicyRef::open(&shipped, Some(agent.label()))?
                    .with_actions(self.profile.policy_actions),
            });
        }
        if own_complete {
            println!("{label}: reusing the complete policy in {}", dir.display());
        } else {
            let resume = same_config && same_env;
            if !resume && dir.exists() {
                // A policy of another config or environment: its checkpoint and metrics
                // would mislead, so the folder starts over.
                std::fs::remove_dir_all(&dir)
                    .with_context(|| format!("removing {}", dir.display()))?;
            }
            println!(
                "{label}: {} {} ({} steps)",
                if resume && head {
                    "resuming"
                } else {
                    "training"
                },
                shown(&cfg_path),
                config.total_steps
            );
            crate::train::train(config, env_config, &dir, self.args.backend, resume)?;
        }
        Ok(Trained {
            train_seed: seed,
            dir: dir.clone(),
            policy: PolicyRef::open(&checkpoint, Some(agent.label()))?
                .with_actions(self.profile.policy_actions),
        })
    }

    /// The profile's pretrained policy `<pretrained>/<slug>-seed<k>/` of exactly this
    /// config and environment, complete, if the profile names a folder and it holds one.
    fn shipped(
        &self,
        agent: Agent,
        config: &TrainConfig,
        env: &OmniWheelConfig,
    ) -> Option<PathBuf> {
        let root = self.resolve(self.profile.pretrained.as_deref()?);
        let dir = root.join(format!("{}-seed{}", agent.slug(), config.seed));
        let f = Found::read(&dir.join("state.json"), &dir.join("env.ron"), config, env);
        (f.same_config && f.same_env && f.complete && dir.join("model.bpk").exists()).then_some(dir)
    }

    /// The records of `planner` on `env` for `seeds`, from `<dir>/work/<key>.json` when
    /// it holds the records of exactly these inputs.
    pub fn episodes(
        &self,
        dir: &Path,
        key: &str,
        planner: &Planner,
        env: &OmniWheelConfig,
        seeds: &[u64],
    ) -> anyhow::Result<Vec<EpisodeRecord>> {
        let inputs = canonical(&json!({
            "planner": planner,
            "env": env,
            "seeds": seeds,
            "scoring": omninav_env::harness::SCORING_VERSION,
        }));
        self.cached(dir, key, &inputs, || {
            let bar = runner::episode_bar(seeds.len() as u64, key);
            let r = runner::run_episodes(planner, env, seeds, self.args.backend, self.jobs, &bar);
            bar.finish();
            r
        })
    }

    /// A table row: one batch of `seeds` episodes on `env` per run (the training seeds of
    /// a policy, or one run of a planner), each cached, every record appended to `csv`.
    /// Also returns the records, run by run.
    pub fn row(
        &self,
        dir: &Path,
        label: &str,
        runs: &[Run],
        env: &OmniWheelConfig,
        seeds: &[u64],
        csv: &mut EpisodesCsv,
    ) -> anyhow::Result<(Row, Vec<Vec<EpisodeRecord>>)> {
        let mut all = Vec::with_capacity(runs.len());
        for run in runs {
            let recs = self.episodes(dir, &run.key, &run.planner, env, seeds)?;
            csv.push(label, run.train_seed, &recs);
            all.push(recs);
        }
        Ok((Row::of(label, &all), all))
    }

    /// `f()`, or its stored output when `<dir>/work/<key>.json` was written for the
    /// same `inputs`. `--force` does not bypass this: the same inputs give the same
    /// records, so recomputing them would only cost time.
    pub fn cached<T: Serialize + DeserializeOwned>(
        &self,
        dir: &Path,
        key: &str,
        inputs: &Value,
        f: impl FnOnce() -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        let path = dir.join("work").join(format!("{key}.json"));
        if let Ok(bytes) = std::fs::read(&path)
            && let Ok(stored) = serde_json::from_slice::<Value>(&bytes)
            && stored["inputs"] == *inputs
            && let Ok(out) = serde_json::from_value::<T>(stored["output"].clone())
        {
            self.add_work(stored["seconds"].as_f64().unwrap_or(0.0));
            return Ok(out);
        }
        let start = Instant::now();
        let out = f()?;
        let seconds = start.elapsed().as_secs_f64();
        self.add_work(seconds);
        write_atomic(
            &path,
            serde_json::to_string(
                &json!({ "inputs": inputs, "seconds": seconds, "output": &out }),
            )?
            .as_bytes(),
        )?;
        Ok(out)
    }

    fn add_work(&self, seconds: f64) {
        self.work_s.set(self.work_s.get() + seconds);
    }

    /// One recorded episode: its record, its trajectory and the scenario it ran on.
    pub fn trajectory(
        &self,
        planner: &Planner,
        env: &OmniWheelConfig,
        seed: u64,
    ) -> anyhow::Result<Episode> {
        let mut ctl = planner.build(self.args.backend, runner::obs_dim(env))?;
        let e = evaluate(ctl.as_mut(), env, &[seed], true)?;
        let mut probe = OmniWheel::new(env.clone())?;
        probe.reset(Some(seed))?;
        Ok(Episode {
            planner: planner.name(),
            record: e.records.into_iter().next().expect("one seed"),
            steps: e.trajectories.into_iter().next().unwrap_or_default(),
            scenario: probe.scenario().clone(),
        })
    }

    /// Starts experiment `name`: its output folder and the inputs its results depend on,
    /// or `None` when the folder is already complete for those inputs.
    pub fn begin(
        &self,
        name: &str,
        section: &impl Serialize,
        policies: &[&Trained],
    ) -> anyhow::Result<Option<(Outputs, Value)>> {
        let dir = self.out_dir(name);
        let inputs = self.inputs(section, policies);
        if self.up_to_date(&dir, &inputs) {
            println!(
                "{name}: up to date in {} (--force redoes it)",
                dir.display()
            );
            return Ok(None);
        }
        Ok(Some((Outputs::new(self, dir)?, inputs)))
    }

    fn collect_files(&self, v: &Value, out: &mut serde_json::Map<String, Value>) {
        match v {
            Value::String(rel) if rel.ends_with(".ron") => {
                let path = self.resolve(rel);
                let content = match OmniWheelConfig::load(&path) {
                    Ok(env) => canonical(&env),
                    Err(_) => Value::String(std::fs::read_to_string(&path).unwrap_or_default()),
                };
                out.insert(rel.clone(), content);
            }
            Value::Array(xs) => xs.iter().for_each(|x| self.collect_files(x, out)),
            Value::Object(m) => m.values().for_each(|x| self.collect_files(x, out)),
            _ => {}
        }
    }

    /// True when `<dir>/summary.json` records `inputs` and every file it lists exists.
    pub fn up_to_date(&self, dir: &Path, inputs: &Value) -> bool {
        if self.args.force {
            return false;
        }
        let Ok(bytes) = std::fs::read(dir.join("summary.json")) else {
            return false;
        };
        let Ok(s) = serde_json::from_slice::<Value>(&bytes) else {
            return false;
        };
        s["inputs"] == *inputs
            && s["files"].as_array().is_some_and(|fs| {
                fs.iter()
                    .all(|f| f.as_str().is_some_and(|f| dir.join(f).exists()))
            })
    }

    /// The inputs an experiment's outputs depend on: its part of the profile, what the
    /// files it names hold (environment files resolved with all their parts, so an edit
    /// to a scenario file counts), the policies' weights and the code version.
    pub fn inputs(&self, section: &impl Serialize, policies: &[&Trained]) -> Value {
        let mut files = serde_json::Map::new();
        let named = canonical(&json!([section, &self.profile.baselines]));
        self.collect_files(&named, &mut files);
        canonical(&json!({
            "files": files,
            "version": env!("CARGO_PKG_VERSION"),
            "scoring": omninav_env::harness::SCORING_VERSION,
            "profile": self.profile_name,
            "max_steps": self.profile.max_steps,
            "first_seed": self.profile.first_seed,
            "baselines": self.profile.baselines,
            "section": section,
            "policies": policies.iter().map(|t| &t.policy).collect::<Vec<_>>(),
        }))
    }
}

/// `v` as it reads back from JSON text. An `f32` turned straight into a `Value` widens
/// to f64 (0.99 becomes 0.9900000095367432) while its text is "0.99", so stored and
/// fresh inputs only compare equal in this form.
pub fn canonical(v: &impl Serialize) -> Value {
    serde_json::to_string(v)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null)
}

/// One batch of episodes to run: a planner, the key of its cached records, and the
/// training seed when the planner is a learned policy.
#[derive(Clone, Debug)]
pub struct Run {
    pub planner: Planner,
    pub key: String,
    pub train_seed: Option<u64>,
}

impl Run {
    /// A planner without training seeds.
    pub fn planner(planner: &Planner, key: String) -> Vec<Run> {
        vec![Run {
            planner: planner.clone(),
            key,
            train_seed: None,
        }]
    }

    /// One run per training seed of a policy; `key` names each seed's cache entry.
    pub fn policies(trained: &[Trained], key: impl Fn(u64) -> String) -> Vec<Run> {
        trained
            .iter()
            .map(|t| Run {
                planner: t.planner(),
                key: key(t.train_seed),
                train_seed: Some(t.train_seed),
            })
            .collect()
    }
}

/// The per-episode CSV of an experiment: the columns of the current condition (`extra`,
/// e.g. the obstacle speed), the planner and training seed, then the record.
#[derive(Default)]
pub struct EpisodesCsv {
    text: String,
    pub extra: Vec<(&'static str, String)>,
}

impl EpisodesCsv {
    pub fn push(&mut self, planner: &str, train_seed: Option<u64>, records: &[EpisodeRecord]) {
        let mut cols = self.extra.clone();
        cols.push(("planner", planner.to_string()));
        cols.push((
            "train_seed",
            train_seed.map_or(String::new(), |s| s.to_string()),
        ));
        let csv = runner::records_csv(records, &cols);
        if self.text.is_empty() {
            self.text = csv;
        } else {
            self.text
                .extend(csv.lines().skip(1).map(|l| format!("{l}\n")));
        }
    }

    pub fn text(&self) -> &str {
        &self.text
    }
}

/// A recorded episode for figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Episode {
    pub planner: String,
    pub record: EpisodeRecord,
    pub steps: Vec<TrajectoryStep>,
    pub scenario: Scenario,
}

impl Episode {
    pub fn path(&self) -> Vec<(f64, f64)> {
        std::iter::once(self.scenario.start.position())
            .chain(self.steps.iter().map(|s| s.pose.position()))
            .map(|p| (p.x as f64, p.y as f64))
            .collect()
    }

    /// Time stamps every `every` seconds along the path, at most eight of them: a
    /// robot stuck for minutes would otherwise bury its path under labels.
    pub fn marks(&self, dt: f32, every: f32) -> Vec<((f64, f64), String)> {
        let stride = ((every / dt).round() as usize)
            .max(self.steps.len().div_ceil(8))
            .max(1);
        self.steps
            .iter()
            .enumerate()
            .filter(|(i, _)| (i + 1) % stride == 0)
            .map(|(_, s)| {
                let p = s.pose.position();
                (
                    (p.x as f64, p.y as f64),
                    format!("{:.0}s", s.step as f32 * dt),
                )
            })
            .collect()
    }

    /// Total turning of the direction of travel (rad): how much a path zig-zags.
    pub fn total_turning(&self) -> f64 {
        let pts = self.path();
        let dirs: Vec<f64> = pts
            .windows(2)
            .filter_map(|w| {
                let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                (dx.hypot(dy) > 1e-3).then(|| dy.atan2(dx))
            })
            .collect();
        dirs.windows(2)
            .map(|w| {
                let d = w[1] - w[0];
                (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            })
            .map(f64::abs)
            .sum()
    }

    pub fn json(&self) -> Value {
        let r = &self.record;
        json!({
            "planner": self.planner,
            "seed": r.seed,
            "success": r.success,
            "collisions": r.collisions,
            "targets_reached": r.targets_reached,
            "targets": r.targets,
            "steps": r.steps,
            "reward": r.reward,
            "path_length": r.path_length,
            "mean_linear_speed": r.mean_linear_speed,
            "total_turning_rad": self.total_turning(),
            "error": r.error,
        })
    }
}

/// The map of a scenario with the given paths, mover snapshots at the given steps.
pub fn map_of(
    title: &str,
    scenario: &Scenario,
    paths: Vec<plot::PathDraw>,
    snapshots: &[(&Episode, usize)],
    dt: f32,
) -> plot::MapChart {
    let p = |v: glam::Vec2| (v.x as f64, v.y as f64);
    let statics = scenario
        .static_obstacles
        .iter()
        .flat_map(|s| s.parts().unwrap_or_default())
        .map(|part| match part {
            Part::Disc { center, radius } => plot::MapShape::Circle {
                center: p(center),
                radius: radius as f64,
            },
            Part::Convex(c) => {
                plot::MapShape::Polygon(c.vertices().iter().map(|v| p(*v)).collect())
            }
        })
        .collect();
    let movers = scenario
        .moving_obstacles
        .iter()
        .enumerate()
        .map(|(i, m)| plot::MoverDraw {
            segment: (p(m.start), p(m.end)),
            radius: m.radius as f64,
            snapshots: snapshots
                .iter()
                .filter_map(|(e, step)| {
                    let s = e.steps.get(*step)?;
                    Some((
                        p(*s.movers.get(i)?),
                        Some(format!("{:.0}s", (s.step as f32) * dt)),
                    ))
                })
                .collect(),
        })
        .collect();
    plot::MapChart {
        title: title.to_string(),
        bounds: (p(scenario.bounds.min), p(scenario.bounds.max)),
        statics,
        movers,
        paths,
        start: p(scenario.start.position()),
        targets: scenario.targets.iter().map(|t| p(*t)).collect(),
    }
}

/// Spread of a per-seed quantity: mean, sample std and a Student-t 95% interval (few
/// seeds make the normal 1.96 far too narrow).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub ci95: (f64, f64),
    pub values: Vec<f64>,
}

impl Spread {
    pub fn of(values: &[f64]) -> Self {
        let s = Stat::of(values);
        let n = values.len();
        let half = if n > 1 {
            t_quantile_975(n - 1) * s.std / (n as f64).sqrt()
        } else {
            0.0
        };
        Self {
            mean: s.mean,
            std: s.std,
            ci95: (s.mean - half, s.mean + half),
            values: values.to_vec(),
        }
    }
}

/// The 97.5% quantile of Student's t with `df` degrees of freedom.
pub fn t_quantile_975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        _ => 1.96,
    }
}

/// One planner's row of a table: the episodes of each training seed summarised, the
/// spread of the per-seed figures, and every episode pooled.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub planner: String,
    pub seeds: usize,
    pub episodes_per_seed: usize,
    pub success_rate: Spread,
    pub reward: Spread,
    pub collisions: Spread,
    pub mean_linear_speed: Spread,
    pub path_length: Spread,
    pub pooled: Summary,
    /// How the failed episodes, pooled over training seeds, failed.
    #[serde(default)]
    pub failures: FailureKinds,
}

/// How a batch's failed episodes failed. The kinds overlap: an episode can touch a mover
/// and later time out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FailureKinds {
    pub episodes: usize,
    pub failed: usize,
    /// Failed although every target was reached: a contact on the way.
    pub all_targets_reached: usize,
    /// Some step in contact with a mover.
    pub touched_mover: usize,
    /// Some step in contact with a wall or a static obstacle.
    pub touched_fixed: usize,
    /// Ran out of steps.
    pub timed_out: usize,
    /// The controller could not start.
    pub errors: usize,
}

impl FailureKinds {
    pub fn of(records: &[EpisodeRecord]) -> Self {
        let failed: Vec<_> = records.iter().filter(|r| !r.success).collect();
        let count = |f: &dyn Fn(&EpisodeRecord) -> bool| failed.iter().filter(|r| f(r)).count();
        Self {
            episodes: records.len(),
            failed: failed.len(),
            all_targets_reached: count(&|r| r.targets_reached == r.targets),
            touched_mover: count(&|r| r.mover_contact_steps > 0),
            touched_fixed: count(&|r| r.contact_steps > r.mover_contact_steps),
            timed_out: count(&|r| r.timed_out),
            errors: count(&|r| r.error.is_some()),
        }
    }

    /// A markdown table of the rows' failure kinds, counts of pooled episodes.
    pub fn table(rows: &[Row]) -> String {
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let f = &r.failures;
                let mut cells = vec![r.planner.clone(), format!("{} of {}", f.failed, f.episodes)];
                cells.extend(
                    [
                        f.all_targets_reached,
                        f.touched_mover,
                        f.touched_fixed,
                        f.timed_out,
                    ]
                    .map(|n| n.to_string()),
                );
                cells
            })
            .collect();
        md_table(
            &[
                "planner",
                "failed",
                "every target reached, but a contact",
                "touched a mover",
                "touched a wall or static obstacle",
                "timed out",
            ],
            &body,
        )
    }
}

impl Row {
    /// `runs[k]` holds the records of training seed k (one run for a planner without
    /// training seeds).
    pub fn of(planner: &str, runs: &[Vec<EpisodeRecord>]) -> Self {
        let per: Vec<Summary> = runs.iter().map(|r| Summary::of(planner, r)).collect();
        let spread =
            |f: &dyn Fn(&Summary) -> f64| Spread::of(&per.iter().map(f).collect::<Vec<_>>());
        let all: Vec<EpisodeRecord> = runs.iter().flatten().cloned().collect();
        Self {
            planner: planner.to_string(),
            seeds: runs.len(),
            episodes_per_seed: runs.first().map_or(0, Vec::len),
            success_rate: spread(&|s| s.success_rate.mean),
            reward: spread(&|s| s.reward.mean),
            collisions: spread(&|s| s.collisions.mean),
            mean_linear_speed: spread(&|s| s.mean_linear_speed.mean),
            path_length: spread(&|s| s.path_length.mean),
            pooled: Summary::of(planner, &all),
            failures: FailureKinds::of(&all),
        }
    }

    /// "96.0% ± 2.0 [91.2–98.4]": mean over seeds ± their std, then the pooled
    /// episodes' Wilson interval.
    pub fn success_text(&self) -> String {
        let ci = self.pooled.success_rate.ci95;
        if self.seeds > 1 {
            format!(
                "{:.1}% ± {:.1} [{:.1}–{:.1}]",
                100.0 * self.success_rate.mean,
                100.0 * self.success_rate.std,
                100.0 * ci.0,
                100.0 * ci.1
            )
        } else {
            format!(
                "{:.1}% [{:.1}–{:.1}]",
                100.0 * self.success_rate.mean,
                100.0 * ci.0,
                100.0 * ci.1
            )
        }
    }

    /// Whether this row's success rate is above `other`'s beyond chance: the pooled
    /// 95% intervals do not overlap.
    pub fn clearly_above(&self, other: &Row) -> bool {
        self.pooled.success_rate.ci95.0 > other.pooled.success_rate.ci95.1
    }

    pub fn pm(spread: &Spread, pooled: &Stat, digits: usize) -> String {
        if spread.values.len() > 1 {
            format!(
                "{:.*} ± {:.*} (seeds)",
                digits, spread.mean, digits, spread.std
            )
        } else {
            format!(
                "{:.*} ± {:.*} (episodes)",
                digits, spread.mean, digits, pooled.std
            )
        }
    }
}

/// Success-rate bars of table rows (percent, pooled 95% interval), with the paper's
/// rate from `paper(planner)` where it has one.
pub fn success_bars(rows: &[Row], paper: impl Fn(&str) -> Option<f64>) -> Vec<plot::Bar> {
    rows.iter()
        .map(|r| plot::Bar {
            label: r.planner.clone(),
            value: 100.0 * r.success_rate.mean,
            ci: Some((
                100.0 * r.pooled.success_rate.ci95.0,
                100.0 * r.pooled.success_rate.ci95.1,
            )),
            reference: paper(&r.planner).map(|p| 100.0 * p),
        })
        .collect()
}

/// Writes `bytes` to `path` through a temporary file and a rename, so a reader never
/// sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// The files one experiment writes, collected as they are written.
pub struct Outputs {
    pub dir: PathBuf,
    pub files: Vec<String>,
    started: Instant,
}

impl Outputs {
    /// Starts an experiment's folder (and its count of evaluation seconds).
    pub fn new(ctx: &Ctx, dir: PathBuf) -> anyhow::Result<Self> {
        ctx.work_s.set(0.0);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            dir,
            files: Vec::new(),
            started: Instant::now(),
        })
    }

    pub fn text(&mut self, name: &str, content: &str) -> anyhow::Result<()> {
        write_atomic(&self.dir.join(name), content.as_bytes())?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// A figure: `draw` writes `<stem>.png` and `<stem>.svg`.
    pub fn figure(
        &mut self,
        stem: &str,
        draw: impl FnOnce(&Path) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        draw(&self.dir.join(stem))?;
        self.files.push(format!("{stem}.png"));
        self.files.push(format!("{stem}.svg"));
        Ok(())
    }

    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Writes report.md and then summary.json, which marks the folder complete.
    pub fn finish(
        mut self,
        ctx: &Ctx,
        experiment: &str,
        inputs: Value,
        results: Value,
        report: &str,
    ) -> anyhow::Result<()> {
        self.text("report.md", report)?;
        let summary = json!({
            "experiment": experiment,
            "profile": ctx.profile_name,
            "profile_file": shown(&ctx.profile_path),
            "profile_config": ctx.profile,
            "command": command_line(ctx, experiment),
            "elapsed_s": self.elapsed_s(),
            "evaluation_s": ctx.work_s.get(),
            // Learned policies' numbers are bit-identical only across CPUs with the same
            // instruction set (docs/RELIABILITY.md), so a result names the one it ran on.
            "cpu": crate::runner::cpu_model(),
            "finished_unix_s": std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            "inputs": inputs,
            "files": self.files,
            "results": results,
        });
        write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        println!("{experiment}: outputs in {}", self.dir.display());
        Ok(())
    }
}

/// The command that reproduces an experiment's folder.
pub fn command_line(ctx: &Ctx, experiment: &str) -> String {
    let mut s = format!("cargo xtask {experiment}");
    match &ctx.args.config {
        Some(p) => s.push_str(&format!(" --config {}", p.display())),
        None => s.push_str(&format!(" --profile {}", ctx.profile_name)),
    }
    if let Some(n) = ctx.args.seeds {
        s.push_str(&format!(" --seeds {n}"));
    }
    if let Some(a) = ctx.args.actions {
        s.push_str(&format!(" --actions {}", format!("{a:?}").to_lowercase()));
    }
    if ctx.args.out != default_results() {
        s.push_str(&format!(" --out {}", shown(&ctx.args.out)));
    }
    s
}

/// The header every report starts with: what ran, how, and for how long.
pub fn report_header(ctx: &Ctx, experiment: &str, title: &str, elapsed_s: f64) -> String {
    format!(
        "# {title}\n\n\
         Generated by `{}` (evaluations {:.0} s on this machine, this run {:.0} s; profile file `{}`, \
         {} training seed(s) per learned policy, episode seeds from {}). Learned policies are scored \
         with their **{}**{}. Do not edit: rerun the command.\n\n",
        command_line(ctx, experiment),
        ctx.work_s.get(),
        elapsed_s,
        shown(&ctx.profile_path),
        ctx.profile.seeds,
        ctx.profile.first_seed,
        ctx.profile.policy_actions.describe(),
        match ctx.profile.policy_actions {
            ActionMode::Mean => " (deterministic)",
            ActionMode::Sampled =>
                " (drawn from the policy's Gaussian, seeded by each episode's seed)",
        },
    )
}

/// One claim of the paper checked against our numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Verdict {
    pub id: String,
    pub claim: String,
    pub paper: String,
    pub ours: String,
    pub holds: bool,
}

impl Verdict {
    pub fn new(id: &str, claim: &str, paper: &str, ours: String, holds: bool) -> Self {
        Self {
            id: id.into(),
            claim: claim.into(),
            paper: paper.into(),
            ours,
            holds,
        }
    }
}

/// The "does it reproduce?" section of a report.
pub fn md_verdicts(verdicts: &[Verdict]) -> String {
    let rows: Vec<Vec<String>> = verdicts
        .iter()
        .map(|v| {
            vec![
                v.id.clone(),
                v.claim.clone(),
                v.paper.clone(),
                v.ours.clone(),
                if v.holds { "yes" } else { "**no**" }.into(),
            ]
        })
        .collect();
    format!(
        "## Does it reproduce?\n\nEach claim is checked by the code against this run's numbers.\n\n{}",
        md_table(&["", "claim", "paper", "ours", "holds here"], &rows)
    )
}

/// Collects the verdicts of every experiment's summary.json into one page at `path`,
/// linking each report through `link(experiment)`.
pub fn write_overview(
    ctx: &Ctx,
    experiments: &[&str],
    path: &Path,
    link: impl Fn(&str) -> String,
) -> anyhow::Result<()> {
    write_atomic(path, overview(ctx, experiments, link)?.as_bytes())
}

/// The overview page's text (see [`write_overview`]).
fn overview(
    ctx: &Ctx,
    experiments: &[&str],
    link: impl Fn(&str) -> String,
) -> anyhow::Result<String> {
    let mut s = format!(
        "# Reproduction overview: profile `{}`\n\nGenerated by `{}` from the \
         four experiments' summary.json files. Learned policies are scored with their **{}**. \
         Do not edit: rerun the command.\n\n",
        ctx.profile_name,
        command_line(ctx, "reproduce"),
        ctx.profile.policy_actions.describe()
    );
    let mut rows = Vec::new();
    for exp in experiments {
        let dir = ctx.out_dir(exp);
        let summary: Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json"))?)?;
        let verdicts: Vec<Verdict> =
            serde_json::from_value(summary["results"]["verdicts"].clone()).unwrap_or_default();
        s.push_str(&format!(
            "- [{exp}]({}): {} of {} claims hold (evaluations {:.0} s on {})\n",
            link(exp),
            verdicts.iter().filter(|v| v.holds).count(),
            verdicts.len(),
            summary["evaluation_s"].as_f64().unwrap_or(f64::NAN),
            summary["cpu"].as_str().unwrap_or("an unrecorded CPU")
        ));
        rows.extend(verdicts.into_iter().map(|v| {
            vec![
                v.id,
                v.claim,
                v.paper,
                v.ours,
                if v.holds { "yes" } else { "**no**" }.into(),
            ]
        }));
    }
    s.push_str("\n## Every claim\n\n");
    s.push_str(&md_table(
        &["", "claim", "paper", "ours", "holds here"],
        &rows,
    ));
    Ok(s)
}

/// Copies each experiment's summary.json, report and figures to `<dest>/<experiment>/`
/// and writes `<dest>/README.md`, the overview: what `docs/results/<profile>/` holds.
/// The per-episode CSVs stay in the results folder: they are megabytes at the paper's
/// episode counts, and every figure of the tables is in summary.json.
pub fn publish(ctx: &Ctx, experiments: &[&str], dest: &Path) -> anyhow::Result<()> {
    for exp in experiments {
        let src = ctx.out_dir(exp);
        let to = dest.join(exp);
        if to.exists() {
            std::fs::remove_dir_all(&to).with_context(|| format!("removing {}", to.display()))?;
        }
        std::fs::create_dir_all(&to)?;
        let summary: Value = serde_json::from_slice(&std::fs::read(src.join("summary.json"))?)?;
        let files = summary["files"].as_array().cloned().unwrap_or_default();
        let published = files
            .iter()
            .filter_map(Value::as_str)
            .filter(|f| !f.ends_with(".csv"))
            .chain(["summary.json"]);
        for f in published {
            std::fs::copy(src.join(f), to.join(f)).with_context(|| {
                format!("copying {} to {}", src.join(f).display(), to.display())
            })?;
        }
    }
    let mut s = overview(ctx, experiments, |e| format!("{e}/report.md"))?;
    let others = other_published(dest, experiments)?;
    if !others.is_empty() {
        s.push_str("## Also in this folder\n\n");
        s.push_str(&others);
    }
    write_atomic(&dest.join("README.md"), s.as_bytes())
}

/// What else a publish folder holds (studies published by their own commands, shipped
/// policies): the overview links them, as publishing the four experiments leaves them be.
fn other_published(dest: &Path, experiments: &[&str]) -> anyhow::Result<String> {
    let mut dirs: Vec<_> = std::fs::read_dir(dest)?
        .filter_map(Result::ok)
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| !experiments.contains(&name.as_str()))
        .collect();
    dirs.sort();
    let mut s = String::new();
    for name in dirs {
        let dir = dest.join(&name);
        if dir.join("report.md").exists() {
            s.push_str(&format!("- [{name}]({name}/report.md)\n"));
        } else {
            let mut policies: Vec<_> = std::fs::read_dir(&dir)?
                .filter_map(Result::ok)
                .filter(|e| e.path().join("model.bpk").exists())
                .map(|e| format!("`{}`", e.file_name().to_string_lossy()))
                .collect();
            if policies.is_empty() {
                continue;
            }
            policies.sort();
            s.push_str(&format!(
                "- [{name}]({name}/): trained policies, reused by this profile instead of \
                 training: {}\n",
                policies.join(", ")
            ));
        }
    }
    Ok(s)
}

/// A markdown table.
pub fn md_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s.push('\n');
    s
}

/// A markdown image line for a figure written by [`Outputs::figure`].
pub fn md_figure(stem: &str, caption: &str) -> String {
    format!("![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))\n\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stored_environment_reads_back_equal() {
        // Policies are reused only when the env.ron their training wrote reads back equal
        // to the current config; an old file without a newer field takes its default.
        let path = configs_dir().join("env/train-fast.ron");
        let env = OmniWheelConfig::load(&path).unwrap();
        let text = ron::ser::to_string_pretty(&env, ron::ser::PrettyConfig::default()).unwrap();
        assert_eq!(ron::from_str::<OmniWheelConfig>(&text).unwrap(), env);
        let older = text.replacen("placement: Uniform,", "", 1);
        assert_ne!(older, text, "the test removes a field");
        assert_eq!(ron::from_str::<OmniWheelConfig>(&older).unwrap(), env);
    }

    #[test]
    fn student_t_interval_by_hand() {
        let s = Spread::of(&[0.9, 0.8]);
        assert!((s.mean - 0.85).abs() < 1e-12);
        let std = (0.005f64).sqrt();
        assert!((s.std - std).abs() < 1e-12);
        let half = 12.706 * std / 2f64.sqrt();
        assert!((s.ci95.1 - (0.85 + half)).abs() < 1e-9, "{s:?}");
        let one = Spread::of(&[0.5]);
        assert_eq!((one.std, one.ci95), (0.0, (0.5, 0.5)));
        assert_eq!(t_quantile_975(2), 4.303);
        assert_eq!(t_quantile_975(100), 1.96);
    }

    #[test]
    fn a_row_pools_episodes_and_spreads_over_seeds() {
        let rec = |seed, success| EpisodeRecord {
            seed,
            success,
            collisions: u32::from(!success),
            targets_reached: 1,
            targets: 1,
            steps: 10,
            reward: if success { 100.0 } else { 0.0 },
            terms: Default::default(),
            path_length: 1.0,
            timed_out: !success,
            contact_steps: 0,
            mover_contact_steps: 0,
            idle_steps: 0,
            turning: 0.0,
            mean_linear_speed: 1.0,
            mean_heading_error: 0.0,
            mean_plan_us: 0.0,
            max_plan_us: 0.0,
            error: None,
        };
        let runs = vec![
            vec![rec(0, true), rec(1, true), rec(2, false), rec(3, true)],
            vec![rec(0, true), rec(1, false), rec(2, false), rec(3, false)],
        ];
        let row = Row::of("X", &runs);
        assert_eq!(row.success_rate.values, vec![0.75, 0.25]);
        assert_eq!(row.pooled.episodes, 8);
        assert_eq!(row.pooled.success_rate.mean, 0.5);
        assert_eq!(row.reward.values, vec![75.0, 25.0]);
        assert!(
            row.success_text().starts_with("50.0% ± 35.4 ["),
            "{}",
            row.success_text()
        );
    }

    #[test]
    fn cached_work_is_reused_only_for_the_same_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let args = ExperimentArgs {
            profile: ProfileName::Smoke,
            config: None,
            seeds: None,
            out: dir.path().to_path_buf(),
            backend: Backend::Flex,
            retrain: false,
            force: false,
            jobs: Some(1),
            actions: None,
        };
        let ctx = Ctx::new(&args).unwrap();
        let calls = std::cell::Cell::new(0);
        let run = |x: u32| {
            ctx.cached(dir.path(), "k", &json!({ "x": x }), || {
                calls.set(calls.get() + 1);
                Ok(x * 2)
            })
            .unwrap()
        };
        assert_eq!(run(1), 2);
        assert_eq!(run(1), 2);
        assert_eq!(calls.get(), 1, "same inputs: computed once");
        assert_eq!(run(2), 4);
        assert_eq!(calls.get(), 2, "other inputs: computed again");
        // A truncated file (a run killed while writing it by a non-atomic writer) is redone.
        std::fs::write(dir.path().join("work/k.json"), b"{\"inputs\": {\"x\"").unwrap();
        assert_eq!(run(2), 4);
        assert_eq!(calls.get(), 3);
    }
}
