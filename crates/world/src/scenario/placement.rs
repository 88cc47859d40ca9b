//! Drawing a scenario from the generator and a seed: the start heading, the targets,
//! the random static obstacles and the movers, each redrawn until it keeps its
//! clearances or the tries run out.

use super::layouts::parts_of;
use super::structures::sweep_clear;
use super::{
    Bounds, Heading, Layout, Placement, Scenario, ScenarioError, ScenarioGenerator, StaticKind,
    invalid,
};
use crate::mover::MoverSpec;
use crate::shapes::Part;
use crate::shapes::ShapeSpec;
use glam::Vec2;
use omninav_kinematics::Pose;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::{PI, TAU};

impl ScenarioGenerator {
    /// The scenario for `seed`: the same seed always gives the same scenario.
    pub fn generate(&self, seed: u64) -> Result<Scenario, ScenarioError> {
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bounds = Bounds::centred(self.map_size.x, self.map_size.y);
        let theta = match self.heading {
            Heading::Random => rng.random_range(-PI..PI),
            Heading::Fixed(t) => t,
        };
        let start = Pose::new(self.start.x, self.start.y, theta);
        let mut static_obstacles = self.fixed_obstacles.clone();
        let targets = match (&self.layout, self.layout.geometry()) {
            (Layout::Doorway(d), _) => {
                let (walls, first) = self.place_doorways(&mut rng, &bounds, d)?;
                let parts = parts_of(&walls, "layout")?;
                static_obstacles.extend(walls);
                self.place_targets(&mut rng, &bounds, Some(first), &parts)?
            }
            (Layout::Rooms(r), _) => {
                let (walls, targets) = self.place_rooms(&mut rng, &bounds, r)?;
                static_obstacles.extend(walls);
                targets
            }
            (_, None) => self.place_targets(&mut rng, &bounds, None, &[])?,
            (_, Some(g)) => {
                let (trap, first) = self.place_trap(&mut rng, &bounds, &g)?;
                let parts = trap.parts().map_err(|e| invalid("layout", e.to_string()))?;
                static_obstacles.push(trap);
                self.place_targets(&mut rng, &bounds, Some(first), &parts)?
            }
        };
        let keep_clear: Vec<Vec2> = std::iter::once(self.start)
            .chain(targets.iter().copied())
            .collect();
        for k in 0..self.statics.count {
            static_obstacles.push(self.place_static(&mut rng, &bounds, &keep_clear, k)?);
        }
        // Only the statics before the movers, and only when asked: the paper's
        // scenarios draw their movers as they always did.
        let walls = if self.movers.avoid_statics {
            parts_of(&static_obstacles, "static_obstacles")?
        } else {
            vec![]
        };
        let mut moving_obstacles = Vec::with_capacity(self.movers.count);
        for k in 0..self.movers.count {
            moving_obstacles.push(self.place_mover(&mut rng, &bounds, &keep_clear, &walls, k)?);
        }
        let scenario = Scenario {
            name: format!("{}#{seed}", self.name),
            bounds,
            start,
            targets,
            static_obstacles,
            moving_obstacles,
        };
        scenario.validate()?;
        Ok(scenario)
    }

