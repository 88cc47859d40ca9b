//! One harness for every planner: a controller interface and one evaluation function
//! that scores any controller on the same seeded OmniWheel episodes.

use crate::config::OmniWheelConfig;
use crate::interface::{Env, EnvError};
use crate::omniwheel::{OmniWheel, StepInfo};
use crate::reward::RewardTerms;
use glam::Vec2;
use omninav_kinematics::{BodyTwist, Footprint, MecanumGeometry, Pose, SpeedLimits};
use omninav_world::{Bounds, LidarScan, ObstacleId, ShapeSpec};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What a planner may know when an episode starts: the static map (known in advance,
/// as in a plant), the start pose, the targets in order, and the robot's limits. Never
/// the moving obstacles.
#[derive(Clone, Debug)]
pub struct EpisodeBrief<'a> {
    /// The episode's seed: a stochastic controller seeds its own generator from it, so
    /// that its episodes reproduce whatever order or thread runs them.
    pub seed: u64,
    pub bounds: Bounds,
    pub static_obstacles: &'a [ShapeSpec],
    pub start: Pose,
    pub targets: &'a [Vec2],
    pub footprint: Footprint,
    /// The wheel layout, for planners that respect the wheels' speed limits.
    pub geometry: MecanumGeometry,
    pub limits: SpeedLimits,
    pub dt: f32,
    pub lidar_range: f32,
}

impl<'a> EpisodeBrief<'a> {
    /// The brief for an episode of `scenario` run under `config`.
    pub fn new(scenario: &'a omninav_world::Scenario, config: &OmniWheelConfig, seed: u64) -> Self {
        Self {
            seed,
            bounds: scenario.bounds,
            static_obstacles: &scenario.static_obstacles,
            start: scenario.start,
            targets: &scenario.targets,
            footprint: config.robot.footprint,
            geometry: config.robot.geometry,
            limits: config.robot.limits,
            dt: config.episode.dt,
            lidar_range: config.lidar.range,
        }
    }
}

/// What a planner sees at each step: its own pose and velocity, the current LiDAR scan
/// (ranges, and the hit points in world coordinates), which target is current, and the
/// environment's observation vector (for learned policies).
#[derive(Clone, Debug)]
pub struct Percept<'a> {
    pub pose: Pose,
    pub velocity: BodyTwist,
    pub scan: &'a LidarScan,
    pub scan_points: &'a [Vec2],
    pub target_index: usize,
    pub target: Vec2,
    pub observation: &'a [f32],
}

/// A planner or policy driven by the harness.
pub trait Controller {
    fn name(&self) -> String;

    /// Called at the start of every episode.
    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String>;

    /// One body-velocity command (SI units); the environment applies its limits.
    fn act(&mut self, percept: &Percept) -> BodyTwist;
}

/// The version of what decides an episode's record: bumped with every change to the
/// environment or the harness that can change a record for the same config and seed
/// (2: contact in evaluation mode is resolved so the robot never goes deeper, and a step in
/// contact fails the episode; 3: records count the contact steps with movers apart).
/// Cached results carry it in their key.
pub const SCORING_VERSION: u32 = 3;

/// One episode's outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    pub seed: u64,
    pub success: bool,
    pub collisions: u32,
    pub targets_reached: usize,
    pub targets: usize,
    pub steps: u32,
    pub reward: f32,
    pub terms: RewardTerms,
    pub path_length: f32,
    /// The episode ran out of steps (`max_steps`) before it ended otherwise.
    #[serde(default)]
    pub timed_out: bool,
    /// Steps in contact with an obstacle or the wall; any makes the episode a failure.
    #[serde(default)]
    pub contact_steps: u32,
    /// Of those, the steps whose nearest obstacle was a mover; the rest touched a wall or
    /// a static obstacle.
    #[serde(default)]
    pub mover_contact_steps: u32,
    /// Steps at which the robot stood still: linear speed under [`IDLE_LINEAR`] and
    /// yaw rate under [`IDLE_ANGULAR`].
    #[serde(default)]
    pub idle_steps: u32,
    /// Total heading change, Σ|Δθ| (rad): with a short path, a sign of circling on the spot.
    #[serde(default)]
    pub turning: f32,
    pub mean_linear_speed: f32,
    /// Mean |bearing of the current target in the robot frame| (rad).
    pub mean_heading_error: f32,
    /// Mean and worst time spent in `Controller::act` per step (µs).
    pub mean_plan_us: f32,
    pub max_plan_us: f32,
    /// Why the controller could not start, if it could not (the episode then fails).
    pub error: Option<String>,
}

