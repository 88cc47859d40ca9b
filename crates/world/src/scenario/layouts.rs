//! The trap or dead-end corridor the generator lays across the first leg: both seen as
//! one trap geometry, its checks, and how the trap and the first target are placed
//! around the start so that the straight route runs into it.

use super::{
    Bounds, Layout, ScenarioError, ScenarioGenerator, Span, StaticKind, TrapStart, TrapTarget,
    check_positive, invalid,
};
use crate::shapes::ShapeSpec;
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f32::consts::PI;

/// A trap or a corridor in common terms, with the field names errors use.
pub(crate) struct TrapGeometry<'a> {
    kinds: &'a [StaticKind],
    depth: Span,
    mouth: Span,
    thickness: f32,
    start: TrapStart,
    target: TrapTarget,
    pub(crate) wall_clearance: f32,
    depth_field: &'static str,
    mouth_field: &'static str,
}

impl Layout {
    /// The trap or corridor in common terms; `None` for the layouts that are not traps.
    pub(crate) fn geometry(&self) -> Option<TrapGeometry<'_>> {
        match self {
            Layout::Open | Layout::Doorway(_) | Layout::Rooms(_) => None,
            Layout::Trap(t) => Some(TrapGeometry {
                kinds: &t.kinds,
                depth: t.depth,
                mouth: t.mouth,
                thickness: t.thickness,
                start: t.start,
                target: t.target,
                wall_clearance: t.wall_clearance,
                depth_field: "layout.depth",
                mouth_field: "layout.mouth",
            }),
            Layout::DeadEnd(c) => Some(TrapGeometry {
                kinds: &[StaticKind::UTrap],
                depth: c.length,
                mouth: c.width,
                thickness: c.thickness,
                start: c.start,
                target: c.target,
                wall_clearance: c.wall_clearance,
                depth_field: "layout.length",
                mouth_field: "layout.width",
            }),
        }
    }
}

impl TrapGeometry<'_> {
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        if self.kinds.is_empty() {
            return Err(invalid("layout.kinds", "list at least one kind"));
        }
        if let Some(k) = self
            .kinds
            .iter()
            .find(|k| !matches!(k, StaticKind::UTrap | StaticKind::LTrap | StaticKind::VTrap))
        {
            return Err(invalid(
                "layout.kinds",
                format!("a trap is UTrap, LTrap or VTrap, got {k:?}"),
            ));
        }
        self.depth.check(self.depth_field, false)?;
        self.mouth.check(self.mouth_field, false)?;
        check_positive("layout.thickness", self.thickness)?;
        match self.start {
            TrapStart::Outside { gap } => gap.check("layout.start.gap", true)?,
            TrapStart::Inside { fraction } => {
                fraction.check("layout.start.fraction", true)?;
                if fraction.1 >= 1.0 {
                    return Err(invalid(
                        "layout.start.fraction",
                        format!("must stay below 1 (the back wall), got {}", fraction.1),
                    ));
                }
            }
        }
        match self.target {
            TrapTarget::Behind { distance } => distance.check("layout.target.distance", true)?,
            TrapTarget::Beside { distance, along } => {
                distance.check("layout.target.distance", true)?;
                along.check("layout.target.along", true)?;
                if along.1 > 1.0 {
                    return Err(invalid(
                        "layout.target.along",
                        format!("is a fraction of the depth, at most 1, got {}", along.1),
                    ));
                }
                if self.kinds.iter().any(|k| *k != StaticKind::UTrap) {
                    return Err(invalid(
                        "layout.target",
                        "Beside needs side walls: list only UTrap in kinds",
                    ));
                }
            }
        }
        if !(self.wall_clearance.is_finite() && self.wall_clearance >= 0.0) {
            return Err(invalid(
                "layout.wall_clearance",
                "must be finite and not negative",
            ));
        }
        Ok(())
    }
}

