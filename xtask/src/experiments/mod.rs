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
//!
//! This file holds [`Ctx`], which every experiment is handed; the pieces it is built
//! from live one concern to a file and are re-exported here for the experiments.

pub mod ablation;
mod cache;
mod cli;
pub mod compare;
pub mod dynamic;
mod episodes;
pub mod generalise;
pub mod memory;
mod policies;
pub mod profile;
pub mod protocol;
mod report;
mod stats;
pub mod sweep;

use cache::{Cache, canonical};
pub use cli::{ExperimentArgs, configs_dir, default_jobs, default_results, repo_root, shown};
pub use episodes::{Episode, EpisodesCsv, Run, map_of};
pub use policies::{Agent, Trained};
pub use report::{
    Outputs, Verdict, md_figure, md_table, md_verdicts, publish, report_header,
    report_header_seeds, write_overview,
};
pub use stats::{FailureKinds, Failures, Row, Spread, success_bars};

use crate::runner::{self, Planner};
use omninav_agent::ActionMode;
use omninav_env::config::load_ron;
use omninav_env::harness::{EpisodeRecord, evaluate};
use omninav_env::{Env, OmniWheel, OmniWheelConfig};
use profile::Profile;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use std::cell::RefCell;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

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
    /// Evaluations kept under each experiment's `work/`.
    cache: Cache,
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
            cache: Cache::default(),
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
        self.cache.get_or_run(dir, key, &inputs, || {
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

    /// One recorded episode: its record, its trajectory and the scenario it ran on.
    pub fn trajectory(
        &self,
        planner: &Planner,
        env: &OmniWheelConfig,
        seed: u64,
    ) -> anyhow::Result<Episode> {
        let mut ctl = planner.build(self.args.backend, env)?;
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
