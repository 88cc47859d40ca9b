//! Experiment profiles: every budget, episode count and grid of the paper's experiments
//! and of the studies beyond it, read from `configs/experiments/<profile>.ron`, and the
//! experiments themselves by name.
//!
//! This is the one module that knows every study: it reads the whole file (each
//! section's type lives beside its study), builds the [`Ctx`] from the shared part, and
//! runs an experiment, or all of the paper's in order ([`Lab::reproduce`]).

use crate::ctx::Ctx;
use crate::files::write_atomic;
use crate::options::{RunOptions, configs_dir, shown};
use crate::progress::Progress;
use crate::report::{publish, publish_study, write_overview};
use crate::settings::{BaselineFiles, PolicyFiles, Settings};
use crate::studies::{ablation, compare, dynamic, generalise, memory, protocol, regime, sweep};
use crate::units::{Origin, Plan, Planning, UnitFile, Work, read_unit, resolve, units_dir};
use anyhow::Context;
use omninav_agent::ActionMode;
use omninav_env::config::{ConfigError, load_ron};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One profile: every experiment's budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Training seeds per learned policy; tables report mean and spread over them.
    pub seeds: usize,
    /// Episode k of an evaluation uses seed `first_seed + k`, for every planner.
    #[serde(default)]
    pub first_seed: u64,
    /// Caps every evaluation episode (the smoke profile's shortcut); `None` keeps each
    /// environment file's own limit.
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// How the learned policies are scored: `Mean` (the default) or `Sampled` (seeded per
    /// episode). docs/AGENT.md says why the default is what it is.
    #[serde(default)]
    pub policy_actions: ActionMode,
    pub policies: PolicyFiles,
    /// A folder of pretrained policies (`<slug>-seed<k>/` with model.bpk, state.json,
    /// env.ron, metrics.csv), relative to this file. A policy there of exactly the
    /// profile's config and environment is used instead of training one (`--retrain`
    /// trains anyway); a missing or different one is trained as usual.
    #[serde(default)]
    pub pretrained: Option<String>,
    pub baselines: BaselineFiles,
    pub ablation: ablation::Ablation,
    pub compare_baselines: compare::CompareBaselines,
    pub dynamic_test: dynamic::DynamicTest,
    pub sweep_friction_inertia: sweep::SweepFrictionInertia,
    /// The evaluation-protocol study (`cargo xtask protocol-study`); optional in a
    /// profile of your own.
    #[serde(default)]
    pub protocol_study: Option<protocol::ProtocolStudy>,
    /// The memory ablation (`cargo xtask memory-ablation`, issue 16); optional in a
    /// profile of your own.
    #[serde(default)]
    pub memory_ablation: Option<memory::MemoryAblation>,
    /// The generalisation study (`cargo xtask generalise`, issue 15); optional in a
    /// profile of your own.
    #[serde(default)]
    pub generalise: Option<generalise::Generalise>,
    /// The regime study (`cargo xtask regime-study`, issue 28); optional in a profile of
    /// your own.
    #[serde(default)]
    pub regime_study: Option<regime::RegimeStudy>,
}