    /// Draws the targets; `first`, when given, is already placed (by the layout) and
    /// the rest keep `clearance` from `extra` as from the fixed obstacles.
    fn place_targets(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        first: Option<Vec2>,
        extra: &[crate::shapes::Part],
    ) -> Result<Vec<Vec2>, ScenarioError> {
        let g = &self.targets;
        let lo = bounds.min + Vec2::splat(g.wall_margin);
        let hi = bounds.max - Vec2::splat(g.wall_margin);
        if lo.x >= hi.x || lo.y >= hi.y {
            return Err(invalid(
                "targets.wall_margin",
                "leaves no room inside the map",
            ));
        }
        let fixed = self.fixed_parts()?;
        let clear_of_fixed = |p: Vec2| {
            fixed
                .iter()
                .chain(extra)
                .all(|f| f.distance_to_point(p) >= self.clearance)
        };
        let mut out: Vec<Vec2> = Vec::with_capacity(g.count);
        out.extend(first);
        for k in out.len()..g.count {
            let prev = out.last().copied().unwrap_or(self.start);
            let mut placed = None;
            for _ in 0..self.max_tries {
                let p = Vec2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
                let d = (p - prev).length();
                if d >= g.min_spacing && d <= g.max_spacing && clear_of_fixed(p) {
                    placed = Some(p);
                    break;
                }
            }
            out.push(placed.ok_or_else(|| ScenarioError::Placement {
                what: format!("target {k}"),
                tries: self.max_tries,
            })?);
        }
        Ok(out)
    }

    fn place_mover(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        keep_clear: &[Vec2],
        walls: &[Part],
        k: usize,
    ) -> Result<MoverSpec, ScenarioError> {
        let g = &self.movers;
        for _ in 0..self.max_tries {
            let radius = g.radius.sample(rng);
            let speed = g.speed.sample(rng);
            let dir = Vec2::from_angle(rng.random_range(0.0..TAU));
            let centre = match g.placement {
                Placement::Uniform => Vec2::new(
                    rng.random_range(bounds.min.x..bounds.max.x),
                    rng.random_range(bounds.min.y..bounds.max.y),
                ),
                Placement::NearRoute { spread } => {
                    let leg = rng.random_range(0..keep_clear.len() - 1);
                    let (a, b) = (keep_clear[leg], keep_clear[leg + 1]);
                    let along = a + (b - a) * rng.random_range(0.0f32..=1.0);
                    let side = (b - a).normalize_or_zero().perp();
                    along + side * rng.random_range(-spread..=spread)
                }
            };
            let half = dir * (g.segment_length / 2.0);
            let (start, end) = (centre - half, centre + half);
            if !bounds.contains(start, radius) || !bounds.contains(end, radius) {
                continue;
            }
            let phase = if g.segment_length > 0.0 {
                rng.random_range(0.0..2.0 * g.segment_length)
            } else {
                0.0
            };
            let m = MoverSpec {
                start,
                end,
                radius,
                speed,
                phase,
            };
            let (p0, _) = m.state_at(0.0);
            if keep_clear
                .iter()
                .all(|q| (p0 - *q).length() - radius >= self.clearance)
                && (walls.is_empty() || sweep_clear(walls, start, end, radius, 0.1))
            {
                return Ok(m);
            }
        }
        Err(ScenarioError::Placement {
            what: format!("moving obstacle {k}"),
            tries: self.max_tries,
        })
    }