/// How a failed episode failed. The kinds overlap: an episode can touch a mover and
/// later time out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The controller could not start.
    Error,
    /// Some step in contact with a mover.
    TouchedMover,
    /// Some step in contact with a wall or a static obstacle.
    TouchedFixed,
    /// Ran out of steps.
    TimedOut,
    /// Every target was reached, but with a contact on the way.
    AllTargetsReached,
}

impl FailureKind {
    pub const ALL: [FailureKind; 5] = [
        FailureKind::Error,
        FailureKind::TouchedMover,
        FailureKind::TouchedFixed,
        FailureKind::TimedOut,
        FailureKind::AllTargetsReached,
    ];

    /// What a report calls it.
    pub fn label(self) -> &'static str {
        match self {
            FailureKind::Error => "could not start",
            FailureKind::TouchedMover => "touched a mover",
            FailureKind::TouchedFixed => "touched a wall or static obstacle",
            FailureKind::TimedOut => "timed out",
            FailureKind::AllTargetsReached => "every target reached, but a contact",
        }
    }

    /// A short name for files and keys.
    pub fn slug(self) -> &'static str {
        match self {
            FailureKind::Error => "error",
            FailureKind::TouchedMover => "touched-mover",
            FailureKind::TouchedFixed => "touched-fixed",
            FailureKind::TimedOut => "timed-out",
            FailureKind::AllTargetsReached => "all-targets-contact",
        }
    }

    /// Whether a failed episode's record shows this kind.
    pub fn shown_by(self, r: &EpisodeRecord) -> bool {
        match self {
            FailureKind::Error => r.error.is_some(),
            FailureKind::TouchedMover => r.mover_contact_steps > 0,
            FailureKind::TouchedFixed => r.contact_steps > r.mover_contact_steps,
            FailureKind::TimedOut => r.timed_out,
            FailureKind::AllTargetsReached => r.targets_reached == r.targets,
        }
    }
}

impl EpisodeRecord {
    /// The record of episode `seed` with `targets` targets before its first step: no
    /// success, no contact, nothing measured yet.
    pub fn unstarted(seed: u64, targets: usize) -> Self {
        Self {
            seed,
            success: false,
            collisions: 0,
            targets_reached: 0,
            targets,
            steps: 0,
            reward: 0.0,
            terms: RewardTerms::default(),
            path_length: 0.0,
            timed_out: false,
            contact_steps: 0,
            mover_contact_steps: 0,
            idle_steps: 0,
            turning: 0.0,
            mean_linear_speed: 0.0,
            mean_heading_error: 0.0,
            mean_plan_us: 0.0,
            max_plan_us: 0.0,
            error: None,
        }
    }

    /// The kinds of failure the episode shows, in [`FailureKind::ALL`]'s order; empty
    /// for a success.
    pub fn failure_kinds(&self) -> Vec<FailureKind> {
        if self.success {
            return Vec::new();
        }
        FailureKind::ALL
            .into_iter()
            .filter(|k| k.shown_by(self))
            .collect()
    }
}

/// Below this linear speed (m/s) and [`IDLE_ANGULAR`] a step counts as idle.
pub const IDLE_LINEAR: f32 = 0.05;
/// Below this yaw rate (rad/s) and [`IDLE_LINEAR`] a step counts as idle.
pub const IDLE_ANGULAR: f32 = 0.05;

/// Per-step data for plots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStep {
    pub step: u32,
    pub pose: Pose,
    pub command: BodyTwist,
    pub velocity: BodyTwist,
    pub heading_error: f32,
    /// The step's reward and its terms.
    pub reward: f32,
    pub terms: RewardTerms,
    /// Distance from the footprint to the nearest obstacle or wall (m).
    pub clearance: f32,
    /// The target current after this step.
    pub target_index: usize,
    pub movers: Vec<Vec2>,
    /// The robot touched an obstacle or the wall at this step, and whether the nearest
    /// obstacle then was a mover.
    #[serde(default)]
    pub in_contact: bool,
    #[serde(default)]
    pub mover_contact: bool,
    /// The LiDAR's per-sector minima after the step (m): what the observation holds,
    /// for a replay's ray fan.
    #[serde(default)]
    pub sectors: Vec<f32>,
}

