//! Omnidirectional dynamic window approach.

use glam::Vec2;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_kinematics::{BodyTwist, Pose, SpeedLimits, wrap_angle};
use serde::{Deserialize, Serialize};

/// DWA parameters. Defaults: the paper's prediction 2.0 s at 0.1 s, 7 samples per
/// velocity axis, v_max 3.26 m/s, sensing 20 m, goal weight 1.0 and obstacle weight 4.0
/// (§4.3.2). Acceleration limits, the speed and heading weights, and the clearance
/// margin are ours.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DwaConfig {
    pub horizon: f32,
    pub step: f32,
    pub samples: usize,
    pub v_max: f32,
    pub sensing_range: f32,
    /// Linear and angular acceleration limits (m/s², rad/s²) that bound the window.
    pub max_accel: f32,
    pub max_angular_accel: f32,
    pub w_goal: f32,
    pub w_obstacle: f32,
    pub w_speed: f32,
    pub w_heading: f32,
    /// A trajectory whose clearance (from the robot's circumscribed circle) drops
    /// below this is inadmissible (m).
    pub safety_margin: f32,
    /// Clearances above this all score the same (m).
    pub clearance_cap: f32,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self {
            horizon: 2.0,
            step: 0.1,
            samples: 7,
            v_max: SpeedLimits::default().linear,
            sensing_range: 20.0,
            max_accel: 6.0,
            max_angular_accel: 6.0,
            w_goal: 1.0,
            w_obstacle: 4.0,
            w_speed: 1.0,
            w_heading: 0.1,
            safety_margin: 0.05,
            clearance_cap: 3.0,
        }
    }
}

/// Samples `samples³` constant twists in the dynamic window around the current
/// velocity, rolls each out for `horizon` seconds with the exact kinematics, and picks
/// the best admissible one: cost `w_goal·d_goal + w_obstacle/clearance +
/// w_speed·(1 − |v|/v_max) + w_heading·|heading error at the end|`, where `d_goal`
/// is the closest the rollout comes to the target (scoring only the end point makes
/// the robot orbit a target it would overshoot). It sees only the
/// current scan's hit points, so a mover is a static obstacle frozen where it was.
pub struct Dwa {
    pub config: DwaConfig,
    radius: f32,
    omega_max: f32,
    dt: f32,
    /// Scratch: the scan points within reach, in the robot's frame, as separate x and y
    /// columns padded to a multiple of [`LANES`] with points at infinity.
    near_x: Vec<f32>,
    near_y: Vec<f32>,
}

/// Points per block of the nearest-point search: one block is one pass of the compiler's
/// vector registers (8 × f32 on AVX2, two passes on SSE2).
const LANES: usize = 8;

impl Dwa {
    pub fn new(config: DwaConfig) -> Self {
        Self {
            config,
            radius: 0.5,
            omega_max: 2.0,
            dt: 0.1,
            near_x: Vec::new(),
            near_y: Vec::new(),
        }
    }

    fn axis(&self, v: f32, a: f32, limit: f32) -> Vec<f32> {
        let lo = (v - a * self.dt).max(-limit);
        let hi = (v + a * self.dt).min(limit);
        let n = self.config.samples.max(1);
        if n == 1 || hi <= lo {
            return vec![lo.max(hi.min(v))];
        }
        (0..n)
            .map(|k| lo + (hi - lo) * k as f32 / (n - 1) as f32)
            .collect()
    }

    /// The squared distance from `p` to the nearest scan point within reach, or `cap`.
    /// Lane-wise minima (select, not `f32::min`, so the loop vectorises) then their
    /// minimum: the same number as a loop over the points in order, since a minimum of
    /// exact squared distances does not depend on the order.
    fn nearest_squared(&self, p: Vec2, cap: f32) -> f32 {
        let mut acc = [cap; LANES];
        for (xs, ys) in self
            .near_x
            .chunks_exact(LANES)
            .zip(self.near_y.chunks_exact(LANES))
        {
            for i in 0..LANES {
                let (dx, dy) = (xs[i] - p.x, ys[i] - p.y);
                let d = dx * dx + dy * dy;
                acc[i] = if d < acc[i] { d } else { acc[i] };
            }
        }
        acc.into_iter().fold(cap, |a, d| if d < a { d } else { a })
    }

    /// Scores one twist from the origin pose (robot frame); `None` if inadmissible.
    fn score(&self, t: BodyTwist, goal: Vec2) -> Option<f32> {
        let c = &self.config;
        let steps = (c.horizon / c.step).round() as usize;
        let mut pose = Pose::default();
        let mut clearance = f32::INFINITY;
        let mut d_goal = (goal - pose.position()).length();
        let reach2 = (c.clearance_cap + self.radius).powi(2);
        for _ in 0..steps {
            pose = pose.integrate(t, c.step);
            let p = pose.position();
            let cl = self.nearest_squared(p, reach2).sqrt() - self.radius;
            if cl < c.safety_margin {
                return None;
            }
            clearance = clearance.min(cl);
            d_goal = d_goal.min((goal - p).length());
        }
        let end = pose.position();
        let speed = t.linear().length();
        let to_goal = goal - end;
        let heading_err = wrap_angle(to_goal.y.atan2(to_goal.x) - pose.theta).abs();
        Some(
            c.w_goal * d_goal
                + c.w_obstacle / clearance.min(c.clearance_cap)
                + c.w_speed * (1.0 - speed / c.v_max)
                + c.w_heading * heading_err,
        )
    }
}

impl Controller for Dwa {
    fn name(&self) -> String {
        "DWA".into()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.radius = brief.footprint.circumradius();
        self.omega_max = brief.limits.angular;
        self.dt = brief.dt;
        self.config.v_max = self.config.v_max.min(brief.limits.linear);
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        let c = self.config;
        // Only points the robot could reach within the horizon matter.
        let reach = c.v_max * c.horizon + c.clearance_cap + self.radius;
        let reach = reach.min(c.sensing_range);
        self.near_x.clear();
        self.near_y.clear();
        for q in p.scan_points {
            let local = p.pose.to_body(*q);
            if local.length() <= reach {
                self.near_x.push(local.x);
                self.near_y.push(local.y);
            }
        }
        while !self.near_x.len().is_multiple_of(LANES) {
            self.near_x.push(f32::INFINITY);
            self.near_y.push(f32::INFINITY);
        }
        let goal = p.pose.to_body(p.target);
        let v = p.velocity;
        let xs = self.axis(v.vx, c.max_accel, c.v_max);
        let ys = self.axis(v.vy, c.max_accel, c.v_max);
        let ws = self.axis(v.omega, c.max_angular_accel, self.omega_max);
        let mut best: Option<(f32, BodyTwist)> = None;
        for &vx in &xs {
            for &vy in &ys {
                let lin = Vec2::new(vx, vy);
                let lin = if lin.length() > c.v_max {
                    lin * (c.v_max / lin.length())
                } else {
                    lin
                };
                for &w in &ws {
                    let t = BodyTwist::new(lin.x, lin.y, w);
                    if let Some(s) = self.score(t, goal)
                        && best.is_none_or(|(b, _)| s < b)
                    {
                        best = Some((s, t));
                    }
                }
            }
        }
        // Nothing admissible: brake as hard as the window allows.
        best.map(|b| b.1).unwrap_or_else(|| {
            let brake = |x: f32, a: f32| x.signum() * (x.abs() - a * self.dt).max(0.0);
            BodyTwist::new(brake(v.vx, c.max_accel), brake(v.vy, c.max_accel), 0.0)
        })
    }
}
