//! Moving obstacles: discs in ping-pong motion along a straight segment (SPEC §5).

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A disc that moves back and forth between `start` and `end` at constant `speed`.
///
/// The motion is a closed-form triangle wave of time, so a mover's position at any
/// step is exact and independent of how many steps came before (no drift, no state).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoverSpec {
    pub start: Vec2,
    pub end: Vec2,
    pub radius: f32,
    /// Speed along the segment in m/s.
    pub speed: f32,
    /// Distance (m) already travelled along the out-and-back cycle at `t = 0`, in
    /// `[0, 2·|end − start|)`: 0 starts at `start` heading to `end`.
    #[serde(default)]
    pub phase: f32,
}

impl MoverSpec {
    pub fn segment_length(&self) -> f32 {
        (self.end - self.start).length()
    }

    /// Position and velocity at time `t` (seconds).
    pub fn state_at(&self, t: f64) -> (Vec2, Vec2) {
        let len = self.segment_length() as f64;
        if len <= 0.0 || self.speed == 0.0 {
            return (self.start, Vec2::ZERO);
        }
        let dir = (self.end - self.start) / len as f32;
        let s = (self.phase as f64 + self.speed as f64 * t).rem_euclid(2.0 * len);
        if s <= len {
            (self.start + dir * s as f32, dir * self.speed)
        } else {
            (self.end - dir * (s - len) as f32, -dir * self.speed)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ping_pong_turns_at_both_ends() {
        let m = MoverSpec {
            start: Vec2::new(0.0, 0.0),
            end: Vec2::new(6.0, 0.0),
            radius: 1.0,
            speed: 2.0,
            phase: 0.0,
        };
        let (p, v) = m.state_at(1.0);
        assert!((p - Vec2::new(2.0, 0.0)).length() < 1e-6 && v.x > 0.0);
        let (p, v) = m.state_at(4.0); // 8 m travelled: 2 m back from the end
        assert!((p - Vec2::new(4.0, 0.0)).length() < 1e-5 && v.x < 0.0);
        let (p, _) = m.state_at(6.0); // one full cycle
        assert!(p.length() < 1e-5);
    }

    #[test]
    fn phase_shifts_the_cycle() {
        let m = MoverSpec {
            start: Vec2::new(0.0, 0.0),
            end: Vec2::new(0.0, 6.0),
            radius: 1.0,
            speed: 1.0,
            phase: 9.0,
        };
        let (p, v) = m.state_at(0.0);
        assert!((p - Vec2::new(0.0, 3.0)).length() < 1e-5 && v.y < 0.0);
    }
}