    fn place_static(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        keep_clear: &[Vec2],
        k: usize,
    ) -> Result<ShapeSpec, ScenarioError> {
        let g = &self.statics;
        for _ in 0..self.max_tries {
            let kind = g.kinds[rng.random_range(0..g.kinds.len())];
            let s = g.size.sample(rng);
            let (at, angle) = match g.placement {
                Placement::Uniform => {
                    let at = Vec2::new(
                        rng.random_range(bounds.min.x..bounds.max.x),
                        rng.random_range(bounds.min.y..bounds.max.y),
                    );
                    (at, rng.random_range(-PI..PI))
                }
                Placement::NearRoute { spread } => {
                    let leg = rng.random_range(0..keep_clear.len() - 1);
                    let (a, b) = (keep_clear[leg], keep_clear[leg + 1]);
                    let along = a + (b - a) * rng.random_range(0.0f32..=1.0);
                    let side = (b - a).normalize_or_zero().perp();
                    let at = along + side * rng.random_range(-spread..=spread);
                    (at, (a - at).to_angle())
                }
            };
            let t = g.thickness;
            let shape = match kind {
                StaticKind::Disc => ShapeSpec::Disc {
                    center: at,
                    radius: s / 2.0,
                },
                StaticKind::Box => ShapeSpec::Box {
                    center: at,
                    half_extents: Vec2::new(s / 2.0, rng.random_range(0.25..=0.5) * s / 2.0),
                    angle,
                },
                StaticKind::UTrap => ShapeSpec::UTrap {
                    base: at,
                    facing: angle,
                    inner_width: s,
                    depth: s,
                    thickness: t,
                },
                StaticKind::LTrap => ShapeSpec::LTrap {
                    corner: at,
                    // The inside of an L spans `angle` to `angle + 90°`; near the route
                    // its bisector, like a U's or V's mouth, points at the leg's start.
                    angle: match g.placement {
                        Placement::Uniform => angle,
                        Placement::NearRoute { .. } => angle - std::f32::consts::FRAC_PI_4,
                    },
                    arm_a: s,
                    arm_b: s,
                    thickness: t,
                },
                StaticKind::VTrap => ShapeSpec::VTrap {
                    apex: at,
                    facing: angle,
                    opening: PI / 3.0,
                    arm_length: s,
                    thickness: t,
                },
                StaticKind::Polygon => random_polygon(rng, at, s, angle),
            };
            let (c, r) = shape
                .bounding_circle()
                .map_err(|e| invalid("statics", e.to_string()))?;
            if !bounds.contains(c, r) {
                continue;
            }
            if keep_clear
                .iter()
                .all(|q| (c - *q).length() - r >= self.clearance)
            {
                return Ok(shape);
            }
        }
        Err(ScenarioError::Placement {
            what: format!("static obstacle {k}"),
            tries: self.max_tries,
        })
    }
}

