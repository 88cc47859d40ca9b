//! The six-term composite reward of §2.3 (Eq. 4–13) with Table 5's weights.
//!
//! Each term is its own function so it can be tested and plotted alone. Weights are
//! stored as magnitudes; the functions apply the signs.

use crate::validate::{ConfigError, require_non_negative, require_positive};
use glam::Vec2;
use omninav_kinematics::BodyTwist;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Reward weights and thresholds. Defaults are Table 5 plus the decisions of SPEC §4
/// (the paper's thresholds are garbled): caution `d_rep = 0.70·5 = 3.5 m`, danger
/// `d_dang = 0.20·5 = 1.0 m`, hard limit 0.3 m, dynamic speed limit 1.0 m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// ω_dist, goal attraction gain (Eq. 4).
    pub w_dist: f32,
    /// ω_s, soft repulsion weight in the caution zone (Eq. 5).
    pub w_soft: f32,
    /// ω_r, rigid repulsion weight in the danger zone (Eq. 6).
    pub w_rigid: f32,
    /// C_obs, constant penalty below the hard limit (Eq. 7).
    pub c_obs: f32,
    /// d_ref, the reference distance the zone ratios scale (m).
    pub d_ref: f32,
    /// Norm: caution zone `d_rep = caution_ratio · d_ref`.
    pub caution_ratio: f32,
    /// Dang: danger zone `d_dang = danger_ratio · d_ref`.
    pub danger_ratio: f32,
    /// d_hard (m).
    pub d_hard: f32,
    /// ω_v, overspeed penalty gain near movers (Eq. 10).
    pub w_dynamic: f32,
    /// v_limit (m/s), Eq. 10.
    pub v_limit: f32,
    /// ω_h, heading alignment (Eq. 11).
    pub w_heading: f32,
    /// ω_sm, smoothness (Eq. 12).
    pub w_smooth: f32,
    /// ω_yaw, yaw-rate damping (Table 5).
    pub w_yaw: f32,
    /// Magnitude of the per-step time cost (Table 5: −0.5).
    pub time_cost: f32,
    /// Reward for an intermediate target (Table 5: +400).
    pub intermediate_target: f32,
    /// Reward for the final target (Table 5: +1000).
    pub final_target: f32,
    /// Magnitude of the failure penalty (Table 5: −1500).
    pub failure: f32,
    /// Whether evaluation-mode collisions also pay `failure`. Off: Table 6's mean
    /// rewards (PPO 1520 with 1.85 collisions per episode) are only consistent with
    /// counted-but-unpenalised collisions in evaluation.
    pub collision_penalty_in_evaluation: bool,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            w_dist: 1.0,
            w_soft: 4.0,
            w_rigid: 30.0,
            c_obs: 150.0,
            d_ref: 5.0,
            caution_ratio: 0.70,
            danger_ratio: 0.20,
            d_hard: 0.3,
            w_dynamic: 20.0,
            v_limit: 1.0,
            w_heading: 1.0,
            w_smooth: 0.05,
            w_yaw: 0.01,
            time_cost: 0.5,
            intermediate_target: 400.0,
            final_target: 1000.0,
            failure: 1500.0,
            collision_penalty_in_evaluation: false,
        }
    }
}

impl RewardConfig {
    /// Caution threshold `d_rep` (m).
    pub fn caution(&self) -> f32 {
        self.caution_ratio * self.d_ref
    }

    /// Danger threshold `d_dang` (m).
    pub fn danger(&self) -> f32 {
        self.danger_ratio * self.d_ref
    }

