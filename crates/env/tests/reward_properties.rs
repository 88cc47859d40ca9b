//! Invariants of the reward terms over random inputs.

use glam::Vec2;
use omninav_env::RewardConfig;
use omninav_env::reward::{
    goal_attraction, heading_alignment, obstacle_repulsion, overspeed_toward, smoothness,
    yaw_damping,
};
use omninav_kinematics::BodyTwist;
use proptest::prelude::*;

fn twist() -> impl Strategy<Value = BodyTwist> {
    (-4.0f32..4.0, -4.0f32..4.0, -3.0f32..3.0).prop_map(|(a, b, c)| BodyTwist::new(a, b, c))
}

proptest! {
    #[test]
    fn repulsion_is_a_penalty_that_fades_with_distance(d1 in -1.0f32..6.0, d2 in -1.0f32..6.0) {
        let c = RewardConfig::default();
        let (near, far) = if d1 <= d2 { (d1, d2) } else { (d2, d1) };
        prop_assert!(obstacle_repulsion(&c, near) <= obstacle_repulsion(&c, far) + 1e-6);
        prop_assert!(obstacle_repulsion(&c, near) <= 0.0);
        prop_assert!(obstacle_repulsion(&c, near) >= -(c.w_soft + c.w_rigid + c.c_obs) - 1e-4);
        if far >= c.caution() {
            prop_assert_eq!(obstacle_repulsion(&c, far), 0.0);
        }
    }

    #[test]
    fn repulsion_is_continuous_except_at_the_hard_limit(d in 0.0f32..5.0) {
        let c = RewardConfig::default();
        let eps = 1e-4;
        prop_assume!((d - c.d_hard).abs() > 2.0 * eps);
        let jump = (obstacle_repulsion(&c, d + eps) - obstacle_repulsion(&c, d - eps)).abs();
        // Steepest slope: 2·w_soft/d_rep + 3·w_rigid/d_dang ≈ 92.3 per metre.
        prop_assert!(jump < 100.0 * 2.0 * eps, "jump {jump} at d = {d}");
    }

    #[test]
    fn overspeed_is_a_penalty_linear_in_excess_speed(
        v in (-5.0f32..5.0, -5.0f32..5.0), o in (-10.0f32..10.0, -10.0f32..10.0),
    ) {
        let c = RewardConfig::default();
        let (v, o) = (Vec2::new(v.0, v.1), Vec2::new(o.0, o.1));
        prop_assume!(o.length() > 0.1);
        let r = overspeed_toward(&c, v, Vec2::ZERO, o);
        prop_assert!(r <= 0.0);
        let proj = v.dot(o.normalize());
        let want = -c.w_dynamic * (proj - c.v_limit).max(0.0);
        prop_assert!((r - want).abs() < 1e-3 * (1.0 + want.abs()));
        // Moving away never costs anything.
        prop_assert_eq!(overspeed_toward(&c, -o.normalize() * v.length(), Vec2::ZERO, o), 0.0);
    }

    #[test]
    fn attraction_is_antisymmetric_and_bounded_by_the_step(d0 in 0.0f32..70.0, step in -0.33f32..0.33) {
        let c = RewardConfig::default();
        let d1 = (d0 - step).max(0.0);
        let a = goal_attraction(&c, d0, d1);
        prop_assert!((a + goal_attraction(&c, d1, d0)).abs() < 1e-5);
        prop_assert!(a.abs() <= c.w_dist * 0.33 + 1e-5);
    }

    #[test]
    fn smoothness_and_yaw_are_penalties_zero_only_when_still(a in twist(), b in twist()) {
        let c = RewardConfig::default();
        prop_assert!(smoothness(&c, a, b) <= 0.0);
        prop_assert_eq!(smoothness(&c, a, a), 0.0);
        prop_assert!((smoothness(&c, a, b) - smoothness(&c, b, a)).abs() < 1e-5);
        prop_assert!(yaw_damping(&c, a.omega) <= 0.0);
    }

    #[test]
    fn heading_alignment_is_bounded_and_even(phi in -3.2f32..3.2) {
        let c = RewardConfig::default();
        let h = heading_alignment(&c, phi);
        prop_assert!(h.abs() <= c.w_heading + 1e-6);
        prop_assert!((h - heading_alignment(&c, -phi)).abs() < 1e-6);
    }
}
