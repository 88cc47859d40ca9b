//! Naming a planner as data, building its controller, and running seeded episodes of
//! it through the one harness on several threads: what `evaluate` and every
//! experiment share.

use crate::progress::Task;
use omninav_agent::checkpoint;
use omninav_agent::{ActionMode, AnyController, Backend, PolicyKind};
use omninav_baselines::{
    AStar, AStarConfig, Apf, ApfConfig, Dwa, DwaConfig, Mppi, MppiConfig, Orca, OrcaConfig,
};
use omninav_env::harness::{Controller, EpisodeRecord, evaluate};
use omninav_env::{
    ACTION_DIM, GoToGoal, GoalFeatures, ObservationConfig, ObservationLayout, OmniWheelConfig,
    RewardTerms, TrackedMovers,
};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A trained policy on disk, identified by the hash of its model file so that cached
/// evaluations of an older policy are never taken for this one. burn writes a random id
/// per parameter into the file, so the same weights trained twice hash differently: a
/// retrained policy is always evaluated again, never mistaken for another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyRef {
    pub name: String,
    pub kind: PolicyKind,
    pub checkpoint: PathBuf,
    pub steps: u64,
    pub model_hash: String,
    /// How it is scored. Left out of the serialised form when it is the mean action, so
    /// that results cached before sampled scoring existed keep their keys.
    #[serde(default, skip_serializing_if = "is_mean")]
    pub actions: ActionMode,
    /// What its goal features pointed at in training (issue 31's navigator: a waypoint of
    /// the global path), and so must in every episode it is scored on. Left out of the
    /// serialised form when it is the target, so cached results keep their keys.
    #[serde(default, skip_serializing_if = "GoalFeatures::is_target")]
    pub goal: GoalFeatures,
    /// The tracked movers its observation showed in training, if any (issue 31); left out
    /// of the serialised form when none, for the same reason.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub movers: Option<TrackedMovers>,
}

fn is_mean(a: &ActionMode) -> bool {
    *a == ActionMode::Mean
}

impl PolicyRef {
    /// Opens the checkpoint folder `dir` (or its previous copy if a save was cut short).
    pub fn open(dir: &Path, name: Option<&str>) -> anyhow::Result<Self> {
        let dir = checkpoint::checkpoint_to_read(dir);
        let state = checkpoint::read_state(&dir)?;
        let policy = &state.config.policy;
        let model_hash = checkpoint::model_hash(&dir)?;
        let trained = trained_observation(&dir)?;
        Ok(Self {
            name: name.map(str::to_string).unwrap_or_else(|| policy.label()),
            kind: policy.kind,
            checkpoint: dir,
            steps: state.steps,
            model_hash,
            actions: ActionMode::Mean,
            goal: trained.goal,
            movers: trained.movers,
        })
    }

    /// The same policy scored with `actions`.
    pub fn with_actions(mut self, actions: ActionMode) -> Self {
        self.actions = actions;
        self
    }
}

/// The observation of the environment a checkpoint was trained in (its goal features and
/// mover slots are what a family's environment takes from it): from the `env.ron` beside
/// it (a shipped policy) or in the run folder above it (a training run's `checkpoint/`).
/// A checkpoint without one was trained before either could be anything but the paper's.
fn trained_observation(dir: &Path) -> anyhow::Result<ObservationConfig> {
    let Some(path) = [Some(dir), dir.parent()]
        .into_iter()
        .flatten()
        .map(|d| d.join("env.ron"))
        .find(|p| p.exists())
    else {
        // Loud, because the fallback is silent otherwise: a `checkpoint/` copied out of its
        // run folder loses the `env.ron` above it, and a navigator scored on the target's
        // features drives into the first wall.
        eprintln!(
            "warning: no env.ron in {} or the folder above: scored with the goal features \
             on the target (copy the run's env.ron beside a checkpoint trained on waypoints)",
            dir.display()
        );
        return Ok(ObservationConfig::default());
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
    let env: OmniWheelConfig =
        ron::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(env.observation)
}

/// An exported policy (`cargo xtask export`), run by tract; named by the hash of its
/// bytes, so that a cached result of another export is never taken for this one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OnnxRef {
    pub name: String,
    pub model: PathBuf,
    pub hash: String,
    /// Its contract's goal features (see [`PolicyRef::goal`]).
    #[serde(default, skip_serializing_if = "GoalFeatures::is_target")]
    pub goal: GoalFeatures,
    /// Its contract's mover slots (see [`PolicyRef::movers`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub movers: Option<TrackedMovers>,
}