    pub(crate) fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        for (name, v) in [
            ("w_dist", self.w_dist),
            ("w_soft", self.w_soft),
            ("w_rigid", self.w_rigid),
            ("c_obs", self.c_obs),
            ("d_hard", self.d_hard),
            ("w_dynamic", self.w_dynamic),
            ("v_limit", self.v_limit),
            ("w_heading", self.w_heading),
            ("w_smooth", self.w_smooth),
            ("w_yaw", self.w_yaw),
            ("time_cost", self.time_cost),
            ("intermediate_target", self.intermediate_target),
            ("final_target", self.final_target),
            ("failure", self.failure),
        ] {
            require_non_negative(file, name, v)?;
        }
        require_positive(file, "d_ref", self.d_ref)?;
        require_positive(file, "caution_ratio", self.caution_ratio)?;
        require_positive(file, "danger_ratio", self.danger_ratio)
    }
}

/// Each reward term of one step, signed as it enters the total.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardTerms {
    pub attraction: f32,
    pub repulsion: f32,
    pub dynamic: f32,
    pub heading: f32,
    pub smoothness: f32,
    pub yaw: f32,
    pub time: f32,
    pub event: f32,
}

impl RewardTerms {
    /// Eq. 13 plus Table 5's yaw and time terms.
    pub fn total(&self) -> f32 {
        self.attraction
            + self.repulsion
            + self.dynamic
            + self.heading
            + self.smoothness
            + self.yaw
            + self.time
            + self.event
    }

    /// Term names in the order of [`RewardTerms::values`], for logs and CSV headers.
    pub const NAMES: [&'static str; 8] = [
        "attraction",
        "repulsion",
        "dynamic",
        "heading",
        "smoothness",
        "yaw",
        "time",
        "event",
    ];

    pub fn values(&self) -> [f32; 8] {
        [
            self.attraction,
            self.repulsion,
            self.dynamic,
            self.heading,
            self.smoothness,
            self.yaw,
            self.time,
            self.event,
        ]
    }
}

/// Term-by-term sum, for episode totals: every consumer adds terms in this one way, so
/// the totals of the harness, the demo and the logs agree to the last bit.
impl std::ops::AddAssign<&RewardTerms> for RewardTerms {
    fn add_assign(&mut self, step: &RewardTerms) {
        self.attraction += step.attraction;
        self.repulsion += step.repulsion;
        self.dynamic += step.dynamic;
        self.heading += step.heading;
        self.smoothness += step.smoothness;
        self.yaw += step.yaw;
        self.time += step.time;
        self.event += step.event;
    }
}

/// Goal attraction, Eq. 4: `ω_dist · (d_{t−1} − d_t)`, positive when approaching.
pub fn goal_attraction(cfg: &RewardConfig, d_prev: f32, d_now: f32) -> f32 {
    cfg.w_dist * (d_prev - d_now)
}

/// Obstacle repulsion, Eq. 5–7, for the nearest obstacle's clearance `d` (the
/// maximum-threat rule of Eq. 7: every penalty decreases with distance, so the
/// nearest obstacle gives the largest). Zero or negative.
pub fn obstacle_repulsion(cfg: &RewardConfig, d: f32) -> f32 {
    let d = d.max(0.0);
    let mut penalty = 0.0;
    let caution = cfg.caution();
    if d < caution {
        penalty += cfg.w_soft * (1.0 - d / caution).powi(2);
    }
    let danger = cfg.danger();
    if d < danger {
        penalty += cfg.w_rigid * (1.0 - d / danger).powi(3);
    }
    if d < cfg.d_hard {
        penalty += cfg.c_obs;
    }
    -penalty
}

/// Dynamic repulsion, Eq. 8–10, for one mover: `−ω_v · max(0, v_proj − v_limit)`,
/// `v_proj` the robot's world velocity along the unit vector toward the mover.
pub fn overspeed_toward(cfg: &RewardConfig, v_world: Vec2, robot: Vec2, obstacle: Vec2) -> f32 {
    let toward = (obstacle - robot).normalize_or_zero();
    let v_proj = v_world.dot(toward);
    -cfg.w_dynamic * (v_proj - cfg.v_limit).max(0.0)
}

/// Heading alignment, Eq. 11: `ω_h · cos φ_goal`.
pub fn heading_alignment(cfg: &RewardConfig, phi_goal: f32) -> f32 {
    cfg.w_heading * phi_goal.cos()
}

