//! The scripted go-to-goal reference: drive straight at the current target at full speed
//! and turn to face it. SPEC §9 uses it as the reference a learned policy must beat.
//!
//! One controller, two ways in: through the harness ([`Controller`], which every
//! experiment scores it with) and from a bare observation ([`GoToGoal::action`]) for a
//! Gym-style loop. Both go through [`GoToGoal::twist`], so they drive alike.

use crate::harness::{Controller, EpisodeBrief, Percept};
use crate::omniwheel::ObservationLayout;
use glam::Vec2;
use omninav_kinematics::{BodyTwist, SpeedLimits};
use std::f32::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoToGoal {
    /// The robot's limits: it drives at `linear` and turns at `angular` per radian of
    /// target bearing. The harness sets them from the episode's brief.
    pub limits: SpeedLimits,
}

impl Default for GoToGoal {
    fn default() -> Self {
        Self::new(SpeedLimits::default())
    }
}

impl GoToGoal {
    pub fn new(limits: SpeedLimits) -> Self {
        Self { limits }
    }

    /// The command toward a target at `local` in the body frame (SI units).
    pub fn twist(&self, local: Vec2) -> BodyTwist {
        let phi = local.y.atan2(local.x);
        let dir = local.normalize_or_zero() * self.limits.linear;
        BodyTwist::new(dir.x, dir.y, self.limits.angular * phi)
    }

    /// The normalised action `(v_x, v_y, v_ω) ∈ [−1, 1]³` for an observation.
    pub fn action(&self, observation: &[f32]) -> [f32; 3] {
        let phi = observation[ObservationLayout::GOAL_BEARING] * PI;
        let t = self.twist(Vec2::from_angle(phi));
        [
            t.vx / self.limits.linear,
            t.vy / self.limits.linear,
            (t.omega / self.limits.angular).clamp(-1.0, 1.0),
        ]
    }
}

impl Controller for GoToGoal {
    fn name(&self) -> String {
        "go-to-goal".into()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.limits = brief.limits;
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        self.twist(p.pose.to_body(p.target))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drives_at_the_target_at_full_speed_and_turns_toward_it() {
        let g = GoToGoal::default();
        let t = g.twist(Vec2::new(0.0, 4.0));
        assert!(t.vx.abs() < 1e-6 && (t.vy - 3.26).abs() < 1e-6, "{t:?}");
        assert!((t.omega - 2.0 * std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        let mut obs = vec![0.0; 41];
        obs[ObservationLayout::GOAL_BEARING] = 0.5;
        let a = g.action(&obs);
        assert!(
            a[0].abs() < 1e-6 && (a[1] - 1.0).abs() < 1e-6 && a[2] == 1.0,
            "{a:?}"
        );
    }
}
