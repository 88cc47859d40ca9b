//! MPPI-Omni: model-predictive path integral control for the holonomic base, after
//! Nav2's MPPI controller (its defaults are the preset), following a fine-grid global
//! path, with one critic Nav2 lacks: the movers' positions predicted over the horizon
//! from the scan-based tracker.
//!
//! Each control step samples `batch` noisy copies of the previous optimal body-velocity
//! sequence (`steps` × `model_dt`), rolls each out with the exact body-to-world
//! kinematics, scores it with the critics, and moves the sequence toward the samples
//! by their exponentiated negative costs (temperature `temperature`, control cost
//! `gamma`). Sampling is seeded from the episode's seed, so records reproduce.

use crate::route::{Follower, ReplanConfig};
use glam::Vec2;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_env::tracker::{MoverTracker, TrackerConfig};
use omninav_kinematics::{BodyTwist, MecanumGeometry, SpeedLimits};
use omninav_plan::{GlobalConfig, GlobalPlanner};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// How the mover critic sees the movers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MoverModel {
    /// No mover critic: the movers are not obstacles to the rollouts (Nav2 with only a
    /// static costmap).
    Ignore,
    /// Where the scan shows them now, standing still over the horizon.
    Snapshot,
    /// Moving at the tracker's velocity over the horizon.
    Predicted,
}

/// MPPI parameters. Nav2's defaults (nav2_mppi_controller, Jazzy) where Nav2 has the
/// parameter, but for γ (0 here, 0.015 in [`MppiConfig::nav2`]); ours where Nav2 has no
/// such parameter (marked).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MppiConfig {
    pub batch: usize,
    pub steps: usize,
    pub model_dt: f32,
    pub vx_std: f32,
    pub vy_std: f32,
    pub wz_std: f32,
    pub temperature: f32,
    pub gamma: f32,
    pub iterations: usize,
    /// Ours: each sample's noise is an AR(1) process over the horizon with this
    /// correlation from one model step to the next, each step's deviation still the
    /// `*_std` above. 0 is Nav2's white noise: the best samples are those whose noise
    /// sums high over 56 steps, and their first step (the one executed) is almost
    /// uncorrelated with that sum, so the command moves by about 0.13·σ a step and this
    /// robot takes 10 s to reach 3 m/s; at 0.95 it takes about 1 s.
    pub noise_correlation: f32,
    /// ConstraintCritic: the wheels' rim speed beyond its limit (through the X-Mecanum
    /// Jacobian).
    pub constraint_weight: f32,
    /// GoalCritic, within `goal_threshold` of the target.
    pub goal_weight: f32,
    pub goal_threshold: f32,
    /// ObstaclesCritic on the static map's distance field: a rollout whose footprint
    /// circle comes within `collision_margin` of an obstacle costs `collision_cost`;
    /// nearer than `inflation_radius` it costs `repulsion_weight · exp(−scale · d)`.
    pub repulsion_weight: f32,
    pub collision_cost: f32,
    pub collision_margin: f32,
    pub inflation_radius: f32,
    pub cost_scaling_factor: f32,
    /// PathAlignCritic: mean distance of the rollout to the global path.
    pub path_align_weight: f32,
    /// PathFollowCritic: the rollout's end against a point `path_follow_lookahead` m
    /// ahead on the path (ours in metres; Nav2 counts path points): the farthest one
    /// within it that the robot sees ([`crate::route::Route::visible_ahead`]).
    pub path_follow_weight: f32,
    pub path_follow_lookahead: f32,
    /// Path critics are off within this distance of the target (Nav2's
    /// threshold_to_consider).
    pub path_threshold: f32,
    /// PathAngleCritic: heading against the path's direction ahead (holonomic: it only
    /// keeps the chassis turned along the route, as the other planners do).
    pub path_angle_weight: f32,
    /// TwirlingCritic: mean |yaw rate|.
    pub twirling_weight: f32,
    /// Ours: targets before the last are passed, not stopped at. Within the lookahead of
    /// one along the route (a target behind a wall is far), a rollout costs `pass_weight`
    /// per metre its closest point misses it by (beyond 0.5 m), and the path critics keep
    /// looking ahead along the route past it.
    pub pass_weight: f32,
    /// Ours: the mover critic. A rollout point whose footprint circle comes within
    /// `mover_margin` of a mover's predicted disc costs `collision_cost`; nearer than
    /// `mover_influence` it costs `mover_weight · exp(−(gap / mover_influence)·4)`.
    pub movers: MoverModel,
    pub mover_weight: f32,
    pub mover_margin: f32,
    pub mover_influence: f32,
    /// Ours: movers are predicted at constant velocity this far ahead (s) and held there
    /// for the rest of the horizon: the scenes' movers turn back at their lanes' ends,
    /// which a longer straight-line prediction gets wrong.
    pub prediction_horizon: f32,
    /// Ours: the global path (fine grid), replanned around the tracked movers, and the
    /// tracker.
    pub global: GlobalConfig,
    pub replan: ReplanConfig,
    pub tracker: TrackerConfig,
}