/// Mean, standard deviation and a 95% confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    pub mean: f64,
    pub std: f64,
    pub ci95: (f64, f64),
}

impl Stat {
    /// Normal-approximation interval `mean ± 1.96·s/√n`.
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len() as f64;
        if xs.is_empty() {
            return Self {
                mean: f64::NAN,
                std: f64::NAN,
                ci95: (f64::NAN, f64::NAN),
            };
        }
        let mean = xs.iter().sum::<f64>() / n;
        let std = if xs.len() > 1 {
            (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let h = 1.96 * std / n.sqrt();
        Self {
            mean,
            std,
            ci95: (mean - h, mean + h),
        }
    }

    /// A proportion with the Wilson score interval (sound at 0% and 100%).
    pub fn proportion(successes: usize, n: usize) -> Self {
        if n == 0 {
            return Self::of(&[]);
        }
        let (k, n) = (successes as f64, n as f64);
        let p = k / n;
        let z = 1.96f64;
        let denom = 1.0 + z * z / n;
        let centre = (p + z * z / (2.0 * n)) / denom;
        let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
        Self {
            mean: p,
            std: (p * (1.0 - p)).sqrt(),
            ci95: ((centre - half).max(0.0), (centre + half).min(1.0)),
        }
    }
}

/// Aggregates over episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub controller: String,
    pub episodes: usize,
    pub success_rate: Stat,
    pub collisions: Stat,
    pub reward: Stat,
    pub steps: Stat,
    pub path_length: Stat,
    pub mean_linear_speed: Stat,
    pub mean_heading_error: Stat,
    pub mean_plan_us: Stat,
}

impl Summary {
    pub fn of(controller: &str, records: &[EpisodeRecord]) -> Self {
        let f = |g: &dyn Fn(&EpisodeRecord) -> f64| {
            Stat::of(&records.iter().map(g).collect::<Vec<_>>())
        };
        Self {
            controller: controller.to_string(),
            episodes: records.len(),
            success_rate: Stat::proportion(
                records.iter().filter(|r| r.success).count(),
                records.len(),
            ),
            collisions: f(&|r| r.collisions as f64),
            reward: f(&|r| r.reward as f64),
            steps: f(&|r| r.steps as f64),
            path_length: f(&|r| r.path_length as f64),
            mean_linear_speed: f(&|r| r.mean_linear_speed as f64),
            mean_heading_error: f(&|r| r.mean_heading_error as f64),
            mean_plan_us: f(&|r| r.mean_plan_us as f64),
        }
    }
}

/// The result of [`evaluate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub records: Vec<EpisodeRecord>,
    pub summary: Summary,
    /// One trajectory per episode when recording was asked for.
    pub trajectories: Vec<Vec<TrajectoryStep>>,
}