impl Profile {
    /// The part every study shares.
    pub fn settings(&self) -> Settings {
        Settings {
            seeds: self.seeds,
            first_seed: self.first_seed,
            max_steps: self.max_steps,
            policy_actions: self.policy_actions,
            policies: self.policies.clone(),
            pretrained: self.pretrained.clone(),
            baselines: self.baselines.clone(),
        }
    }

    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let p: Profile = load_ron(path)?;
        p.validate(path)?;
        Ok(p)
    }

    fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let at_least_one = |field: &str, v: u64| {
            if v == 0 {
                Err(ConfigError::invalid(file, field, "must be at least 1"))
            } else {
                Ok(())
            }
        };
        at_least_one("seeds", self.seeds as u64)?;
        at_least_one("ablation.table_episodes", self.ablation.table_episodes)?;
        at_least_one(
            "compare_baselines.nonconvex_episodes",
            self.compare_baselines.nonconvex_episodes,
        )?;
        at_least_one(
            "compare_baselines.speed_episodes",
            self.compare_baselines.speed_episodes,
        )?;
        at_least_one("dynamic_test.episodes", self.dynamic_test.episodes)?;
        at_least_one(
            "sweep_friction_inertia.episodes",
            self.sweep_friction_inertia.episodes,
        )?;
        if self.max_steps == Some(0) {
            return Err(ConfigError::invalid(
                file,
                "max_steps",
                "must be at least 1",
            ));
        }
        self.compare_baselines
            .speeds
            .validate(file, "compare_baselines.speeds")?;
        if self.compare_baselines.speeds.from < 0.0 {
            return Err(ConfigError::invalid(
                file,
                "compare_baselines.speeds",
                "speeds must not be negative",
            ));
        }
        let cb = &self.compare_baselines;
        if let Some(n) = cb.rival_episodes {
            at_least_one("compare_baselines.rival_episodes", n)?;
            if n > cb.speed_episodes {
                return Err(ConfigError::invalid(
                    file,
                    "compare_baselines.rival_episodes",
                    "the rivals' episodes are the first of the speed sweep's: at most speed_episodes",
                ));
            }
        }
        if let Some(g) = &cb.rival_speeds {
            g.validate(file, "compare_baselines.rival_speeds")?;
            if let Some(v) = g.values().into_iter().find(|v| !cb.speeds.contains(*v)) {
                return Err(ConfigError::invalid(
                    file,
                    "compare_baselines.rival_speeds",
                    format!("{v} m/s is not one of compare_baselines.speeds"),
                ));
            }
        }
        if let Some(p) = &self.protocol_study {
            p.validate(file)?;
        }
        if let Some(m) = &self.memory_ablation {
            m.validate(file, &self.policies)?;
        }
        if let Some(g) = &self.generalise {
            g.validate(file, &self.policies)?;
        }
        if let Some(r) = &self.regime_study {
            r.validate(file, &self.policies)?;
        }
        let s = &self.sweep_friction_inertia;
        s.taus.validate(file, "sweep_friction_inertia.taus")?;
        s.mus.validate(file, "sweep_friction_inertia.mus")?;
        if s.taus.from <= 0.0 || s.mus.from <= 0.0 {
            return Err(ConfigError::invalid(
                file,
                "sweep_friction_inertia",
                "tau and mu must be positive",
            ));
        }
        Ok(())
    }
}

/// The experiments a profile runs, each with its own command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Experiment {
    /// E1a–E1c: Fig. 10–11 and Table 6.
    Ablation,
    /// E2a–E2d: Fig. 12–15.
    CompareBaselines,
    /// E3: Table 7, Fig. 16–18.
    DynamicTest,
    /// E4a–E4b: Fig. 19–23.
    SweepFrictionInertia,
    /// Not in the paper: observation normalisation on/off, mean vs sampled actions.
    ProtocolStudy,
    /// Not in the paper (issue 16): when does memory matter?
    MemoryAblation,
    /// Not in the paper (issue 15): a generalist among trap and corridor families.
    Generalise,
    /// Not in the paper (issue 28): which reading of the paper gives its numbers?
    RegimeStudy,
}

impl Experiment {
    /// The paper's experiments, in the order [`reproduce`] runs them.
    pub const PAPER: [Experiment; 4] = [
        Experiment::Ablation,
        Experiment::CompareBaselines,
        Experiment::DynamicTest,
        Experiment::SweepFrictionInertia,
    ];

    /// Every experiment and study, each with its own command.
    pub const ALL: [Experiment; 8] = [
        Experiment::Ablation,
        Experiment::CompareBaselines,
        Experiment::DynamicTest,
        Experiment::SweepFrictionInertia,
        Experiment::ProtocolStudy,
        Experiment::MemoryAblation,
        Experiment::Generalise,
        Experiment::RegimeStudy,
    ];

