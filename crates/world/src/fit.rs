//! Whether the robot fits a scenario, or every scenario a generator draws: its
//! footprint clear at the start and every target reachable. These checks query a built
//! [`World`], so they sit above both the scenario data and the world made from it, and
//! the scenario module needs nothing from `world`.

use crate::scenario::{Bounds, Heading, Scenario, ScenarioError, ScenarioGenerator, invalid};
use crate::world::{ObstacleId, World};
use glam::Vec2;
use omninav_kinematics::{Footprint, Pose};
use std::f32::consts::{PI, TAU};

/// Headings tried where the start's heading is drawn per episode, over a half turn: the
/// footprint is a rectangle, the same after a half turn.
const HEADINGS: usize = 24;

/// What an obstacle id means to a user reading a scenario file.
fn obstacle_name(id: ObstacleId) -> String {
    match id {
        ObstacleId::Wall => "the map wall".into(),
        ObstacleId::Static(i) => format!("static_obstacles[{i}]"),
        ObstacleId::Mover(i) => format!("moving_obstacles[{i}] (at t = 0)"),
    }
}

fn overlap(clearance: f32) -> String {
    if clearance < 0.0 {
        format!(" (overlapping it by {:.3} m)", -clearance)
    } else {
        String::new()
    }
}

/// Whether some pose of the footprint with its centre within `reach` of `target` is clear
/// of the fixed obstacles: the target itself and three rings of 16 centres, each at
/// [`HEADINGS`] headings.
fn target_reachable(world: &World, footprint: &Footprint, target: Vec2, reach: f32) -> bool {
    let centres = std::iter::once(target).chain((1..=3).flat_map(|ring| {
        let r = reach * (ring as f32 / 3.0) * 0.999;
        (0..16).map(move |k| target + Vec2::from_angle(k as f32 * TAU / 16.0) * r)
    }));
    centres.into_iter().any(|c| {
        (0..HEADINGS).any(|h| {
            let pose = Pose::new(c.x, c.y, h as f32 * PI / HEADINGS as f32);
            world.nearest_fixed(footprint, &pose).clearance > 0.0
        })
    })
}

