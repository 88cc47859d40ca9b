//! Experiment profiles: every budget, episode count and grid of the paper's experiments,
//! read from `configs/experiments/<profile>.ron`.

use omninav_agent::ActionMode;
use omninav_env::config::{ConfigError, load_ron};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Evenly spaced values `from, from + step, …, to` (both ends included).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub from: f32,
    pub to: f32,
    pub step: f32,
}

impl Grid {
    /// The grid's values, computed from the index so that 0.1-steps do not drift
    /// (0.30000001 would print and compare badly), rounded to 1e-6.
    pub fn values(&self) -> Vec<f32> {
        if self.step <= 0.0 || self.to < self.from {
            return vec![self.from];
        }
        let n = ((self.to - self.from) / self.step + 1e-3).floor() as usize;
        (0..=n)
            .map(|i| {
                let v = self.from as f64 + i as f64 * self.step as f64;
                ((v * 1e6).round() / 1e6) as f32
            })
            .collect()
    }

    pub(crate) fn validate(&self, file: &Path, field: &str) -> Result<(), ConfigError> {
        let finite = self.from.is_finite() && self.to.is_finite() && self.step.is_finite();
        if !finite || self.step <= 0.0 || self.to < self.from {
            return Err(ConfigError::invalid(
                file,
                field,
                format!(
                    "needs finite from <= to and step > 0, got from {} to {} step {}",
                    self.from, self.to, self.step
                ),
            ));
        }
        if self.values().len() > 10_000 {
            return Err(ConfigError::invalid(
                file,
                field,
                "more than 10000 grid points",
            ));
        }
        Ok(())
    }
}

/// Training configs of the two learned policies, relative to the profile file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFiles {
    pub ppo: String,
    pub ppo_gru: String,
}

/// Parameter files of the classical planners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineFiles {
    pub apf: String,
    pub astar: String,
    pub dwa: String,
}

/// E1a–E1c.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ablation {
    /// E1c's evaluation environment (Table 6).
    pub table_env: String,
    pub table_episodes: u64,
    /// E1b's crossing-obstacle scene.
    pub crossing_env: String,
}

/// E2a–E2d.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareBaselines {
    pub u_trap_env: String,
    pub nonconvex_env: String,
    pub nonconvex_episodes: u64,
    pub map_env: String,
    /// The E2c scene's seed (the paper's figure: 1008).
    pub map_seed: u64,
    pub speed_env: String,
    pub speeds: Grid,
    pub speed_episodes: u64,
}

/// E3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicTest {
    pub env: String,
    pub episodes: u64,
}

/// E4a–E4b.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFrictionInertia {
    pub env: String,
    /// τ for both the linear and the angular lag (s).
    pub taus: Grid,
    pub mus: Grid,
    pub episodes: u64,
    /// E4b's scene (μ 0.25, τ 0.4 in its realism file) and the seed of its episode.
    pub trajectory_env: String,
    pub trajectory_seed: u64,
}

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
    pub ablation: Ablation,
    pub compare_baselines: CompareBaselines,
    pub dynamic_test: DynamicTest,
    pub sweep_friction_inertia: SweepFrictionInertia,
    /// The evaluation-protocol study (`cargo xtask protocol-study`); optional in a
    /// profile of your own.
    #[serde(default)]
    pub protocol_study: Option<super::protocol::ProtocolStudy>,
    /// The memory ablation (`cargo xtask memory-ablation`, issue 16); optional in a
    /// profile of your own.
    #[serde(default)]
    pub memory_ablation: Option<super::memory::MemoryAblation>,
    /// The generalisation study (`cargo xtask generalise`, issue 15); optional in a
    /// profile of your own.
    #[serde(default)]
    pub generalise: Option<super::generalise::Generalise>,
}

impl Profile {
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
        if let Some(p) = &self.protocol_study {
            p.validate(file)?;
        }
        if let Some(m) = &self.memory_ablation {
            m.validate(file, &self.policies)?;
        }
        if let Some(g) = &self.generalise {
            g.validate(file, &self.policies)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_hit_both_ends_without_drift() {
        let taus = Grid {
            from: 0.05,
            to: 0.45,
            step: 0.05,
        }
        .values();
        assert_eq!(taus.len(), 9);
        assert_eq!(taus[5], 0.3);
        assert_eq!(*taus.last().unwrap(), 0.45);
        let speeds = Grid {
            from: 0.0,
            to: 4.0,
            step: 0.1,
        }
        .values();
        assert_eq!(speeds.len(), 41, "the paper's 0.0..4.0 step 0.1");
        assert_eq!(speeds[3], 0.3);
        let mus = Grid {
            from: 0.2,
            to: 0.9,
            step: 0.1,
        }
        .values();
        assert_eq!(mus, vec![0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]);
    }

    #[test]
    fn shipped_profiles_load_and_the_paper_profile_has_the_papers_grids() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/experiments");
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
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/experiments/smoke.ron");
        let smoke = Profile::load(&file).unwrap();
        type Edit = dyn Fn(&mut super::super::memory::MemoryAblation);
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
    fn shipped_generalise_sections_load_with_their_configs() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/experiments");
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
            let u = g.unseen.as_ref().unwrap();
            for c in [&g.generalist.config, &g.open_map.config, &u.config] {
                let path = rel(c);
                let t = omninav_agent::TrainConfig::load(&path).unwrap();
                omninav_env::OmniWheelConfig::load(&t.env_path(&path)).unwrap();
            }
            for f in &g.families {
                omninav_env::OmniWheelConfig::load(&rel(&f.env)).unwrap();
            }
            omninav_env::OmniWheelConfig::load(&rel(&g.sweep.env)).unwrap();
            let kinds: Vec<_> = g.families.iter().map(|f| f.kind).collect();
            use super::super::generalise::FamilyKind::*;
            assert_eq!(kinds, [Fixed, Trap, Trap, Trap, Corridor, Corridor, Open]);
        }
    }

    #[test]
    fn a_bad_generalise_field_is_an_error_naming_it() {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/experiments/smoke.ron");
        let smoke = Profile::load(&file).unwrap();
        type Edit = dyn Fn(&mut super::super::generalise::Generalise);
        let err = |edit: &Edit| {
            let mut p = smoke.clone();
            edit(p.generalise.as_mut().unwrap());
            p.validate(&file).unwrap_err().to_string()
        };
        let cases: [(&str, &Edit); 9] = [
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
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/experiments");
        let text = std::fs::read_to_string(dir.join("smoke.ron"))
            .unwrap()
            // The first is sweep_friction_inertia's; the generalise section has one too.
            .replacen("mus: (from: 0.2", "mus: (from: -0.2", 1);
        let file = dir.join("smoke.ron");
        let p: Profile = omninav_env::config::parse_ron(&text, &file).unwrap();
        let err = p.validate(&file).unwrap_err().to_string();
        assert!(err.contains("sweep_friction_inertia"), "{err}");
    }
}