impl Default for MppiConfig {
    fn default() -> Self {
        Self {
            batch: 2000,
            steps: 56,
            model_dt: 0.05,
            vx_std: 0.2,
            vy_std: 0.2,
            wz_std: 0.4,
            temperature: 0.3,
            gamma: 0.0,
            iterations: 1,
            noise_correlation: 0.95,
            constraint_weight: 4.0,
            goal_weight: 5.0,
            goal_threshold: 1.4,
            repulsion_weight: 1.5,
            collision_cost: 10000.0,
            collision_margin: 0.1,
            inflation_radius: 0.55,
            cost_scaling_factor: 10.0,
            path_align_weight: 14.0,
            path_follow_weight: 5.0,
            path_follow_lookahead: 9.0,
            path_threshold: 1.4,
            path_angle_weight: 2.0,
            twirling_weight: 10.0,
            pass_weight: 20.0,
            movers: MoverModel::Predicted,
            mover_weight: 20.0,
            mover_margin: 0.2,
            mover_influence: 1.5,
            prediction_horizon: 1.0,
            global: GlobalConfig::default(),
            replan: ReplanConfig::default(),
            tracker: TrackerConfig::default(),
        }
    }
}

impl MppiConfig {
    /// Nav2's control cost γ = 0.015 and white noise on top of the defaults. At our robot's speeds it
    /// holds MPPI near 0.6 m/s: γ·uᵀΣ⁻¹ε with Nav2's σ = 0.2 charges a sample that speeds
    /// up by 0.2 m/s over the horizon about 4.2·u, more than the path-follow critic gains
    /// (measured on configs/env/train.ron: docs/BASELINES.md), so the default is γ = 0.
    pub fn nav2() -> Self {
        Self {
            gamma: 0.015,
            noise_correlation: 0.0,
            ..Self::default()
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.batch == 0 || self.steps == 0 || self.iterations == 0 {
            return Err("batch, steps and iterations must be positive".into());
        }
        if !(self.model_dt > 0.0 && self.temperature > 0.0) {
            return Err("model_dt and temperature must be positive".into());
        }
        if !(self.vx_std >= 0.0 && self.vy_std >= 0.0 && self.wz_std >= 0.0) {
            return Err("the noise deviations must be ≥ 0".into());
        }
        if self.prediction_horizon.is_nan() || self.prediction_horizon < 0.0 {
            return Err("prediction_horizon must be ≥ 0".into());
        }
        if !(0.0..1.0).contains(&self.noise_correlation) {
            return Err("noise_correlation must lie in [0, 1)".into());
        }
        self.replan.validate()?;
        self.global.validate()
    }
}

/// How near a rollout must pass a target on the way to count as passing it (m, ours;
/// the environment's target radius is 1 m).
const PASS_TOLERANCE: f32 = 0.5;

/// `v` within the speed limits: the linear part's norm to `linear`, keeping its
/// direction, the yaw rate to ±`angular` (the environment's own clamp).
#[inline]
fn clamp_twist(v: [f32; 3], linear: f32, angular: f32) -> [f32; 3] {
    let n2 = v[0] * v[0] + v[1] * v[1];
    let k = if n2 > linear * linear {
        linear / n2.sqrt()
    } else {
        1.0
    };
    [v[0] * k, v[1] * k, v[2].clamp(-angular, angular)]
}

/// MPPI-Omni as a harness controller.
pub struct Mppi {
    pub config: MppiConfig,
    name: String,
    /// The route through the targets: the path critics look ahead along it.
    follower: Option<Follower>,
    tracker: MoverTracker,
    /// The optimal control sequence: (vx, vy, ω) per model step, body frame.
    u: Vec<[f32; 3]>,
    noise: Vec<[f32; 3]>,
    costs: Vec<f32>,
    rng: Xoshiro256PlusPlus,
    limits: SpeedLimits,
    geometry: MecanumGeometry,
    radius: f32,
    env_dt: f32,
}

impl Mppi {
    pub fn new(config: MppiConfig) -> Self {
        let name = match config.movers {
            MoverModel::Predicted => "MPPI",
            MoverModel::Snapshot => "MPPI (snapshot)",
            MoverModel::Ignore => "MPPI (static map)",
        };
        Self {
            config,
            name: name.into(),
            follower: None,
            tracker: MoverTracker::new(config.tracker),
            u: vec![[0.0; 3]; config.steps],
            noise: vec![[0.0; 3]; config.batch * config.steps],
            costs: vec![0.0; config.batch],
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            limits: SpeedLimits::default(),
            geometry: MecanumGeometry::default(),
            radius: 0.5,
            env_dt: 0.1,
        }
    }

