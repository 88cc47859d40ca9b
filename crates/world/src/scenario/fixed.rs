//! One concrete layout (the scenario an episode runs in) and the checks on its points,
//! shapes and movers. The robot's fit is checked in `crate::fit`.

use super::{Bounds, ScenarioError, check_positive, invalid};
use crate::mover::MoverSpec;
use crate::shapes::ShapeSpec;
use glam::Vec2;
use omninav_kinematics::Pose;
use serde::{Deserialize, Serialize};

/// One concrete episode layout: map, start pose, targets in visiting order, obstacles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub name: String,
    pub bounds: Bounds,
    pub start: Pose,
    pub targets: Vec<Vec2>,
    #[serde(default)]
    pub static_obstacles: Vec<ShapeSpec>,
    #[serde(default)]
    pub moving_obstacles: Vec<MoverSpec>,
}

impl Scenario {
    /// Checks the layout for what would make an episode meaningless: an empty or
    /// inverted map, no targets, points outside the map, invalid shapes or movers.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let b = &self.bounds;
        if !(b.min.is_finite() && b.max.is_finite() && b.max.x > b.min.x && b.max.y > b.min.y) {
            return Err(invalid("bounds", "max must exceed min on both axes"));
        }
        if !(self.start.x.is_finite() && self.start.y.is_finite() && self.start.theta.is_finite()) {
            return Err(invalid("start", "must be finite"));
        }
        if !b.contains(self.start.position(), 0.0) {
            return Err(invalid("start", "lies outside the map"));
        }
        if self.targets.is_empty() {
            return Err(invalid("targets", "at least one target is needed"));
        }
        for (i, t) in self.targets.iter().enumerate() {
            if !t.is_finite() || !b.contains(*t, 0.0) {
                return Err(invalid(format!("targets[{i}]"), "lies outside the map"));
            }
        }
        let mut parts = Vec::new();
        for (i, s) in self.static_obstacles.iter().enumerate() {
            let p = s
                .parts()
                .map_err(|e| invalid(format!("static_obstacles[{i}]"), e.to_string()))?;
            parts.extend(p.into_iter().map(|p| (i, p)));
        }
        let inside = |q: Vec2| {
            parts.iter().find_map(|(i, p)| {
                let hit = match p {
                    crate::shapes::Part::Disc { center, radius } => {
                        (q - *center).length() <= *radius
                    }
                    crate::shapes::Part::Convex(c) => c.contains(q),
                };
                hit.then_some(*i)
            })
        };
        if let Some(i) = inside(self.start.position()) {
            return Err(invalid(
                "start",
                format!("lies inside static_obstacles[{i}]"),
            ));
        }
        for (k, t) in self.targets.iter().enumerate() {
            if let Some(i) = inside(*t) {
                return Err(invalid(
                    format!("targets[{k}]"),
                    format!("lies inside static_obstacles[{i}]"),
                ));
            }
        }
        for (i, m) in self.moving_obstacles.iter().enumerate() {
            let f = |n: &str| format!("moving_obstacles[{i}].{n}");
            check_positive(&f("radius"), m.radius)?;
            if !(m.speed.is_finite() && m.speed >= 0.0) {
                return Err(invalid(f("speed"), "must be finite and not negative"));
            }
            if !(m.start.is_finite() && m.end.is_finite() && m.phase.is_finite()) {
                return Err(invalid(f("start"), "start, end and phase must be finite"));
            }
            if !b.contains(m.start, 0.0) || !b.contains(m.end, 0.0) {
                return Err(invalid(f("start"), "the segment leaves the map"));
            }
        }
        Ok(())
    }
}