/// Signed distance from `q` to the nearest of `parts` (negative inside).
pub(super) fn distance_to_parts(parts: &[crate::shapes::Part], q: Vec2) -> f32 {
    parts
        .iter()
        .map(|p| match p {
            crate::shapes::Part::Convex(c) if c.contains(q) => -1.0,
            other => other.distance_to_point(q),
        })
        .fold(f32::INFINITY, f32::min)
}

/// The parts of every shape; an invalid shape is an error naming `field`.
pub(super) fn parts_of(
    shapes: &[ShapeSpec],
    field: &str,
) -> Result<Vec<crate::shapes::Part>, ScenarioError> {
    let mut out = Vec::new();
    for s in shapes {
        out.extend(s.parts().map_err(|e| invalid(field, e.to_string()))?);
    }
    Ok(out)
}

/// Whether the segment `a → b` touches any of `parts`.
pub fn segment_hits(parts: &[crate::shapes::Part], a: Vec2, b: Vec2) -> bool {
    let len = (b - a).length();
    let d = (b - a) / len.max(f32::MIN_POSITIVE);
    parts.iter().any(|p| match p {
        crate::shapes::Part::Convex(c) => c.cast_ray(a, d, len).is_some(),
        crate::shapes::Part::Disc { center, radius } => {
            let t = (*center - a).dot(d).clamp(0.0, len);
            (a + d * t - *center).length() <= *radius
        }
    })
}

impl ScenarioGenerator {
    /// The fixed obstacles' parts.
    pub(super) fn fixed_parts(&self) -> Result<Vec<crate::shapes::Part>, ScenarioError> {
        parts_of(&self.fixed_obstacles, "fixed_obstacles")
    }

    /// Whether a layout's walls `parts` and its first `target` keep their gaps: the
    /// walls `wall_clearance` from the start and `clearance` from the target, the target
    /// `clearance` from the fixed obstacles, and the straight route start → target
    /// runs into the walls.
    pub(super) fn layout_keeps_clear(
        &self,
        parts: &[crate::shapes::Part],
        fixed: &[crate::shapes::Part],
        target: Vec2,
        wall_clearance: f32,
    ) -> bool {
        distance_to_parts(parts, self.start) >= wall_clearance
            && distance_to_parts(parts, target) >= self.clearance
            && distance_to_parts(fixed, target) >= self.clearance
            && segment_hits(parts, self.start, target)
    }