/// Smoothness, Eq. 12: `−ω_sm · ‖v_t − v_{t−1}‖²` over the commanded body velocity
/// in SI units.
pub fn smoothness(cfg: &RewardConfig, cmd: BodyTwist, prev_cmd: BodyTwist) -> f32 {
    -cfg.w_smooth * (cmd - prev_cmd).norm_squared()
}

/// Yaw damping (Table 5): `−ω_yaw · v_ω²`.
pub fn yaw_damping(cfg: &RewardConfig, omega: f32) -> f32 {
    -cfg.w_yaw * omega * omega
}

/// Time cost (Table 5), paid every step.
pub fn time_cost(cfg: &RewardConfig) -> f32 {
    -cfg.time_cost
}

/// What happened in a step that the sparse event reward (Table 5, §2.3 (6)) pays for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EventFlags {
    /// A collision that counts as a failure for the reward.
    pub failure: bool,
    pub intermediate_target: bool,
    pub final_target: bool,
}

/// Sparse events: +400 per intermediate target, +1000 for the final one, −1500 on
/// failure.
pub fn event_reward(cfg: &RewardConfig, e: EventFlags) -> f32 {
    let mut r = 0.0;
    if e.failure {
        r -= cfg.failure;
    }
    if e.intermediate_target {
        r += cfg.intermediate_target;
    }
    if e.final_target {
        r += cfg.final_target;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zones_follow_the_spec_decision() {
        let c = RewardConfig::default();
        assert!((c.caution() - 3.5).abs() < 1e-6);
        assert!((c.danger() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn repulsion_by_hand() {
        let c = RewardConfig::default();
        assert_eq!(obstacle_repulsion(&c, 4.0), 0.0);
        let soft = -4.0 * (1.0f32 - 2.0 / 3.5).powi(2);
        assert!((obstacle_repulsion(&c, 2.0) - soft).abs() < 1e-6);
        let d = 0.5;
        let both = -4.0 * (1.0f32 - d / 3.5).powi(2) - 30.0 * (1.0f32 - d / 1.0).powi(3);
        assert!((obstacle_repulsion(&c, d) - both).abs() < 1e-5);
        let hard = -4.0 * (1.0f32 - 0.1 / 3.5).powi(2) - 30.0 * 0.9f32.powi(3) - 150.0;
        assert!((obstacle_repulsion(&c, 0.1) - hard).abs() < 1e-4);
        // At contact all three apply in full.
        assert!((obstacle_repulsion(&c, -0.2) + 184.0).abs() < 1e-4);
    }

    #[test]
    fn overspeed_only_counts_approach_above_the_limit() {
        let c = RewardConfig::default();
        let robot = Vec2::ZERO;
        let obs = Vec2::new(3.0, 0.0);
        assert_eq!(overspeed_toward(&c, Vec2::new(0.9, 0.0), robot, obs), 0.0);
        assert_eq!(overspeed_toward(&c, Vec2::new(-3.0, 0.0), robot, obs), 0.0);
        assert!((overspeed_toward(&c, Vec2::new(3.0, 5.0), robot, obs) + 40.0).abs() < 1e-5);
    }

    #[test]
    fn small_terms_by_hand() {
        let c = RewardConfig::default();
        assert!((goal_attraction(&c, 10.0, 9.674) - 0.326).abs() < 1e-5);
        assert!((heading_alignment(&c, std::f32::consts::PI) + 1.0).abs() < 1e-6);
        let s = smoothness(
            &c,
            BodyTwist::new(1.0, 2.0, 0.5),
            BodyTwist::new(0.0, 0.0, 0.0),
        );
        assert!((s + 0.05 * 5.25).abs() < 1e-6);
        assert!((yaw_damping(&c, 2.0) + 0.04).abs() < 1e-7);
        assert_eq!(time_cost(&c), -0.5);
        let e = EventFlags {
            intermediate_target: true,
            ..Default::default()
        };
        assert_eq!(event_reward(&c, e), 400.0);
    }
}