    /// The planned legs of the current episode.
    pub fn paths(&self) -> Vec<&[Vec2]> {
        self.follower
            .iter()
            .flat_map(|f| f.initial.iter().map(Vec::as_slice))
            .collect()
    }

    fn clamp(&self, v: [f32; 3]) -> [f32; 3] {
        clamp_twist(v, self.limits.linear, self.limits.angular)
    }
}

impl Controller for Mppi {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.config.validate()?;
        let planner = GlobalPlanner::new(
            self.config.global,
            &brief.bounds,
            brief.static_obstacles,
            &brief.footprint,
        )?;
        self.follower = Some(Follower::new(planner, brief, self.config.replan)?);
        self.tracker = MoverTracker::new(self.config.tracker);
        self.u.iter_mut().for_each(|u| *u = [0.0; 3]);
        self.rng = Xoshiro256PlusPlus::seed_from_u64(brief.seed ^ 0x4d50_5049);
        self.limits = brief.limits;
        self.geometry = brief.geometry;
        self.radius = brief.footprint.circumradius();
        self.env_dt = brief.dt;
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        let Some(follower) = self.follower.as_mut() else {
            return BodyTwist::ZERO;
        };
        let c = self.config;
        let pos = p.pose.position();
        // The static-map variant replans on the static map alone.
        follower.perceive(
            &mut self.tracker,
            p,
            self.env_dt,
            c.movers != MoverModel::Ignore,
        );
        if p.target_index >= follower.targets() {
            return BodyTwist::ZERO;
        }
        let follower = self.follower.as_ref().expect("set above");
        let (leg, map) = (follower.route(), &follower.planner.map);
        let progress = follower.progress();
        // The point the robot can see, not one behind the wall the route winds round.
        let (follow, follow_k) =
            leg.visible_ahead(progress, c.path_follow_lookahead, pos, map, self.radius);
        // At the route's end (the last target) a rollout is scored on how near it comes
        // to the end, not where it stops: the episode ends within the target's radius, and
        // scoring the end point slows the robot down over the last horizon's length.
        let through = follow_k + 1 == leg.points.len();
        let path_heading = leg.heading_ahead(progress, 1.0);
        let goal = p.target;
        // Only the last target is a place to stop at; the others are passed.
        let last = p.target_index + 1 == follower.targets();
        let near_goal = last && (goal - pos).length() < c.path_threshold.max(c.goal_threshold);
        // A target to pass (not the last) within the lookahead: rollouts are scored on how
        // near they come to it, so the route's corner there is not cut.
        // Within it along the route, not as the crow flies: a target behind a wall is
        // far, and a rollout drawn toward it presses against the wall.
        let pass = !last && follower.along_to_target(p.target_index) < c.path_follow_lookahead;
        let movers: Vec<(Vec2, Vec2, f32)> = match c.movers {
            MoverModel::Ignore => Vec::new(),
            MoverModel::Snapshot => self
                .tracker
                .tracks()
                .iter()
                .filter(|t| t.missed == 0)
                .map(|t| (t.position, Vec2::ZERO, t.radius))
                .collect(),
            MoverModel::Predicted => self
                .tracker
                .tracks()
                .iter()
                .filter(|t| t.missed <= 2)
                .map(|t| {
                    let v = if t.confirmed() {
                        t.velocity
                    } else {
                        Vec2::ZERO
                    };
                    (t.position, v, t.radius)
                })
                .collect(),
        };
        let (t_n, b_n) = (c.steps, c.batch);
        let dt = c.model_dt;
        let k_lever = self.geometry.lever_arm();
        let rim = self.limits.wheel_rim;
        let std = [c.vx_std, c.vy_std, c.wz_std];
        let inv_var = std.map(|s| if s > 0.0 { 1.0 / (s * s) } else { 0.0 });
        let (lim_lin, lim_ang) = (self.limits.linear, self.limits.angular);
        let collision_per_step = c.collision_cost / t_n as f32;
        // Movers that no rollout can reach within the horizon are left out.
        let reach = lim_lin * t_n as f32 * dt + self.radius + c.mover_influence;
        let movers: Vec<(Vec2, Vec2, f32)> = movers
            .into_iter()
            .filter(|(m, v, r)| (*m - pos).length() - r < reach + v.length() * t_n as f32 * dt)
            .collect();
        // Each mover's predicted centre at every model step (held after the prediction
        // horizon), with its collision and influence radii squared: a rollout point
        // outside the influence circle (most are) costs one multiply-add per mover.
        let m_n = movers.len();
        let mut predicted = Vec::with_capacity(t_n * m_n);
        for t in 0..t_n {
            let time = ((t + 1) as f32 * dt).min(c.prediction_horizon);
            for (m, mv, r) in &movers {
                let reach = r + self.radius + c.mover_influence;
                predicted.push((*m + *mv * time, r + self.radius, reach * reach));
            }
        }
        for _ in 0..c.iterations {
            let rho = c.noise_correlation.clamp(0.0, 0.999);
            let fresh = (1.0 - rho * rho).sqrt();
            if rho == 0.0 {
                for n in self.noise.iter_mut() {
                    for a in 0..3 {
                        let z: f32 = StandardNormal.sample(&mut self.rng);
                        n[a] = z * std[a];
                    }
                }
            } else {
                for sample in self.noise.chunks_mut(t_n) {
                    let mut prev = [0.0f32; 3];
                    for (t, n) in sample.iter_mut().enumerate() {
                        for a in 0..3 {
                            let z: f32 = StandardNormal.sample(&mut self.rng);
                            prev[a] = if t == 0 { z } else { rho * prev[a] + fresh * z };
                            n[a] = prev[a] * std[a];
                        }
                    }
                }
            }
            let (ph_s, ph_c) = path_heading.sin_cos();
            for b in 0..b_n {
                let (mut x, mut y) = (pos.x, pos.y);
                // Heading as a unit vector, turned by each step's small angle ω·dt with
                // a third-order sine and cosine (|ω·dt| ≤ 0.1 rad here: error ≈ 1e-7).
                let (mut hs, mut hc) = p.pose.theta.sin_cos();
                let mut cost = 0.0f32;
                let (mut align, mut twirl, mut goal_cost, mut angle_cost, mut obstacle) =
                    (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
                let mut closest = f32::INFINITY;
                let mut nearest_follow = f32::INFINITY;
                let sample = &self.noise[b * t_n..(b + 1) * t_n];
                for (t, (e, u)) in sample.iter().zip(&self.u).enumerate() {
                    let raw = [u[0] + e[0], u[1] + e[1], u[2] + e[2]];
                    let v = clamp_twist(raw, lim_lin, lim_ang);
                    // Control cost (MPPI's γ·uᵀΣ⁻¹ε).
                    if c.gamma != 0.0 {
                        for a in 0..3 {
                            cost += c.gamma * u[a] * e[a] * inv_var[a];
                        }
                    }
                    // Wheel rim speed through the X-Mecanum Jacobian: r·|θ̇| ≤ |vx| + |vy| + k|ω|.
                    let wheel = v[0].abs() + v[1].abs() + k_lever * v[2].abs();
                    if wheel > rim {
                        cost += c.constraint_weight * (wheel - rim);
                    }
                    x += (v[0] * hc - v[1] * hs) * dt;
                    y += (v[0] * hs + v[1] * hc) * dt;
                    let a = v[2] * dt;
                    let (da_s, da_c) = (a - a * a * a / 6.0, 1.0 - a * a / 2.0);
                    (hs, hc) = (hs * da_c + hc * da_s, hc * da_c - hs * da_s);
                    let q = Vec2::new(x, y);
                    // A collision costs more the sooner and the deeper it comes, so that a
                    // robot already in contact (a mover ran into it) still sees which way
                    // is out.
                    let soon = (1.0 - t as f32 / t_n as f32) * collision_per_step;
                    let (d, to_route) = if near_goal {
                        (map.distance(q), 0.0)
                    } else {
                        map.distance_pair(&leg.field, q)
                    };
                    let d = d - self.radius;
                    if d < c.collision_margin {
                        cost += soon * (1.0 + c.collision_margin - d);
                    } else if d < c.inflation_radius {
                        obstacle += c.repulsion_weight
                            * (-c.cost_scaling_factor * (d - c.collision_margin)).exp();
                    }
                    for &(m, touch, reach2) in &predicted[t * m_n..(t + 1) * m_n] {
                        let d2 = (q - m).length_squared();
                        if d2 >= reach2 {
                            continue;
                        }
                        let gap = d2.sqrt() - touch;
                        if gap < c.mover_margin {
                            cost += soon * (1.0 + c.mover_margin - gap);
                        } else {
                            cost += c.mover_weight * (-4.0 * gap / c.mover_influence).exp();
                        }
                    }
                    twirl += v[2].abs();
                    // A rollout that reaches the last target ends there, as the episode
                    // would: what it would do after is not scored (the path critics would
                    // charge it for running on past the route's end).
                    if last && (q - goal).length_squared() < PASS_TOLERANCE * PASS_TOLERANCE {
                        nearest_follow = 0.0;
                        break;
                    }
                    if pass {
                        closest = closest.min((q - goal).length_squared());
                    }
                    if through {
                        nearest_follow = nearest_follow.min((q - follow).length_squared());
                    }
                    if near_goal {
                        goal_cost += (q - goal).length();
                    } else {
                        align += to_route;
                        // 1 − cos of the heading error: 0 along the path, 2 against it.
                        angle_cost += 1.0 - (hc * ph_c + hs * ph_s);
                    }
                }
                let n = t_n as f32;
                cost += obstacle / n + c.twirling_weight * twirl / n;
                if near_goal {
                    cost += c.goal_weight * goal_cost / n;
                } else {
                    cost += c.path_align_weight * align / n
                        + c.path_angle_weight * angle_cost / n
                        + c.path_follow_weight
                            * if through {
                                nearest_follow.sqrt()
                            } else {
                                (Vec2::new(x, y) - follow).length()
                            };
                }
                if pass {
                    cost += c.pass_weight * (closest.sqrt() - PASS_TOLERANCE).max(0.0);
                }
                self.costs[b] = cost;
            }
            let min = self.costs.iter().copied().fold(f32::INFINITY, f32::min);
            let weights: Vec<f32> = self
                .costs
                .iter()
                .map(|k| (-(k - min) / c.temperature).exp())
                .collect();
            let total: f32 = weights.iter().sum();
            for t in 0..t_n {
                let mut du = [0.0f32; 3];
                for (b, w) in weights.iter().enumerate() {
                    let e = self.noise[b * t_n + t];
                    for a in 0..3 {
                        du[a] += w * e[a];
                    }
                }
                let u = self.u[t];
                self.u[t] = self.clamp([
                    u[0] + du[0] / total,
                    u[1] + du[1] / total,
                    u[2] + du[2] / total,
                ]);
            }
        }
        let out = self.u[0];
        // Warm start: the sequence shifted by one control period.
        let shift = ((self.env_dt / dt).round() as usize).clamp(1, t_n);
        self.u.rotate_left(shift);
        let last = self.u[t_n - 1 - shift.min(t_n - 1)];
        for u in self.u.iter_mut().skip(t_n - shift) {
            *u = last;
        }
        BodyTwist::new(out[0], out[1], out[2])
    }
}