    /// Its command's and its results folder's name.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Ablation => ablation::NAME,
            Experiment::CompareBaselines => compare::NAME,
            Experiment::DynamicTest => dynamic::NAME,
            Experiment::SweepFrictionInertia => sweep::NAME,
            Experiment::ProtocolStudy => protocol::NAME,
            Experiment::MemoryAblation => memory::NAME,
            Experiment::Generalise => generalise::NAME,
            Experiment::RegimeStudy => regime::NAME,
        }
    }
}

/// A profile opened for running: the context every study is handed and the whole file.
pub struct Lab {
    pub ctx: Ctx,
    pub profile: Profile,
}

impl Lab {
    /// Reads the profile `options` name (with its overrides applied) and sets up the run.
    pub fn open(options: &RunOptions, progress: Arc<dyn Progress>) -> anyhow::Result<Self> {
        if !options.backend.available() {
            anyhow::bail!(
                "backend {:?} is not compiled in: run with `cargo run --release -p xtask --features {} -- ...`",
                options.backend,
                options.backend.feature()
            );
        }
        let (profile_path, profile_name) = match &options.config {
            Some(p) => (
                p.clone(),
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "custom".into()),
            ),
            None => {
                let name = format!("{:?}", options.profile).to_lowercase();
                (configs_dir().join(format!("experiments/{name}.ron")), name)
            }
        };
        let mut profile = Profile::load(&profile_path)?;
        if let Some(s) = options.seeds {
            anyhow::ensure!(s >= 1, "--seeds must be at least 1");
            profile.seeds = s;
        }
        if let Some(a) = options.actions {
            profile.policy_actions = a;
        }
        if options.no_pretrained {
            profile.pretrained = None;
        }
        let ctx = Ctx::new(
            options,
            profile_path,
            profile_name,
            profile.settings(),
            serde_json::to_value(&profile)?,
            progress,
        );
        Ok(Self { ctx, profile })
    }

    /// Runs one experiment (skipped when its folder is complete for its inputs).
    pub fn run(&self, experiment: Experiment) -> anyhow::Result<()> {
        let (ctx, p) = (&self.ctx, &self.profile);
        let missing =
            |section: &str| format!("{} has no {section} section", shown(&ctx.profile_path));
        match experiment {
            Experiment::Ablation => ablation::run(ctx, &p.ablation),
            Experiment::CompareBaselines => compare::run(ctx, &p.compare_baselines),
            Experiment::DynamicTest => dynamic::run(ctx, &p.dynamic_test),
            Experiment::SweepFrictionInertia => sweep::run(ctx, &p.sweep_friction_inertia),
            Experiment::ProtocolStudy => {
                let sec = p
                    .protocol_study
                    .as_ref()
                    .with_context(|| missing("protocol_study"))?;
                protocol::run(ctx, sec)
            }
            Experiment::MemoryAblation => {
                let sec = p
                    .memory_ablation
                    .as_ref()
                    .with_context(|| missing("memory_ablation"))?;
                memory::run(ctx, sec)
            }
            Experiment::Generalise => {
                let sec = p
                    .generalise
                    .as_ref()
                    .with_context(|| missing("generalise"))?;
                generalise::run(ctx, sec)
            }
            Experiment::RegimeStudy => {
                let sec = p
                    .regime_study
                    .as_ref()
                    .with_context(|| missing("regime_study"))?;
                regime::run(ctx, sec)
            }
        }
    }

    /// The work units of `experiments` (one command: `command`), found by running them in
    /// planning mode (see [`crate::units`]); each pending unit's file is written to
    /// `<out>/units/<id>.json` for `run-unit`, and the plan to
    /// `<out>/units/plan-<command>-<profile>.json`.
    pub fn plan(mut self, experiments: &[Experiment], command: &str) -> anyhow::Result<Plan> {
        let o = &self.ctx.options;
        anyhow::ensure!(
            !o.retrain && !o.force && !o.assemble,
            "plan lists the work a run would do: --retrain, --force and --assemble do not apply"
        );
        let origin = Origin {
            profile: std::path::absolute(&self.ctx.profile_path)?,
            seeds: o.seeds,
            actions: o.actions,
            backend: o.backend,
            no_pretrained: o.no_pretrained,
        };
        self.ctx.planning = Some(Planning::new(origin)?);
        for &e in experiments {
            self.run(e)?;
        }
        let planning = self.ctx.planning.take().expect("set above");
        let out = std::path::absolute(&self.ctx.options.out)?;
        let (plan, files) = planning.finish(command, &self.ctx.results_name(), &out);
        let dir = units_dir(&out);
        for f in &files {
            write_atomic(
                &dir.join(format!("{}.json", f.id)),
                &serde_json::to_vec_pretty(f)?,
            )?;
        }
        write_atomic(
            &dir.join(format!("plan-{command}-{}.json", plan.profile)),
            &serde_json::to_vec_pretty(&plan)?,
        )?;
        Ok(plan)
    }

    /// Runs the unit `id` that `plan` wrote under `out`: trains its policy or computes its
    /// cell into the cache, where the command then finds it. A unit already done returns
    /// at once; one that another process is running is waited for, not run twice.
    pub fn run_unit(
        out: &Path,
        id: &str,
        jobs: Option<usize>,
        progress: Arc<dyn Progress>,
    ) -> anyhow::Result<UnitFile> {
        let unit = read_unit(out, id)?;
        let o = &unit.origin;
        let options = RunOptions {
            config: Some(o.profile.clone()),
            seeds: o.seeds,
            out: out.to_path_buf(),
            backend: o.backend,
            jobs,
            actions: o.actions,
            no_pretrained: o.no_pretrained,
            ..RunOptions::new(crate::ProfileName::Smoke)
        };
        let lab = Lab::open(&options, progress)?;
        let ctx = &lab.ctx;
        match &unit.work {
            Work::Train {
                label,
                slug,
                config,
                k,
                ..
            } => {
                ctx.trained(label, slug, config, *k)?;
            }
            Work::Snapshots { arm, k, .. } => {
                let sec =
                    lab.profile.protocol_study.as_ref().with_context(|| {
                        format!("{} has no protocol_study", o.profile.display())
                    })?;
                protocol::train_unit(ctx, sec, arm, *k)?;
            }
            Work::Cell {
                dir,
                key,
                planner,
                env,
                seeds,
            } => {
                ctx.episodes(&out.join(dir), key, &resolve(planner)?, env, seeds)?;
            }
        }
        Ok(unit)
    }

    /// Copies study `e`'s outputs (one `reproduce` does not run) to `<dest>/<study>/` and
    /// lists it in `<dest>/README.md` ([`crate::report::publish_study`]).
    pub fn publish_study(&self, e: Experiment, dest: &Path) -> anyhow::Result<()> {
        let paper = Experiment::PAPER.map(Experiment::name);
        publish_study(&self.ctx, e.name(), &paper, dest)?;
        self.ctx
            .note(&format!("published: {}", dest.join(e.name()).display()));
        Ok(())
    }

    /// Every experiment of the paper in order, sharing the trained policies, then the
    /// overview of which claims hold (and, with `publish`, a copy of every report,
    /// summary and figure with the overview as README.md). Returns the overview's path.
    pub fn reproduce(&self, publish_to: Option<&Path>) -> anyhow::Result<PathBuf> {
        for e in Experiment::PAPER {
            self.run(e)?;
        }
        let ctx = &self.ctx;
        let all = Experiment::PAPER.map(Experiment::name);
        let profile = ctx.results_name();
        let overview = ctx.options.out.join(format!("overview-{profile}.md"));
        write_overview(ctx, &all, &overview, |e| format!("{e}/{profile}/report.md"))?;
        ctx.note(&format!("overview: {}", overview.display()));
        if let Some(dest) = publish_to {
            publish(ctx, &all, dest)?;
            ctx.note(&format!("published: {}", dest.display()));
        }
        Ok(overview)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_profiles_load_and_the_paper_profile_has_the_papers_grids() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments");
        for name in ["smoke", "quick", "paper"] {
            Profile::load(&dir.join(format!("{name}.ron"))).unwrap();
        }
        let paper = Profile::load(&dir.join("paper.ron")).unwrap();
        assert_eq!(paper.ablation.table_episodes, 100);
        assert_eq!(paper.dynamic_test.episodes, 200);
        assert_eq!(paper.compare_baselines.map_seed, 1008);
        assert_eq!(paper.compare_baselines.speed_episodes, 200);
        assert_eq!(paper.compare_baselines.speeds.values().len(), 41);
        let s = &paper.sweep_friction_inertia;
        assert_eq!((s.taus.values().len(), s.mus.values().len()), (9, 8));
        assert_eq!(s.episodes, 100);
        // The memory ablation: its own seeds (issue 16 asks for at least 3), Table 6 first.
        let quick = Profile::load(&dir.join("quick.ron")).unwrap();
        for p in [&quick, &paper] {
            let m = p.memory_ablation.as_ref().unwrap();
            assert!(m.seeds >= 3);
            assert_eq!(m.conditions[0].env, "../env/table6.ron");
            assert_eq!(m.conditions.len(), 6);
            assert_eq!(
                m.policies[0].config, p.policies.ppo,
                "PPO reuses the main policies"
            );
        }
        let under = quick.memory_ablation.unwrap().trained_under;
        let under: Vec<(&str, usize)> = under
            .iter()
            .map(|u| (u.condition.as_str(), u.policies.len()))
            .collect();
        assert_eq!(under, [("30% dropout", 4), ("120° FoV", 4)]);
    }

    #[test]
    fn a_bad_memory_ablation_field_is_an_error_naming_it() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments/smoke.ron");
        let smoke = Profile::load(&file).unwrap();
        type Edit = dyn Fn(&mut memory::MemoryAblation);
        let err = |edit: &Edit| {
            let mut p = smoke.clone();
            edit(p.memory_ablation.as_mut().unwrap());
            p.validate(&file).unwrap_err().to_string()
        };
        let cases: [(&str, &Edit); 8] = [
            ("memory_ablation.seeds", &|m| m.seeds = 0),
            ("memory_ablation.episodes", &|m| m.episodes = 0),
            ("memory_ablation.speeds", &|m| m.speeds.step = 0.0),
            ("memory_ablation.conditions", &|m| m.conditions.clear()),
            ("memory_ablation.policies", &|m| {
                m.policies[1].slug = m.policies[0].slug.clone()
            }),
            // `ppo` is the main PPO's folder: another config there would fight over it.
            ("memory_ablation.policies", &|m| {
                m.policies[0].config = "../train/smoke-ppo-stack.ron".into()
            }),
            ("memory_ablation.trained_under[0].condition", &|m| {
                m.trained_under[0].condition = "nowhere".into()
            }),
            // A second entry reusing the first one's folders.
            ("memory_ablation.trained_under[1].policies", &|m| {
                let again = m.trained_under[0].clone();
                m.trained_under.push(again)
            }),
        ];
        for (field, edit) in cases {
            let e = err(edit);
            assert!(e.contains(field), "{field}: {e}");
        }
        let text = std::fs::read_to_string(&file).unwrap().replace(
            "speed_episodes: 2,\n        trained_under",
            "speed_episodes: 2,\n        colour: 1,\n        trained_under",
        );
        assert!(text.contains("colour"));
        let e = omninav_env::config::parse_ron::<Profile>(&text, &file).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
    }

    #[test]
    fn a_bad_regime_study_field_is_an_error_naming_it() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments/smoke.ron");
        let smoke = Profile::load(&file).unwrap();
        type Edit = dyn Fn(&mut regime::RegimeStudy);
        let err = |edit: &Edit| {
            let mut p = smoke.clone();
            edit(p.regime_study.as_mut().unwrap());
            p.validate(&file).unwrap_err().to_string()
        };
        let cases: [(&str, &Edit); 7] = [
            ("regime_study.seeds", &|r| r.seeds = 0),
            ("regime_study.episodes", &|r| r.episodes = 0),
            ("regime_study.tolerance", &|r| r.tolerance = 1.5),
            ("regime_study.readings", &|r| r.readings.clear()),
            ("regime_study.readings[1]", &|r| {
                r.readings[1].ppo.slug = r.readings[0].ppo_gru.slug.clone()
            }),
            // `ppo` is the main PPO's folder: another config there would retrain it.
            ("regime_study.readings[1]", &|r| {
                r.readings[1].ppo.slug = "ppo".into();
                r.readings[0].ppo.slug = "other".into();
            }),
            ("regime_study.readings[1].predicted", &|r| {
                r.readings[1].predicted[0].id = "F9".into()
            }),
        ];
        for (field, edit) in cases {
            let e = err(edit);
            assert!(e.contains(field), "{field}: {e}");
        }
    }

    #[test]
    fn shipped_regime_study_sections_load_with_their_configs() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments");
        for name in ["smoke", "quick", "paper"] {
            let p = Profile::load(&dir.join(format!("{name}.ron"))).unwrap();
            let r = p.regime_study.as_ref().unwrap();
            assert_eq!(r.readings[0].name, "default", "{name}: the default first");
            assert_eq!(r.readings[0].ppo.config, p.policies.ppo, "{name}");
            assert_eq!(r.readings[0].ppo_gru.config, p.policies.ppo_gru, "{name}");
            for reading in &r.readings {
                for c in [&reading.ppo.config, &reading.ppo_gru.config] {
                    let path = dir.join(c);
                    let t = omninav_agent::TrainConfig::load(&path).unwrap();
                    omninav_env::OmniWheelConfig::load(&t.env_path(&path)).unwrap();
                }
                omninav_env::OmniWheelConfig::load(&dir.join(&reading.table_env)).unwrap();
            }
        }
        // The paper profile's predictions are the pre-registration's: every new reading
        // has one for each fingerprint.
        let p = Profile::load(&dir.join("paper.ron")).unwrap();
        for reading in &p.regime_study.unwrap().readings[1..] {
            let ids: Vec<&str> = reading.predicted.iter().map(|x| x.id.as_str()).collect();
            assert_eq!(ids, regime::Fingerprint::ID, "{}", reading.name);
        }
    }

    #[test]
    fn shipped_generalise_sections_load_with_their_configs() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments");
        for name in ["smoke", "quick", "paper"] {
            let p = Profile::load(&dir.join(format!("{name}.ron"))).unwrap();
            let g = p.generalise.as_ref().unwrap();
            assert_eq!(g.open_map.config, p.policies.ppo_gru, "{name}");
            if name != "smoke" {
                assert!(g.seeds >= 3, "issue 15 asks for at least 3 training seeds");
                assert_eq!(g.episodes, 100);
            }
            // Every file the section names loads, so a typo fails here, not an hour in.
            let rel = |r: &str| dir.join(r);
            let mut configs = vec![&g.generalist.config, &g.open_map.config];
            configs.extend(g.unseen.as_ref().map(|u| &u.config));
            if let Some(n) = &g.navigator {
                configs.extend(n.policies().into_iter().map(|p| &p.config));
                omninav_env::OmniWheelConfig::load(&rel(&n.speed_env)).unwrap();
            }
            // The paper profile's generalise is issue 31's: the navigator, no unseen set.
            assert_eq!(g.navigator.is_some(), name != "quick", "{name}");
            assert_eq!(g.unseen.is_some(), name != "paper", "{name}");
            for c in configs {
                let path = rel(c);
                let t = omninav_agent::TrainConfig::load(&path).unwrap();
                omninav_env::OmniWheelConfig::load(&t.env_path(&path)).unwrap();
            }
            for f in &g.families {
                omninav_env::OmniWheelConfig::load(&rel(&f.env)).unwrap();
            }
            omninav_env::OmniWheelConfig::load(&rel(&g.sweep.env)).unwrap();
            // Issue 15's nine families first, in their order; then the held-out ones.
            let kinds: Vec<_> = g.families.iter().take(9).map(|f| f.kind).collect();
            use generalise::FamilyKind::*;
            assert_eq!(
                kinds,
                [
                    Fixed, Trap, Trap, Trap, Corridor, Corridor, Open, Structured, Structured
                ]
            );
            assert!(g.families[..9].iter().all(|f| !f.held_out), "{name}");
            if name == "paper" {
                // Issue 31: every family but E2a's fixed U-trap has movers.
                for f in &g.families[1..] {
                    let env = omninav_env::OmniWheelConfig::load(&rel(&f.env)).unwrap();
                    let s = env.scenario.scenario(0).unwrap();
                    assert!(!s.moving_obstacles.is_empty(), "{}", f.name);
                }
                assert!(g.families.iter().filter(|f| f.held_out).count() >= 5);
            }
        }
    }

    #[test]
    fn a_bad_generalise_field_is_an_error_naming_it() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments/smoke.ron");
        let smoke = Profile::load(&file).unwrap();
        type Edit = dyn Fn(&mut generalise::Generalise);
        let err = |edit: &Edit| {
            let mut p = smoke.clone();
            edit(p.generalise.as_mut().unwrap());
            p.validate(&file).unwrap_err().to_string()
        };
        let cases: [(&str, &Edit); 11] = [
            ("generalise.seeds", &|g| g.seeds = 0),
            ("generalise.episodes", &|g| g.episodes = 0),
            ("generalise.sweep.episodes", &|g| g.sweep.episodes = 0),
            ("generalise.sweep.taus", &|g| g.sweep.taus.step = 0.0),
            ("generalise.families", &|g| g.families.clear()),
            ("generalise.families", &|g| {
                g.families[1].name = g.families[0].name.clone()
            }),
            // The open-map policy is the profile's PPO-GRU, in its folder.
            ("generalise.open_map", &|g| {
                g.open_map.config = "../train/smoke-ppo-gru-general.ron".into()
            }),
            ("generalise.generalist", &|g| {
                g.generalist.slug = "ppo".into()
            }),
            ("generalise.unseen.left_out", &|g| {
                g.unseen.as_mut().unwrap().left_out = vec!["nowhere".into()]
            }),
            ("generalise.navigator", &|g| {
                g.navigator.as_mut().unwrap().targets[0].family = "nowhere".into()
            }),
            // Its claims rest on held-out families: a profile without one is refused.
            ("generalise.navigator", &|g| {
                g.families.iter_mut().for_each(|f| f.held_out = false)
            }),
        ];
        for (field, edit) in cases {
            let e = err(edit);
            assert!(e.contains(field), "{field}: {e}");
        }
        let text = std::fs::read_to_string(&file).unwrap().replace(
            "generalise: Some(\n        seeds: 1,",
            "generalise: Some(\n        seeds: 1,\n        colour: 1,",
        );
        assert!(text.contains("colour"));
        let e = omninav_env::config::parse_ron::<Profile>(&text, &file).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
    }

    #[test]
    fn a_bad_grid_is_an_error_naming_the_field() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments");
        let text = std::fs::read_to_string(dir.join("smoke.ron"))
            .unwrap()
            // The first is sweep_friction_inertia's; the generalise section has one too.
            .replacen("mus: (from: 0.2", "mus: (from: -0.2", 1);
        let file = dir.join("smoke.ron");
        let p: Profile = omninav_env::config::parse_ron(&text, &file).unwrap();
        let err = p.validate(&file).unwrap_err().to_string();
        assert!(err.contains("sweep_friction_inertia"), "{err}");
    }

    #[test]
    fn the_rivals_speeds_must_be_speeds_of_the_sweep() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/experiments/paper.ron");
        let paper = Profile::load(&file).unwrap();
        let mut p = paper.clone();
        p.compare_baselines.rival_speeds = Some(crate::settings::Grid {
            from: 0.05,
            to: 4.0,
            step: 0.5,
        });
        let err = p.validate(&file).unwrap_err().to_string();
        assert!(err.contains("compare_baselines.rival_speeds"), "{err}");
        let mut p = paper;
        p.compare_baselines.rival_episodes = Some(500);
        let err = p.validate(&file).unwrap_err().to_string();
        assert!(err.contains("compare_baselines.rival_episodes"), "{err}");
    }
}