    /// The trap across the first leg and the first target: redrawn until the trap lies
    /// in the map, keeps `wall_clearance` from the start and `clearance` from the
    /// target, the target lies `wall_margin` inside the walls and clear of the fixed
    /// obstacles, and the straight segment start → target runs into the trap.
    pub(super) fn place_trap(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        g: &TrapGeometry,
    ) -> Result<(ShapeSpec, Vec2), ScenarioError> {
        let fixed = self.fixed_parts()?;
        let s = self.start;
        let t = g.thickness;
        for _ in 0..self.max_tries {
            let kind = g.kinds[rng.random_range(0..g.kinds.len())];
            let depth = g.depth.sample(rng);
            let mouth = g.mouth.sample(rng);
            let angle = rng.random_range(-PI..PI);
            // `u` points from the start along the axis into the trap; distances below are
            // measured along it from the start, the mouth's plane at `mouth_at`.
            let u = Vec2::from_angle(angle);
            let mouth_at = match g.start {
                TrapStart::Outside { gap } => gap.sample(rng),
                TrapStart::Inside { fraction } => -fraction.sample(rng) * depth,
            };
            let facing = angle + PI;
            let back = s + u * (mouth_at + depth);
            let shape = match kind {
                StaticKind::LTrap => ShapeSpec::LTrap {
                    corner: back,
                    angle: facing - std::f32::consts::FRAC_PI_4,
                    arm_a: depth * std::f32::consts::SQRT_2,
                    arm_b: depth * std::f32::consts::SQRT_2,
                    thickness: t,
                },
                StaticKind::VTrap => ShapeSpec::VTrap {
                    apex: back,
                    facing,
                    opening: 2.0 * (mouth / 2.0).atan2(depth),
                    arm_length: depth.hypot(mouth / 2.0),
                    thickness: t,
                },
                _ => ShapeSpec::UTrap {
                    base: back + u * t,
                    facing,
                    inner_width: mouth,
                    depth,
                    thickness: t,
                },
            };
            let target = match g.target {
                TrapTarget::Behind { distance } => back + u * (t + distance.sample(rng)),
                TrapTarget::Beside { distance, along } => {
                    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    let out = mouth / 2.0 + t + distance.sample(rng);
                    s + u * (mouth_at + along.sample(rng) * depth) + u.perp() * (side * out)
                }
            };
            let (c, r) = shape
                .bounding_circle()
                .map_err(|e| invalid("layout", e.to_string()))?;
            if !bounds.contains(c, r) || !bounds.contains(target, self.targets.wall_margin) {
                continue;
            }
            let parts = shape
                .parts()
                .map_err(|e| invalid("layout", e.to_string()))?;
            if self.layout_keeps_clear(&parts, &fixed, target, g.wall_clearance) {
                return Ok((shape, target));
            }
        }
        Err(ScenarioError::Placement {
            what: "the trap across the route and the first target".into(),
            tries: self.max_tries,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{CorridorGen, Scenario, TargetGen, TrapGen};
    use omninav_kinematics::Footprint;

    fn trap_generator(
        kinds: Vec<StaticKind>,
        start: TrapStart,
        target: TrapTarget,
    ) -> ScenarioGenerator {
        ScenarioGenerator {
            map_size: Vec2::new(60.0, 60.0),
            targets: TargetGen {
                count: 2,
                ..Default::default()
            },
            layout: Layout::Trap(TrapGen {
                kinds,
                start,
                target,
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    /// The trap's anchor (deepest point of its axis) and the direction its mouth faces.
    fn mouth_of(shape: &ShapeSpec) -> (Vec2, f32) {
        match shape {
            ShapeSpec::UTrap { base, facing, .. } => (*base, *facing),
            ShapeSpec::VTrap { apex, facing, .. } => (*apex, *facing),
            ShapeSpec::LTrap { corner, angle, .. } => {
                (*corner, angle + std::f32::consts::FRAC_PI_4)
            }
            other => panic!("not a trap: {other:?}"),
        }
    }

    /// Every invariant a trap-across-the-route scenario promises.
    fn check_trap_scenario(g: &ScenarioGenerator, s: &Scenario) {
        let geo = g.layout.geometry().unwrap();
        let trap = &s.static_obstacles[g.fixed_obstacles.len()];
        let parts = trap.parts().unwrap();
        let (a, b) = (s.start.position(), s.targets[0]);
        assert!(
            segment_hits(&parts, a, b),
            "{}: the straight route misses the trap",
            s.name
        );
        let (anchor, facing) = mouth_of(trap);
        let to_start = (a - anchor).normalize();
        assert!(
            Vec2::from_angle(facing).dot(to_start) > 0.999,
            "{}: the mouth does not face the start",
            s.name
        );
        assert!(distance_to_parts(&parts, a) >= geo.wall_clearance - 1e-4);
        for t in &s.targets {
            assert!(
                distance_to_parts(&parts, *t) >= g.clearance - 1e-4,
                "{}",
                s.name
            );
            assert!(s.bounds.contains(*t, g.targets.wall_margin - 1e-4));
        }
        let (c, r) = trap.bounding_circle().unwrap();
        assert!(s.bounds.contains(c, r - 1e-3));
        if let TrapTarget::Behind { .. } = geo.target {
            // Behind: beyond the anchor, on the far side from the start.
            assert!((b - anchor).dot(anchor - a) > 0.0, "{}", s.name);
        }
        let pts: Vec<Vec2> = std::iter::once(a).chain(s.targets.clone()).collect();
        for m in &s.moving_obstacles {
            let (p0, _) = m.state_at(0.0);
            for q in &pts {
                assert!((p0 - *q).length() - m.radius >= g.clearance - 1e-4);
            }
        }
        s.validate().unwrap();
        s.validate_robot(&Footprint::default(), 1.0).unwrap();
    }

    #[test]
    fn traps_across_the_route_face_the_start_with_the_target_behind() {
        let starts = [
            TrapStart::Outside {
                gap: Span(5.0, 8.0),
            },
            TrapStart::Outside {
                gap: Span(1.0, 2.5),
            },
            TrapStart::Inside {
                fraction: Span(0.2, 0.5),
            },
        ];
        for kind in [StaticKind::UTrap, StaticKind::LTrap, StaticKind::VTrap] {
            for start in starts {
                let g = trap_generator(
                    vec![kind],
                    start,
                    TrapTarget::Behind {
                        distance: Span(3.0, 5.0),
                    },
                );
                g.validate_robot(&Footprint::default(), 1.0).unwrap();
                for seed in 0..30 {
                    let s = g.generate(seed).unwrap();
                    assert_eq!(s.targets.len(), 2);
                    assert_eq!(s.moving_obstacles.len(), 5);
                    check_trap_scenario(&g, &s);
                }
            }
        }
    }

    #[test]
    fn a_start_inside_lies_between_the_arms_of_the_u() {
        let g = trap_generator(
            vec![StaticKind::UTrap],
            TrapStart::Inside {
                fraction: Span(0.2, 0.6),
            },
            TrapTarget::Behind {
                distance: Span(3.0, 5.0),
            },
        );
        for seed in 0..30 {
            let s = g.generate(seed).unwrap();
            let ShapeSpec::UTrap {
                base,
                facing,
                inner_width,
                depth,
                thickness,
            } = s.static_obstacles[0]
            else {
                panic!()
            };
            let local = Vec2::from_angle(-facing).rotate(s.start.position() - base);
            assert!(
                local.x > thickness && local.x < thickness + depth,
                "{local}"
            );
            assert!(local.y.abs() < inner_width / 2.0, "{local}");
        }
    }

    #[test]
    fn dead_end_corridors_close_the_route_with_the_target_beyond_or_beside() {
        for start in [
            TrapStart::Outside {
                gap: Span(1.0, 4.0),
            },
            TrapStart::Inside {
                fraction: Span(0.2, 0.7),
            },
        ] {
            for target in [
                TrapTarget::Behind {
                    distance: Span(3.0, 5.0),
                },
                TrapTarget::Beside {
                    distance: Span(3.0, 5.0),
                    along: Span(0.4, 0.9),
                },
            ] {
                let g = ScenarioGenerator {
                    map_size: Vec2::new(60.0, 60.0),
                    targets: TargetGen {
                        count: 1,
                        ..Default::default()
                    },
                    layout: Layout::DeadEnd(CorridorGen {
                        start,
                        target,
                        ..Default::default()
                    }),
                    ..Default::default()
                };
                g.validate_robot(&Footprint::default(), 1.0).unwrap();
                for seed in 0..30 {
                    let s = g.generate(seed).unwrap();
                    check_trap_scenario(&g, &s);
                    let ShapeSpec::UTrap {
                        inner_width, depth, ..
                    } = s.static_obstacles[0]
                    else {
                        panic!()
                    };
                    assert!((8.0..=15.0).contains(&depth) && (2.5..=4.0).contains(&inner_width));
                }
            }
        }
    }

    #[test]
    fn layouts_are_deterministic_in_the_seed() {
        let g = trap_generator(
            vec![StaticKind::UTrap, StaticKind::LTrap, StaticKind::VTrap],
            TrapStart::Outside {
                gap: Span(1.0, 8.0),
            },
            TrapTarget::Behind {
                distance: Span(3.0, 5.0),
            },
        );
        assert_eq!(g.generate(11).unwrap(), g.generate(11).unwrap());
        assert_ne!(g.generate(11).unwrap(), g.generate(12).unwrap());
        let c = ScenarioGenerator {
            layout: Layout::DeadEnd(CorridorGen::default()),
            map_size: Vec2::new(60.0, 60.0),
            ..Default::default()
        };
        assert_eq!(c.generate(3).unwrap(), c.generate(3).unwrap());
    }

    #[test]
    fn bad_layout_values_name_the_field() {
        let field = |layout: Layout| match (ScenarioGenerator {
            layout,
            ..Default::default()
        })
        .validate()
        {
            Err(ScenarioError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let trap = |f: fn(&mut TrapGen)| {
            let mut t = TrapGen::default();
            f(&mut t);
            Layout::Trap(t)
        };
        assert_eq!(
            field(trap(|t| t.kinds = vec![StaticKind::Disc])),
            "layout.kinds"
        );
        assert_eq!(field(trap(|t| t.kinds.clear())), "layout.kinds");
        assert_eq!(field(trap(|t| t.depth = Span(5.0, 4.0))), "layout.depth");
        assert_eq!(field(trap(|t| t.mouth = Span(0.0, 4.0))), "layout.mouth");
        assert_eq!(field(trap(|t| t.thickness = f32::NAN)), "layout.thickness");
        assert_eq!(
            field(trap(|t| t.start = TrapStart::Inside {
                fraction: Span(0.5, 1.0)
            })),
            "layout.start.fraction"
        );
        assert_eq!(
            field(trap(|t| t.target = TrapTarget::Beside {
                distance: Span(3.0, 4.0),
                along: Span(0.2, 0.8)
            })),
            "layout.target"
        );
        assert_eq!(
            field(Layout::DeadEnd(CorridorGen {
                width: Span(-1.0, 3.0),
                ..Default::default()
            })),
            "layout.width"
        );
        assert_eq!(
            field(Layout::DeadEnd(CorridorGen {
                target: TrapTarget::Beside {
                    distance: Span(3.0, 4.0),
                    along: Span(0.2, 1.5)
                },
                ..Default::default()
            })),
            "layout.target.along"
        );
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        fn start_mode() -> impl Strategy<Value = TrapStart> {
            prop_oneof![
                (0.0f32..10.0, 0.0f32..4.0).prop_map(|(lo, w)| TrapStart::Outside {
                    gap: Span(lo, lo + w)
                }),
                (0.0f32..0.5, 0.0f32..0.3).prop_map(|(lo, w)| TrapStart::Inside {
                    fraction: Span(lo, lo + w)
                }),
            ]
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(64))]
            #[test]
            fn any_trap_blocks_the_route_from_the_start(
                seed in any::<u64>(),
                kind in prop::sample::select(vec![StaticKind::UTrap, StaticKind::LTrap, StaticKind::VTrap]),
                depth in 3.0f32..8.0,
                mouth in 4.0f32..7.0,
                start in start_mode(),
            ) {
                // A start deep inside a V (or an L, a V of 90°) can have no room for the
                // wall clearance at any draw: then the generator rightly gives up. Only
                // layouts where the widest draw leaves room are the property's.
                if let (TrapStart::Inside { fraction }, StaticKind::VTrap | StaticKind::LTrap) =
                    (start, kind)
                {
                    let d = depth + 1.0;
                    let half_mouth = if kind == StaticKind::LTrap { d } else { (mouth + 1.0) / 2.0 };
                    let room = (1.0 - fraction.0) * d * half_mouth / d.hypot(half_mouth);
                    let t = TrapGen::default();
                    // An L's arms are laid inward from its outer corner (their whole
                    // thickness inside); a V's straddle its arm lines.
                    let inset = if kind == StaticKind::LTrap { t.thickness } else { t.thickness / 2.0 };
                    prop_assume!(room - inset > t.wall_clearance + 0.2);
                }
                let g = ScenarioGenerator {
                    map_size: Vec2::new(60.0, 60.0),
                    targets: TargetGen { count: 1, ..Default::default() },
                    layout: Layout::Trap(TrapGen {
                        kinds: vec![kind],
                        depth: Span(depth, depth + 1.0),
                        mouth: Span(mouth, mouth + 1.0),
                        start,
                        ..Default::default()
                    }),
                    ..Default::default()
                };
                let s = g.generate(seed).unwrap();
                check_trap_scenario(&g, &s);
                prop_assert_eq!(&s, &g.generate(seed).unwrap());
            }
        }
    }
}