/// A convex polygon of 3–7 corners on an ellipse of diameter `size` and aspect
/// 0.5–1 turned by `angle`: points on an ellipse are strictly convex in any order
/// around it, and the jittered spacing keeps corners apart.
fn random_polygon(rng: &mut ChaCha8Rng, at: Vec2, size: f32, angle: f32) -> ShapeSpec {
    let n = rng.random_range(3..=7usize);
    let aspect = rng.random_range(0.5f32..=1.0);
    let step = TAU / n as f32;
    let rot = Vec2::from_angle(angle);
    let points = (0..n)
        .map(|k| {
            let a = (k as f32 + rng.random_range(-0.3f32..=0.3)) * step;
            let local = Vec2::new(a.cos(), aspect * a.sin()) * (size / 2.0);
            at + rot.rotate(local)
        })
        .collect();
    ShapeSpec::Polygon { points }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::layouts::distance_to_parts;
    use crate::scenario::{MoverGen, Span, StaticGen, TargetGen};
    use crate::world::World;

    #[test]
    fn traps_near_the_route_open_toward_the_robot() {
        let g = ScenarioGenerator {
            targets: TargetGen {
                count: 1,
                min_spacing: 20.0,
                max_spacing: 30.0,
                ..Default::default()
            },
            movers: MoverGen {
                count: 0,
                ..Default::default()
            },
            statics: StaticGen {
                count: 3,
                kinds: vec![StaticKind::UTrap, StaticKind::VTrap],
                placement: Placement::NearRoute { spread: 2.0 },
                ..Default::default()
            },
            ..Default::default()
        };
        for seed in 0..20 {
            let s = g.generate(seed).unwrap();
            let (a, b) = (s.start.position(), s.targets[0]);
            for o in &s.static_obstacles {
                let (anchor, facing) = match o {
                    ShapeSpec::UTrap { base, facing, .. } => (*base, *facing),
                    ShapeSpec::VTrap { apex, facing, .. } => (*apex, *facing),
                    other => panic!("unexpected {other:?}"),
                };
                let t = ((anchor - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                assert!(
                    (a + (b - a) * t - anchor).length() <= 2.0 + 1e-3,
                    "{anchor}"
                );
                let to_start = (a - anchor).normalize();
                assert!(
                    Vec2::from_angle(facing).dot(to_start) > 0.999,
                    "mouth toward the start"
                );
            }
        }
    }

    #[test]
    fn same_seed_same_scenario_other_seed_other() {
        let g = ScenarioGenerator::default();
        assert_eq!(g.generate(7).unwrap(), g.generate(7).unwrap());
        assert_ne!(g.generate(7).unwrap(), g.generate(8).unwrap());
    }

    #[test]
    fn generated_scenarios_obey_the_spec() {
        let g = ScenarioGenerator {
            statics: StaticGen {
                count: 3,
                ..Default::default()
            },
            ..Default::default()
        };
        for seed in 0..50 {
            let s = g.generate(seed).unwrap();
            assert_eq!(s.targets.len(), 2);
            assert_eq!(s.moving_obstacles.len(), 5);
            assert_eq!(s.static_obstacles.len(), 3);
            let pts: Vec<Vec2> = std::iter::once(s.start.position())
                .chain(s.targets.clone())
                .collect();
            for m in &s.moving_obstacles {
                assert!((1.5..=2.5).contains(&m.radius));
                assert!((m.segment_length() - 6.0).abs() < 1e-4);
                assert!(s.bounds.contains(m.start, m.radius) && s.bounds.contains(m.end, m.radius));
                let (p0, _) = m.state_at(0.0);
                for q in &pts {
                    assert!((p0 - *q).length() - m.radius >= 3.0 - 1e-4);
                }
            }
            for (i, t) in s.targets.iter().enumerate() {
                assert!(s.bounds.contains(*t, 5.0));
                let prev = if i == 0 {
                    s.start.position()
                } else {
                    s.targets[i - 1]
                };
                assert!((*t - prev).length() >= 10.0);
            }
        }
    }

    #[test]
    fn impossible_placement_is_an_error_not_a_hang() {
        let g = ScenarioGenerator {
            map_size: Vec2::new(12.0, 12.0),
            targets: TargetGen {
                count: 1,
                wall_margin: 1.0,
                min_spacing: 1.0,
                max_spacing: 10.0,
            },
            clearance: 20.0,
            max_tries: 50,
            ..Default::default()
        };
        assert!(matches!(
            g.generate(1),
            Err(ScenarioError::Placement { .. })
        ));
    }

    #[test]
    fn generated_targets_keep_clear_of_the_fixed_obstacles() {
        let block = ShapeSpec::Box {
            center: Vec2::new(10.0, 0.0),
            half_extents: Vec2::new(8.0, 8.0),
            angle: 0.0,
        };
        let part = block.parts().unwrap().remove(0);
        let g = ScenarioGenerator {
            fixed_obstacles: vec![block],
            ..ScenarioGenerator::default()
        };
        for seed in 0..50 {
            let s = g.generate(seed).unwrap();
            for t in &s.targets {
                assert!(
                    part.distance_to_point(*t) >= g.clearance,
                    "seed {seed}: {t}"
                );
            }
        }
    }
    #[test]
    fn clutter_polygons_are_convex_and_keep_clear() {
        let g = ScenarioGenerator {
            statics: StaticGen {
                count: 12,
                kinds: vec![StaticKind::Box, StaticKind::Polygon],
                size: Span(2.0, 5.0),
                ..Default::default()
            },
            ..Default::default()
        };
        let mut polygons = 0;
        for seed in 0..30 {
            let s = g.generate(seed).unwrap();
            World::new(&s).unwrap();
            for o in &s.static_obstacles {
                polygons += matches!(o, ShapeSpec::Polygon { .. }) as usize;
                let parts = o.parts().unwrap();
                for q in std::iter::once(s.start.position()).chain(s.targets.clone()) {
                    assert!(distance_to_parts(&parts, q) >= g.clearance - 1e-4);
                }
            }
        }
        assert!(polygons > 100, "{polygons}");
    }
}