impl OnnxRef {
    pub fn open(model: &Path) -> anyhow::Result<Self> {
        let bytes = std::fs::read(model)
            .map_err(|e| anyhow::anyhow!("reading {}: {e}", model.display()))?;
        let policy = omninav_deploy::OnnxPolicy::from_bytes(&bytes)
            .map_err(|e| anyhow::anyhow!("{}: {e}", model.display()))?;
        Ok(Self {
            name: format!("{} (ONNX)", policy.contract().label),
            model: model.to_path_buf(),
            hash: format!("{:016x}", checkpoint::fnv1a(&bytes)),
            goal: policy.contract().goal,
            movers: policy.contract().movers,
        })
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

/// A controller described as data: cheap to clone, shareable across threads, and
/// serialisable into the key of a cached result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Planner {
    /// The scripted reference (SPEC §9), at the episode's speed limits.
    GoToGoal,
    Apf(ApfConfig),
    AStar(AStarConfig),
    Dwa(DwaConfig),
    Mppi(MppiConfig),
    Orca(OrcaConfig),
    Policy(PolicyRef),
    /// An exported policy run by tract (its mean action).
    Onnx(OnnxRef),
}

impl Planner {
    /// The classical planners by the names `cargo xtask evaluate --planner` takes.
    pub const CLASSICAL: [&str; 6] = ["go-to-goal", "apf", "astar", "dwa", "mppi", "orca"];

    /// The classical planner `name` ([`Planner::CLASSICAL`]) with the parameters in
    /// the RON file `params` (none for go-to-goal).
    pub fn classical(name: &str, params: &Path) -> anyhow::Result<Planner> {
        use omninav_env::config::load_ron;
        Ok(match name {
            "go-to-goal" => Planner::GoToGoal,
            "apf" => Planner::Apf(load_ron(params)?),
            "astar" => Planner::AStar(load_ron(params)?),
            "dwa" => Planner::Dwa(load_ron(params)?),
            "mppi" => Planner::Mppi(load_ron(params)?),
            "orca" => Planner::Orca(load_ron(params)?),
            other => anyhow::bail!(
                "no planner named {other:?}: expected one of {}",
                Planner::CLASSICAL.join(", ")
            ),
        })
    }

    /// The classical planner `name` with its shipped parameters,
    /// `configs/baselines/<name>.ron`.
    pub fn shipped(name: &str) -> anyhow::Result<Planner> {
        Planner::classical(
            name,
            &crate::configs_dir().join(format!("baselines/{name}.ron")),
        )
    }

