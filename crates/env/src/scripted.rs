//! A scripted controller that drives straight at the current target at full speed and
//! turns to face it. It reads only the observation. SPEC §9 uses it as the reference a
//! learned policy must beat.

use crate::omniwheel::ObservationLayout;
use std::f32::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoToGoal {
    pub layout: ObservationLayout,
    /// Fraction of the linear speed limit to drive at.
    pub speed: f32,
    /// Yaw action per radian of goal bearing.
    pub turn_gain: f32,
}

impl GoToGoal {
    pub fn new(layout: ObservationLayout) -> Self {
        Self {
            layout,
            speed: 1.0,
            turn_gain: 1.0,
        }
    }

    /// The normalised action `(v_x, v_y, v_ω) ∈ [−1, 1]³` for an observation.
    pub fn act(&self, observation: &[f32]) -> [f32; 3] {
        let phi = observation[ObservationLayout::GOAL_BEARING] * PI;
        [
            self.speed * phi.cos(),
            self.speed * phi.sin(),
            (self.turn_gain * phi).clamp(-1.0, 1.0),
        ]
    }
}
