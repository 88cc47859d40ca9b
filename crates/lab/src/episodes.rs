//! Episodes as the experiments use them: the batches to run, the per-episode CSV, and
//! one recorded episode with what its figures read off it (path, time marks, turning,
//! the map it ran on).

use crate::planner::Trained;
use crate::planner::{self, Planner};
use omninav_agent::Backend;
use omninav_env::harness::{EpisodeRecord, TrajectoryStep, evaluate};
use omninav_env::{Env, OmniWheel, OmniWheelConfig};
use omninav_plot as plot;
use omninav_world::{Part, Scenario};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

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
        let csv = planner::records_csv(records, &cols);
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
    /// One episode of `planner` on `env` with episode seed `seed`, recorded step by step,
    /// with the scenario it ran on.
    pub fn record(
        planner: &Planner,
        env: &OmniWheelConfig,
        seed: u64,
        backend: Backend,
    ) -> anyhow::Result<Self> {
        let env = &*planner.env_for(env);
        let mut ctl = planner.build(backend, env)?;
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

    /// What a planning run draws in place of a recorded episode (see [`crate::units`]):
    /// the scenario of `seed`, a placeholder record, no steps.
    pub fn placeholder(
        planner: &Planner,
        env: &OmniWheelConfig,
        seed: u64,
    ) -> anyhow::Result<Self> {
        let env = &*planner.env_for(env);
        let mut probe = OmniWheel::new(env.clone())?;
        probe.reset(Some(seed))?;
        Ok(Episode {
            planner: planner.name(),
            record: crate::units::placeholder_record(seed),
            steps: vec![],
            scenario: probe.scenario().clone(),
        })
    }

    pub fn path(&self) -> Vec<(f64, f64)> {
        std::iter::once(self.scenario.start.position())
            .chain(self.steps.iter().map(|s| s.pose.position()))
            .map(|p| (p.x as f64, p.y as f64))
            .collect()
    }

    /// Time stamps every `every` seconds along the path (at most eight), the last at the
    /// episode's end. A stamp that would sit within 4% of the map's diagonal of a later
    /// one is left out: a robot stuck for minutes would otherwise pile its stamps on one
    /// spot, and the one kept there is the latest, so the figure says how long it stayed.
    pub fn marks(&self, dt: f32, every: f32) -> Vec<((f64, f64), String)> {
        let n = self.steps.len();
        if n == 0 {
            return vec![];
        }
        let stride = ((every / dt).round() as usize).max(n.div_ceil(8)).max(1);
        let diag = (self.scenario.bounds.max - self.scenario.bounds.min).length();
        let gap = 0.04 * diag;
        let mut at: Vec<usize> = (1..=n).filter(|i| i % stride == 0).map(|i| i - 1).collect();
        if at.last() != Some(&(n - 1)) {
            at.push(n - 1);
        }
        let mut kept: Vec<usize> = Vec::new();
        for &i in at.iter().rev() {
            let p = self.steps[i].pose.position();
            if kept
                .iter()
                .all(|&j| self.steps[j].pose.position().distance(p) >= gap)
            {
                kept.push(i);
            }
        }
        kept.reverse();
        kept.into_iter()
            .map(|i| {
                let s = &self.steps[i];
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
/// The drawn paths of `episodes` on a map figure: each planner's route with a mark
/// every 5 s (`dt` the step length).
pub fn path_draws(episodes: &[Episode], dt: f32) -> Vec<plot::PathDraw> {
    episodes
        .iter()
        .map(|e| plot::PathDraw {
            name: e.planner.clone(),
            points: e.path(),
            marks: e.marks(dt, 5.0),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_marks_end_at_the_episode_end_and_do_not_pile_up() {
        let env =
            OmniWheelConfig::load(&crate::options::configs_dir().join("env/u-trap.ron")).unwrap();
        let apf = Planner::Apf(omninav_baselines::ApfConfig::default());
        let e = Episode::record(&apf, &env, 0, Backend::default()).unwrap();
        let dt = env.episode.dt;
        let marks = e.marks(dt, 5.0);
        let end = format!("{:.0}s", e.steps.len() as f32 * dt);
        assert_eq!(marks.last().map(|m| m.1.clone()), Some(end), "{marks:?}");
        // No two stamps on top of each other.
        for (i, a) in marks.iter().enumerate() {
            for b in &marks[i + 1..] {
                let d = (a.0.0 - b.0.0).hypot(a.0.1 - b.0.1);
                assert!(d >= 0.04 * 25f64.hypot(20.0) - 1e-6, "{marks:?}");
            }
        }
    }
}