    /// `env` as this planner must be scored on it: a policy's goal features (the target's,
    /// or the navigator's waypoint) and mover slots as in its training. Everything else,
    /// the episodes included, is `env`'s, so every planner still drives the same episodes.
    pub fn env_for<'a>(&self, env: &'a OmniWheelConfig) -> Cow<'a, OmniWheelConfig> {
        let (goal, movers) = match self {
            Planner::Policy(p) => (p.goal, p.movers),
            Planner::Onnx(o) => (o.goal, o.movers),
            _ => return Cow::Borrowed(env),
        };
        if goal == env.observation.goal && movers == env.observation.movers {
            return Cow::Borrowed(env);
        }
        let mut e = env.clone();
        e.observation.goal = goal;
        e.observation.movers = movers;
        Cow::Owned(e)
    }

    pub fn name(&self) -> String {
        match self {
            Planner::GoToGoal => "go-to-goal".into(),
            Planner::Apf(_) => "APF".into(),
            Planner::AStar(c) => AStar::new(*c).name(),
            Planner::Dwa(_) => "DWA".into(),
            Planner::Mppi(c) => Mppi::new(*c).name(),
            Planner::Orca(_) => "ORCA".into(),
            Planner::Policy(p) => p.name.clone(),
            Planner::Onnx(o) => o.name.clone(),
        }
    }

    /// A fresh controller for episodes of `env`. Each worker thread builds its own: burn
    /// models and planner scratch space are not shared.
    pub fn build(
        &self,
        backend: Backend,
        env: &OmniWheelConfig,
    ) -> anyhow::Result<Box<dyn Controller>> {
        let obs_dim = ObservationLayout::of(env).dim();
        Ok(match self {
            Planner::GoToGoal => Box::new(GoToGoal::new(env.robot.limits)),
            Planner::Apf(c) => Box::new(Apf::new(*c)),
            Planner::AStar(c) => Box::new(AStar::new(*c)),
            Planner::Dwa(c) => Box::new(Dwa::new(*c)),
            Planner::Mppi(c) => Box::new(Mppi::new(*c)),
            Planner::Orca(c) => Box::new(Orca::new(*c)),
            Planner::Policy(p) => Box::new(
                AnyController::load(&p.checkpoint, obs_dim, ACTION_DIM, backend.device())?
                    .with_name(p.name.clone())
                    .with_actions(p.actions),
            ),
            Planner::Onnx(o) => Box::new(omninav_deploy::OnnxController::new(
                omninav_deploy::OnnxPolicy::load(&o.model)?,
                o.name.clone(),
            )),
        })
    }
}

/// One episode per seed of `planner` on `env`, spread over `jobs` threads. Episodes
/// are independent (each resets the environment with its seed and the controller), so
/// the records — timing fields aside — do not depend on `jobs`; they come back in
/// seed order.
pub fn run_episodes(
    planner: &Planner,
    env: &OmniWheelConfig,
    seeds: &[u64],
    backend: Backend,
    jobs: usize,
    bar: &dyn Task,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let env = &*planner.env_for(env);
    let jobs = jobs.clamp(1, seeds.len().max(1));
    let wins = Mutex::new(0usize);
    let done = Mutex::new(0usize);
    let mut slots: Vec<Option<EpisodeRecord>> = vec![None; seeds.len()];
    let results: Vec<anyhow::Result<Vec<(usize, EpisodeRecord)>>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs)
            .map(|w| {
                let (wins, done) = (&wins, &done);
                s.spawn(move || -> anyhow::Result<Vec<(usize, EpisodeRecord)>> {
                    let mut ctl = planner.build(backend, env)?;
                    let mut out = Vec::new();
                    for (i, &seed) in seeds.iter().enumerate().skip(w).step_by(jobs) {
                        let e = evaluate(ctl.as_mut(), env, &[seed], false)?;
                        let r = e.records.into_iter().next().expect("one seed, one record");
                        let (mut k, mut n) = (wins.lock().unwrap(), done.lock().unwrap());
                        *k += r.success as usize;
                        *n += 1;
                        bar.set_message(format!("success {:.1}%", 100.0 * *k as f64 / *n as f64));
                        bar.inc(1);
                        out.push((i, r));
                    }
                    Ok(out)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|h| h.join().expect("evaluation worker panicked"))
            .collect()
    });
    for r in results {
        for (i, rec) in r? {
            slots[i] = Some(rec);
        }
    }
    Ok(slots
        .into_iter()
        .map(|r| r.expect("every seed ran"))
        .collect())
}

/// `v` as one CSV field (RFC 4180): quoted when it holds a comma, a quote or a line
/// break, as the arms' names of the protocol study do ("PPO-GRU, raw obs").
pub fn csv_field(v: &str) -> std::borrow::Cow<'_, str> {
    if v.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", v.replace('"', "\"\"")).into()
    } else {
        v.into()
    }
}

