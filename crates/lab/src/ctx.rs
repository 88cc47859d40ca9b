//! What every experiment of a profile shares (SPEC §8).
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
//! This file holds [`Ctx`], which every experiment is handed: the shared part of the
//! profile, the run's options, the evaluation cache and where progress goes.

use crate::cache::{Cache, canonical};
use crate::episodes::{Episode, EpisodesCsv, Run};
use crate::options::{RunOptions, default_jobs};
use crate::planner::{self, Planner, Trained};
use crate::progress::Progress;
use crate::settings::Settings;
use crate::stats::Row;
use crate::units::{self, Planning, Work};
use omninav_agent::ActionMode;
use omninav_env::OmniWheelConfig;
use omninav_env::config::load_ron;
use omninav_env::harness::EpisodeRecord;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use std::cell::RefCell;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What an experiment run knows: the profile, where things go, which policies exist.
pub struct Ctx {
    pub options: RunOptions,
    /// The profile's shared part; each study is handed its own section.
    pub settings: Settings,
    pub profile_path: PathBuf,
    pub profile_name: String,
    /// The whole profile as read (overrides applied), recorded in each summary.json.
    pub profile_config: Value,
    pub jobs: usize,
    /// Policy folders already (re)trained by this process, so `--retrain` under
    /// `reproduce` trains each once and the later experiments reuse it.
    pub(crate) retrained: RefCell<HashSet<PathBuf>>,
    /// Evaluations kept under each experiment's `work/`.
    pub(crate) cache: Cache,
    pub progress: Arc<dyn Progress>,
    /// Set while `cargo xtask plan` runs the command to list its units: nothing is
    /// trained or evaluated, outputs go to a scratch folder (see [`crate::units`]).
    pub planning: Option<Planning>,
}

impl Ctx {
    /// The context of one run of `profile_path` (its shared part `settings`, the whole
    /// file as JSON for the summaries). [`crate::Lab::open`] reads the file.
    pub fn new(
        options: &RunOptions,
        profile_path: PathBuf,
        profile_name: String,
        settings: Settings,
        profile_config: Value,
        progress: Arc<dyn Progress>,
    ) -> Self {
        Self {
            options: options.clone(),
            settings,
            profile_path,
            profile_name,
            profile_config,
            jobs: options.jobs.unwrap_or_else(default_jobs).max(1),
            retrained: RefCell::new(HashSet::new()),
            cache: Cache::new(options.assemble),
            progress,
            planning: None,
        }
    }

    /// A line for the user (what is reused, trained, written).
    pub fn note(&self, line: &str) {
        self.progress.note(line);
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
        if let Some(m) = self.settings.max_steps {
            c.episode.max_steps = c.episode.max_steps.min(m);
        }
        Ok(c)
    }

    pub fn baseline<T: DeserializeOwned>(&self, rel: &str) -> anyhow::Result<T> {
        Ok(load_ron(&self.resolve(rel))?)
    }

    pub fn apf(&self) -> anyhow::Result<Planner> {
        Ok(Planner::Apf(self.baseline(&self.settings.baselines.apf)?))
    }

    pub fn astar(&self) -> anyhow::Result<Planner> {
        Ok(Planner::AStar(
            self.baseline(&self.settings.baselines.astar)?,
        ))
    }

    pub fn dwa(&self) -> anyhow::Result<Planner> {
        Ok(Planner::Dwa(self.baseline(&self.settings.baselines.dwa)?))
    }

    /// The classical rivals the profile names (MPPI, ORCA), each with the slug its
    /// cached records and replays are filed under.
    pub fn rivals(&self) -> anyhow::Result<Vec<(Planner, &'static str)>> {
        let b = &self.settings.baselines;
        let mut out = Vec::new();
        if let Some(f) = &b.mppi {
            out.push((Planner::Mppi(self.baseline(f)?), "mppi"));
        }
        if let Some(f) = &b.orca {
            out.push((Planner::Orca(self.baseline(f)?), "orca"));
        }
        Ok(out)
    }

    pub fn out_dir(&self, experiment: &str) -> PathBuf {
        let root = match &self.planning {
            Some(p) => p.scratch(),
            None => &self.options.out,
        };
        root.join(experiment).join(self.results_name())
    }