impl Scenario {
    /// Checks that the robot fits the layout ([`Scenario::validate`] checks only points):
    /// its footprint at the start pose clear of every static obstacle, every mover at
    /// t = 0 and the walls, and every target reachable, that is some pose of the
    /// footprint with its centre within `reach` (the episode's target radius) of the
    /// target clear of the static obstacles and the walls.
    pub fn validate_robot(&self, footprint: &Footprint, reach: f32) -> Result<(), ScenarioError> {
        let world = World::new(self).map_err(|e| invalid("static_obstacles", e.to_string()))?;
        let n = world.nearest(footprint, &self.start);
        if n.clearance <= 0.0 {
            return Err(invalid(
                "start",
                format!(
                    "the robot's footprint ({} x {} m at heading {} rad) touches {}{}; move the start or the obstacle",
                    footprint.length,
                    footprint.width,
                    self.start.theta,
                    obstacle_name(n.obstacle),
                    overlap(n.clearance)
                ),
            ));
        }
        for (k, t) in self.targets.iter().enumerate() {
            if !target_reachable(&world, footprint, *t, reach) {
                let n = world.nearest_fixed(footprint, &Pose::new(t.x, t.y, 0.0));
                return Err(invalid(
                    format!("targets[{k}]"),
                    format!(
                        "the robot cannot reach it: no pose of its footprint ({} x {} m) with the centre within the target radius ({reach} m) is clear of {}",
                        footprint.length,
                        footprint.width,
                        obstacle_name(n.obstacle)
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl ScenarioGenerator {
    /// Checks that the robot fits every scenario drawn ([`ScenarioGenerator::validate`]
    /// checks only the generator's own numbers): the generated obstacles keep
    /// `clearance` from the start and the targets, which must then be at least the
    /// footprint's circumradius; the fixed obstacles and the walls must clear the
    /// footprint at the start at its heading (every heading where it is drawn); and a
    /// target at `targets.wall_margin` from two walls must be reachable within `reach`.
    /// Targets are drawn away from the fixed obstacles by `clearance` (see
    /// [`ScenarioGenerator::generate`]).
    pub fn validate_robot(&self, footprint: &Footprint, reach: f32) -> Result<(), ScenarioError> {
        let r = footprint.circumradius();
        if (self.movers.count > 0 || self.statics.count > 0 || !self.fixed_obstacles.is_empty())
            && self.clearance < r
        {
            return Err(invalid(
                "clearance",
                format!(
                    "must be at least the robot's circumradius ({r:.3} m, footprint {} x {} m) \
                     so that the robot starts clear of every obstacle at any heading and can \
                     stand on every target, got {}",
                    footprint.length, footprint.width, self.clearance
                ),
            ));
        }
        if let Some(wall_clearance) = self.layout.wall_clearance()
            && wall_clearance < r
        {
            return Err(invalid(
                "layout.wall_clearance",
                format!(
                    "must be at least the robot's circumradius ({r:.3} m) so that the robot \
                     starts clear of the layout's walls at any heading, got {}",
                    wall_clearance
                ),
            ));
        }
        let h = footprint.half_extents().max_element();
        if self.targets.wall_margin + reach * std::f32::consts::FRAC_1_SQRT_2 < h {
            return Err(invalid(
                "targets.wall_margin",
                format!(
                    "a target this close to a corner cannot be reached: the wall margin plus \
                     the target radius over sqrt 2 ({reach} m / 1.414) must be at least half \
                     the footprint's longer side ({h:.3} m), got {}",
                    self.targets.wall_margin
                ),
            ));
        }
        let bounds = Bounds::centred(self.map_size.x, self.map_size.y);
        let headings: Vec<f32> = match self.heading {
            Heading::Fixed(t) => vec![t],
            Heading::Random => (0..HEADINGS)
                .map(|k| k as f32 * PI / HEADINGS as f32)
                .collect(),
        };
        for theta in headings {
            let fixed = Scenario {
                name: self.name.clone(),
                bounds,
                start: Pose::new(self.start.x, self.start.y, theta),
                targets: vec![self.start],
                static_obstacles: self.fixed_obstacles.clone(),
                moving_obstacles: vec![],
            };
            let world =
                World::new(&fixed).map_err(|e| invalid("fixed_obstacles", e.to_string()))?;
            let n = world.nearest(footprint, &fixed.start);
            if n.clearance <= 0.0 {
                let what = match n.obstacle {
                    ObstacleId::Static(i) => format!("fixed_obstacles[{i}]"),
                    other => obstacle_name(other),
                };
                return Err(invalid(
                    "start",
                    format!(
                        "at heading {theta:.3} rad the robot's footprint ({} x {} m) touches \
                         {what}{}; move the start or the obstacle{}",
                        footprint.length,
                        footprint.width,
                        overlap(n.clearance),
                        match self.heading {
                            Heading::Random => " (the heading is drawn per episode)",
                            Heading::Fixed(_) => "",
                        }
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mover::MoverSpec;
    use crate::scenario::{CorridorGen, Layout, TargetGen};
    use crate::shapes::ShapeSpec;

    fn open_map(start: Pose, target: Vec2) -> Scenario {
        Scenario {
            name: "t".into(),
            bounds: Bounds::centred(20.0, 20.0),
            start,
            targets: vec![target],
            static_obstacles: vec![],
            moving_obstacles: vec![],
        }
    }

    fn rule(r: Result<(), ScenarioError>) -> (String, String) {
        match r {
            Err(ScenarioError::Invalid { field, rule }) => (field, rule),
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn the_footprint_at_the_start_must_clear_walls_obstacles_and_movers() {
        let fp = Footprint::default();
        let target = Vec2::new(5.0, 5.0);
        // Centre 0.2 m from the map's left wall: the point is inside, the chassis is not.
        let s = open_map(Pose::new(-9.8, 0.0, 0.0), target);
        s.validate().unwrap();
        let (field, why) = rule(s.validate_robot(&fp, 0.5));
        assert_eq!(field, "start");
        assert!(
            why.contains("the map wall") && why.contains("by 0.183"),
            "{why}"
        );
        // The heading counts: turned a quarter, the narrow side (0.316 m) faces the wall.
        let s = open_map(Pose::new(-9.65, 0.0, 0.0), target);
        assert!(s.validate_robot(&fp, 0.5).is_err());
        let s = open_map(Pose::new(-9.65, 0.0, std::f32::consts::FRAC_PI_2), target);
        s.validate_robot(&fp, 0.5).unwrap();
        let mut s = open_map(Pose::new(0.0, -0.2, 0.0), target);
        s.static_obstacles.push(ShapeSpec::Box {
            center: Vec2::new(0.0, 0.25),
            half_extents: Vec2::new(5.0, 0.25),
            angle: 0.0,
        });
        let (field, why) = rule(s.validate_robot(&fp, 0.5));
        assert_eq!(field, "start");
        assert!(why.contains("static_obstacles[0]"), "{why}");
        let mut s = open_map(Pose::new(0.0, 0.0, 0.0), target);
        s.moving_obstacles.push(MoverSpec {
            start: Vec2::new(1.0, 0.0),
            end: Vec2::new(1.0, 3.0),
            radius: 0.8,
            speed: 1.0,
            phase: 0.0,
        });
        let (_, why) = rule(s.validate_robot(&fp, 0.5));
        assert!(why.contains("moving_obstacles[0] (at t = 0)"), "{why}");
    }

    #[test]
    fn a_target_the_footprint_cannot_get_near_is_refused() {
        let fp = Footprint::default();
        // Against a wall face: the robot reaches it from in front.
        let mut s = open_map(Pose::default(), Vec2::new(5.0, 0.05));
        s.static_obstacles.push(ShapeSpec::Box {
            center: Vec2::new(5.0, -1.0),
            half_extents: Vec2::new(3.0, 1.0),
            angle: 0.0,
        });
        s.validate().unwrap();
        s.validate_robot(&fp, 0.5).unwrap();
        // In a 0.4 m slot between two boxes, narrower than the robot (0.632 m): refused,
        // though the point itself is free.
        let mut s = open_map(Pose::default(), Vec2::new(5.0, 0.0));
        for y in [-1.2, 1.2] {
            s.static_obstacles.push(ShapeSpec::Box {
                center: Vec2::new(5.0, y),
                half_extents: Vec2::new(3.0, 1.0),
                angle: 0.0,
            });
        }
        s.validate().unwrap();
        let (field, why) = rule(s.validate_robot(&fp, 0.5));
        assert_eq!(field, "targets[0]");
        assert!(why.contains("cannot reach"), "{why}");
    }

    #[test]
    fn generators_must_keep_the_robot_clear_at_every_drawn_heading() {
        let fp = Footprint::default();
        ScenarioGenerator::default()
            .validate_robot(&fp, 0.5)
            .unwrap();
        let g = ScenarioGenerator {
            clearance: 0.3,
            ..ScenarioGenerator::default()
        };
        assert_eq!(rule(g.validate_robot(&fp, 0.5)).0, "clearance");
        let g = ScenarioGenerator {
            targets: TargetGen {
                wall_margin: 0.0,
                ..TargetGen::default()
            },
            ..ScenarioGenerator::default()
        };
        assert_eq!(rule(g.validate_robot(&fp, 0.3)).0, "targets.wall_margin");
        // A fixed obstacle 0.45 m beside the start: clear at heading 0 (half width 0.316 m
        // toward it), not at a quarter turn (half length 0.383 m) — fine for a fixed
        // heading, refused for a drawn one.
        let wall = ShapeSpec::Box {
            center: Vec2::new(0.0, 0.45 + 0.5),
            half_extents: Vec2::new(3.0, 0.5),
            angle: 0.0,
        };
        let fixed = ScenarioGenerator {
            heading: Heading::Fixed(0.0),
            fixed_obstacles: vec![wall.clone()],
            ..ScenarioGenerator::default()
        };
        fixed.validate_robot(&fp, 0.5).unwrap();
        let drawn = ScenarioGenerator {
            heading: Heading::Random,
            ..fixed.clone()
        };
        let (field, why) = rule(drawn.validate_robot(&fp, 0.5));
        assert_eq!(field, "start");
        assert!(
            why.contains("fixed_obstacles[0]") && why.contains("drawn"),
            "{why}"
        );
    }

    #[test]
    fn a_trap_must_keep_the_robot_clear_of_its_walls() {
        let tight = ScenarioGenerator {
            layout: Layout::DeadEnd(CorridorGen {
                wall_clearance: 0.3,
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_eq!(
            rule(tight.validate_robot(&Footprint::default(), 1.0)).0,
            "layout.wall_clearance"
        );
    }
}