/// Per-episode records as CSV, one row per episode, every reward term a column.
pub fn records_csv(records: &[EpisodeRecord], extra: &[(&str, String)]) -> String {
    let mut s = String::new();
    for (k, _) in extra {
        write!(s, "{k},").unwrap();
    }
    s.push_str(
        "seed,success,collisions,contact_steps,mover_contact_steps,targets_reached,targets,steps,timed_out,idle_steps,reward,path_length,turning,mean_linear_speed,mean_heading_error,mean_plan_us,max_plan_us",
    );
    for n in RewardTerms::NAMES {
        write!(s, ",{n}").unwrap();
    }
    s.push_str(",error\n");
    for r in records {
        for (_, v) in extra {
            write!(s, "{},", csv_field(v)).unwrap();
        }
        write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{:.3},{:.3},{:.3},{:.4},{:.4},{:.2},{:.2}",
            r.seed,
            r.success,
            r.collisions,
            r.contact_steps,
            r.mover_contact_steps,
            r.targets_reached,
            r.targets,
            r.steps,
            r.timed_out,
            r.idle_steps,
            r.reward,
            r.path_length,
            r.turning,
            r.mean_linear_speed,
            r.mean_heading_error,
            r.mean_plan_us,
            r.max_plan_us
        )
        .unwrap();
        for t in r.terms.values() {
            write!(s, ",{t:.3}").unwrap();
        }
        writeln!(s, ",{}", r.error.as_deref().unwrap_or("").replace(',', ";")).unwrap();
    }
    s
}