/// Runs `controller` for one episode per seed on environments built from `config`
/// and scores it. The same seeds give the same scenarios for every controller.
/// Timing fields aside, two runs with the same inputs give identical records.
pub fn evaluate(
    controller: &mut dyn Controller,
    config: &OmniWheelConfig,
    seeds: &[u64],
    record_trajectories: bool,
) -> Result<Evaluation, EnvError> {
    let mut env = OmniWheel::new(config.clone())?;
    let limits = config.robot.limits;
    let mut records = Vec::with_capacity(seeds.len());
    let mut trajectories = Vec::new();
    for &seed in seeds {
        let (mut obs, info) = env.reset(Some(seed))?;
        let scenario = env.scenario().clone();
        let brief = EpisodeBrief::new(&scenario, config, seed);
        let mut record = EpisodeRecord::unstarted(seed, scenario.targets.len());
        let mut traj = Vec::new();
        if let Err(e) = controller.reset(&brief) {
            record.error = Some(e);
            records.push(record);
            trajectories.push(traj);
            continue;
        }
        let mut last: StepInfo = info;
        let (mut plan_total, mut heading_total, mut speed_total) = (0.0f64, 0.0f64, 0.0f64);
        loop {
            let points = env
                .scan()
                .hit_points(env.lidar(), last.pose.position(), last.pose.theta);
            let percept = Percept {
                pose: last.pose,
                velocity: last.velocity,
                scan: env.scan(),
                scan_points: &points,
                target_index: env.current_target(),
                target: scenario.targets[env.current_target().min(scenario.targets.len() - 1)],
                observation: &obs,
            };
            let t0 = Instant::now();
            let cmd = controller.act(&percept);
            let us = t0.elapsed().as_secs_f64() * 1e6;
            plan_total += us;
            record.max_plan_us = record.max_plan_us.max(us as f32);
            let action = [
                cmd.vx / limits.linear,
                cmd.vy / limits.linear,
                cmd.omega / limits.angular,
            ]
            .map(|a| if a.is_finite() { a } else { 0.0 });
            let prev = last.pose;
            let s = env.step(&action)?;
            let i = &s.info;
            record.path_length += (i.pose.position() - prev.position()).length();
            record.turning += omninav_kinematics::wrap_angle(i.pose.theta - prev.theta).abs();
            if i.velocity.linear().length() < IDLE_LINEAR && i.velocity.omega.abs() < IDLE_ANGULAR {
                record.idle_steps += 1;
            }
            if i.in_contact && matches!(i.nearest, ObstacleId::Mover(_)) {
                record.mover_contact_steps += 1;
            }
            speed_total += i.velocity.linear().length() as f64;
            heading_total += i.goal_bearing.abs() as f64;
            record.terms += &i.terms;
            if record_trajectories {
                traj.push(TrajectoryStep {
                    step: i.step,
                    pose: i.pose,
                    command: i.command,
                    velocity: i.velocity,
                    heading_error: i.goal_bearing,
                    reward: s.reward,
                    terms: i.terms,
                    clearance: i.clearance,
                    target_index: env.current_target(),
                    movers: env.world().movers().iter().map(|m| m.position).collect(),
                    in_contact: i.in_contact,
                    mover_contact: i.in_contact && matches!(i.nearest, ObstacleId::Mover(_)),
                    sectors: env.scan().sectors.clone(),
                });
            }
            last = s.info;
            obs = s.observation;
            if s.terminated || s.truncated {
                record.timed_out = s.truncated && !s.terminated;
                break;
            }
        }
        let n = last.step.max(1) as f64;
        record.steps = last.step;
        record.collisions = last.collisions;
        record.targets_reached = last.targets_reached;
        record.success = last.success();
        record.contact_steps = last.contact_steps;
        record.reward = last.episode_return;
        record.mean_linear_speed = (speed_total / n) as f32;
        record.mean_heading_error = (heading_total / n) as f32;
        record.mean_plan_us = (plan_total / n) as f32;
        records.push(record);
        trajectories.push(traj);
    }
    let summary = Summary::of(&controller.name(), &records);
    if !record_trajectories {
        trajectories.clear();
    }
    Ok(Evaluation {
        records,
        summary,
        trajectories,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_is_sound_at_the_edges() {
        let s = Stat::proportion(10, 10);
        assert_eq!(s.mean, 1.0);
        assert!(
            s.ci95.0 > 0.69 && s.ci95.0 < 0.73 && s.ci95.1 == 1.0,
            "{s:?}"
        );
        let s = Stat::proportion(0, 100);
        assert!(s.ci95.0 == 0.0 && s.ci95.1 < 0.04);
        let s = Stat::proportion(48, 100);
        assert!(
            (s.ci95.0 - 0.3846).abs() < 1e-3 && (s.ci95.1 - 0.5768).abs() < 1e-3,
            "{s:?}"
        );
    }

    #[test]
    fn mean_and_interval_by_hand() {
        let s = Stat::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, 2.5);
        assert!((s.std - 1.290_994).abs() < 1e-6);
        assert!((s.ci95.1 - (2.5 + 1.96 * 1.290_994 / 2.0)).abs() < 1e-6);
    }
}