    /// The name of this run's result folders: the profile's, with `-sampled` when the
    /// learned policies are scored with sampled actions, so the two protocols' results
    /// never overwrite each other.
    pub fn results_name(&self) -> String {
        match self.settings.policy_actions {
            ActionMode::Mean => self.profile_name.clone(),
            ActionMode::Sampled => format!("{}-sampled", self.profile_name),
        }
    }

    /// `path` relative to the output folder, as units name their outputs (as it is when it
    /// lies elsewhere).
    pub fn out_relative(&self, path: &Path) -> PathBuf {
        path.strip_prefix(&self.options.out)
            .unwrap_or(path)
            .to_path_buf()
    }

    /// Whether every episode of `env` is the same episode whatever its seed: a fixed
    /// layout, driven by mean actions (the planners are deterministic), with none of
    /// what the episode seed draws: no slip noise, no randomised τ or μ, no sector
    /// dropout.
    pub fn deterministic(&self, env: &OmniWheelConfig) -> bool {
        let r = &env.realism;
        let seeded_physics = r.enabled
            && (r.slip_sigma.iter().any(|&s| s != 0.0)
                || r.tau_range.is_some()
                || r.mu_range.is_some());
        matches!(env.scenario, omninav_env::ScenarioSource::Fixed(_))
            && self.settings.policy_actions == ActionMode::Mean
            && !seeded_physics
            && env.observation.dropout == 0.0
    }

    /// Episode seeds `first_seed .. first_seed + n`, the same for every planner.
    pub fn seeds(&self, n: u64) -> Vec<u64> {
        (0..n).map(|k| self.settings.first_seed + k).collect()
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
        if let Some(plan) = &self.planning {
            return self.plan_cell(plan, dir, key, planner, env, seeds, &inputs);
        }
        self.cache.get_or_run(dir, key, &inputs, || {
            let bar = self.progress.episodes(key, seeds.len() as u64);
            let r = planner::run_episodes(
                planner,
                env,
                seeds,
                self.options.backend,
                self.jobs,
                bar.as_ref(),
            );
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
    /// While planning it is not run: the scenario with a placeholder record and no steps.
    pub fn trajectory(
        &self,
        planner: &Planner,
        env: &OmniWheelConfig,
        seed: u64,
    ) -> anyhow::Result<Episode> {
        if self.planning.is_some() {
            return Episode::placeholder(planner, env, seed);
        }
        Episode::record(planner, env, seed, self.options.backend)
    }

    /// Planning: the cell's stored records if the cache holds them, placeholder ones
    /// otherwise; either way the cell is listed (see [`crate::units`]).
    #[allow(clippy::too_many_arguments)]
    fn plan_cell(
        &self,
        plan: &Planning,
        dir: &Path,
        key: &str,
        planner: &Planner,
        env: &OmniWheelConfig,
        seeds: &[u64],
        inputs: &Value,
    ) -> anyhow::Result<Vec<EpisodeRecord>> {
        let real = plan.real(dir, &self.options.out);
        let file = Path::new("work").join(format!("{key}.json"));
        let stored: Option<Vec<EpisodeRecord>> = self.cache.stored(&real.join(&file), inputs);
        let rel = self.out_relative(&real);
        let id = units::unit_id("cell", &json!({ "dir": rel, "key": key, "inputs": inputs }));
        plan.add(
            &id,
            format!("{key} ({} episodes) in {}", seeds.len(), rel.display()),
            units::needs(planner),
            (
                Work::Cell {
                    dir: rel.clone(),
                    key: key.to_string(),
                    planner: planner.clone(),
                    env: Box::new(env.clone()),
                    seeds: seeds.to_vec(),
                },
                &rel.join(&file),
            ),
            stored.is_some(),
        );
        Ok(stored.unwrap_or_else(|| units::placeholder_records(seeds)))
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
        if self.options.force {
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
        let named = canonical(&json!([section, &self.settings.baselines]));
        self.collect_files(&named, &mut files);
        canonical(&json!({
            "files": files,
            "version": env!("CARGO_PKG_VERSION"),
            "scoring": omninav_env::harness::SCORING_VERSION,
            "profile": self.profile_name,
            "max_steps": self.settings.max_steps,
            "first_seed": self.settings.first_seed,
            "baselines": self.settings.baselines,
            "section": section,
            "policies": policies.iter().map(|t| &t.policy).collect::<Vec<_>>(),
        }))
    }
}