/// The CPU's model name as the OS reports it (`/proc/cpuinfo` on Linux), with the
/// instruction-set extensions that change which kernels the matrix products take and
/// the L1 data cache (size, associativity) that gemm sizes its blocks from.
pub fn cpu_model() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines()
            .find(|l| l.starts_with(key))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    };
    let name = field("model name").unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let flags = field("flags").unwrap_or_default();
    let simd: Vec<&str> = ["avx2", "fma", "avx512f"]
        .into_iter()
        .filter(|f| flags.split_whitespace().any(|x| x == *f))
        .collect();
    // gemm sizes its blocks from the L1d (docs/RELIABILITY.md), so a result names it.
    let l1d = ["index0", "index1"].iter().find_map(|i| {
        let dir = std::path::Path::new("/sys/devices/system/cpu/cpu0/cache").join(i);
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).ok();
        if read("type")?.trim() != "Data" {
            return None;
        }
        let ways = read("ways_of_associativity").unwrap_or_default();
        Some(format!("L1d {} {}-way", read("size")?.trim(), ways.trim()))
    });
    let features: Vec<String> = simd.iter().map(|s| s.to_string()).chain(l1d).collect();
    if features.is_empty() {
        name
    } else {
        format!("{name} ({})", features.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_policy_is_scored_with_the_goal_features_it_was_trained_on() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env");
        let nav = OmniWheelConfig::load(&configs.join("train-navigator.ron")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // A training run's folder: env.ron above checkpoint/.
        let run = dir.path().join("run");
        std::fs::create_dir_all(run.join("checkpoint")).unwrap();
        std::fs::write(run.join("env.ron"), ron::to_string(&nav).unwrap()).unwrap();
        let goal = trained_observation(&run.join("checkpoint")).unwrap().goal;
        assert_eq!(goal, nav.observation.goal);
        assert!(goal.waypoint().is_some());
        // No env.ron at all: the target, as every policy before issue 31.
        assert_eq!(
            trained_observation(dir.path()).unwrap(),
            ObservationConfig::default()
        );

        let table6 = OmniWheelConfig::load(&configs.join("table6.ron")).unwrap();
        let policy = |goal| {
            Planner::Policy(PolicyRef {
                name: "p".into(),
                kind: PolicyKind::Gru,
                checkpoint: run.clone(),
                steps: 0,
                model_hash: String::new(),
                actions: ActionMode::Mean,
                goal,
                movers: None,
            })
        };
        let scored = policy(goal).env_for(&table6).into_owned();
        assert_eq!(scored.observation.goal, goal);
        // Everything but the goal features is the family's.
        let mut back = scored.clone();
        back.observation.goal = GoalFeatures::Target;
        assert_eq!(back, table6);
        assert!(matches!(
            policy(GoalFeatures::Target).env_for(&table6),
            Cow::Borrowed(_)
        ));
        assert!(matches!(Planner::GoToGoal.env_for(&nav), Cow::Borrowed(_)));
        // The cache key of a target policy is as before issue 31.
        let key = serde_json::to_string(&policy(GoalFeatures::Target)).unwrap();
        assert!(!key.contains("goal") && !key.contains("movers"), "{key}");
    }

    #[test]
    fn a_policy_trained_on_tracked_movers_is_scored_with_them() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env");
        let trained = OmniWheelConfig::load(&configs.join("train-navigator-movers.ron")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("env.ron"),
            ron::to_string(&trained).unwrap(),
        )
        .unwrap();
        let seen = trained_observation(dir.path()).unwrap();
        assert!(seen.movers.is_some());
        let policy = Planner::Policy(PolicyRef {
            name: "p".into(),
            kind: PolicyKind::Gru,
            checkpoint: dir.path().to_path_buf(),
            steps: 0,
            model_hash: String::new(),
            actions: ActionMode::Mean,
            goal: seen.goal,
            movers: seen.movers,
        });
        let doorways = OmniWheelConfig::load(&configs.join("doorways.ron")).unwrap();
        let scored = policy.env_for(&doorways).into_owned();
        assert_eq!(scored.observation.movers, trained.observation.movers);
        assert_eq!(
            ObservationLayout::of(&scored).dim(),
            ObservationLayout::of(&trained).dim()
        );
        let mut back = scored;
        back.observation.goal = doorways.observation.goal;
        back.observation.movers = None;
        assert_eq!(back, doorways);
    }

    #[test]
    fn records_do_not_depend_on_the_number_of_workers() {
        let env = OmniWheelConfig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/env/table6.ron"),
        )
        .unwrap();
        let seeds: Vec<u64> = (0..5).collect();
        let planner = Planner::Apf(ApfConfig::default());
        let bar = crate::progress::Quiet;
        let strip = |mut rs: Vec<EpisodeRecord>| {
            for r in &mut rs {
                r.mean_plan_us = 0.0;
                r.max_plan_us = 0.0;
            }
            rs
        };
        let one = strip(run_episodes(&planner, &env, &seeds, Backend::default(), 1, &bar).unwrap());
        let three =
            strip(run_episodes(&planner, &env, &seeds, Backend::default(), 3, &bar).unwrap());
        assert_eq!(one, three);
        assert_eq!(
            one.iter().map(|r| r.seed).collect::<Vec<_>>(),
            seeds,
            "seed order"
        );
    }

    #[test]
    fn csv_has_one_row_per_record_and_the_extra_columns() {
        let r = EpisodeRecord {
            seed: 7,
            success: true,
            collisions: 0,
            targets_reached: 1,
            targets: 1,
            steps: 10,
            reward: 1.0,
            terms: RewardTerms::default(),
            path_length: 2.0,
            timed_out: false,
            contact_steps: 0,
            mover_contact_steps: 0,
            idle_steps: 3,
            turning: 0.5,
            mean_linear_speed: 1.0,
            mean_heading_error: 0.1,
            mean_plan_us: 1.0,
            max_plan_us: 2.0,
            error: Some("a, b".into()),
        };
        let csv = records_csv(&[r.clone(), r.clone()], &[("speed", "1.5".into())]);
        let lines: Vec<_> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("speed,seed,success"));
        assert!(lines[1].starts_with("1.5,7,true"));
        assert_eq!(
            lines[0].split(',').count(),
            lines[1].split(',').count(),
            "the comma in the error is escaped"
        );
        // A label with a comma is one quoted field.
        let csv = records_csv(
            std::slice::from_ref(&r),
            &[("planner", "PPO, raw obs".into())],
        );
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("\"PPO, raw obs\",7,true")
        );
        assert_eq!(csv_field("a \"b\""), "\"a \"\"b\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
