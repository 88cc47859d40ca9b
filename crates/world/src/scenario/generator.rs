//! The generator's config as a config file writes it: the sampled ranges, the target,
//! mover, static-obstacle and layout settings, and the checks on their numbers. How a
//! scenario is drawn from them is in `placement` and `layouts`.

use super::structures::{DoorwayGen, RoomsGen};
use super::{Bounds, ScenarioError, check_positive, invalid};
use crate::shapes::ShapeSpec;
use glam::Vec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// An inclusive range `(low, high)` sampled uniformly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Span(pub f32, pub f32);

impl Span {
    pub(super) fn sample(&self, rng: &mut impl Rng) -> f32 {
        if self.1 > self.0 {
            rng.random_range(self.0..=self.1)
        } else {
            self.0
        }
    }

    pub(super) fn check(&self, field: &str, allow_zero: bool) -> Result<(), ScenarioError> {
        let ok_low = if allow_zero {
            self.0 >= 0.0
        } else {
            self.0 > 0.0
        };
        if !(self.0.is_finite() && self.1.is_finite() && ok_low && self.1 >= self.0) {
            return Err(invalid(
                field,
                format!(
                    "needs 0 {} low <= high, got ({}, {})",
                    if allow_zero { "<=" } else { "<" },
                    self.0,
                    self.1
                ),
            ));
        }
        Ok(())
    }
}

/// How the start heading is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Heading {
    /// Uniform in (−π, π].
    Random,
    Fixed(f32),
}

/// Target placement. Decision (the paper says only "randomly distributed"): uniform
/// in the map inset by `wall_margin`, each at `min_spacing..=max_spacing` from the
/// previous waypoint (the start for the first).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetGen {
    pub count: usize,
    pub wall_margin: f32,
    pub min_spacing: f32,
    pub max_spacing: f32,
}

impl Default for TargetGen {
    fn default() -> Self {
        Self {
            count: 2,
            wall_margin: 5.0,
            min_spacing: 10.0,
            max_spacing: 40.0,
        }
    }
}

/// Where movers are put.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Placement {
    /// Segment centre uniform over the map (inset by the radius).
    Uniform,
    /// Segment centre at a uniform point of the start → targets route, shifted
    /// sideways by up to `spread` metres: obstacles that block the way (E2d).
    NearRoute { spread: f32 },
}

/// Moving-obstacle generation (SPEC §5): discs with radius and speed drawn from
/// ranges, ping-pong along a segment of fixed length in a random direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MoverGen {
    pub count: usize,
    pub radius: Span,
    pub speed: Span,
    pub segment_length: f32,
    pub placement: Placement,
    /// Whether each mover's whole sweep keeps 0.1 m from the static obstacles placed
    /// before it (the fixed ones and the layout's), so that movers keep to a layout's
    /// rooms and corridors instead of passing through its walls. Off by default and
    /// then left out of the serialised form: the paper's movers ignore the obstacles.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub avoid_statics: bool,
}

impl Default for MoverGen {
    fn default() -> Self {
        Self {
            count: 5,
            radius: Span(1.5, 2.5),
            speed: Span(1.0, 1.0),
            segment_length: 6.0,
            placement: Placement::Uniform,
            avoid_statics: false,
        }
    }
}

/// Kinds of random static obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StaticKind {
    Disc,
    Box,
    UTrap,
    LTrap,
    VTrap,
    /// A convex polygon of 3–7 corners on an ellipse of diameter `size` (clutter). Not
    /// among the defaults, so generators written before it existed draw as they did.
    Polygon,
}

/// Random static obstacles: `count` shapes of the listed kinds, sized by `size`
/// (disc diameter, box length, trap width and depth). `Uniform` placement draws position
/// and orientation uniformly; `NearRoute` puts each shape's anchor (a trap's back wall,
/// apex or corner) near the start → targets route and turns its mouth toward the start
/// of that leg, so that a robot heading for the target drives into it — the case that
/// catches potential-field planners (E2b).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StaticGen {
    pub count: usize,
    pub kinds: Vec<StaticKind>,
    pub size: Span,
    pub thickness: f32,
    pub placement: Placement,
}

impl Default for StaticGen {
    fn default() -> Self {
        Self {
            count: 0,
            kinds: vec![
                StaticKind::Disc,
                StaticKind::Box,
                StaticKind::UTrap,
                StaticKind::LTrap,
                StaticKind::VTrap,
            ],
            size: Span(3.0, 6.0),
            thickness: 0.5,
            placement: Placement::Uniform,
        }
    }
}

/// Where the robot starts relative to a trap's mouth, on the trap's axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TrapStart {
    /// `gap` metres in front of the mouth: far (E2b, the trap seen from afar) or at the
    /// mouth (E2a) depending on the range.
    Outside { gap: Span },
    /// Inside, `fraction` of the depth from the mouth toward the back (0 at the mouth).
    Inside { fraction: Span },
}

/// Where the first target lies relative to the trap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TrapTarget {
    /// On the axis beyond the back wall (a V's apex, an L's corner), `distance` metres
    /// past the wall's outer face.
    Behind { distance: Span },
    /// Beside a side wall of a U, either side drawn: `along` is the fraction of the depth
    /// from the mouth, `distance` how far out from the wall's outer face.
    Beside { distance: Span, along: Span },
}

/// Traps across the route: one U, L or V whose axis lies on the line from the start to
/// the first target, its mouth toward the start and the target behind it, so that the
/// straight route runs into it. The axis direction is uniform; the start stays where
/// the generator puts it and the trap and the first target are placed around it.
/// `mouth` is the gap between a U's arms or a V's arm tips; an L's corner is a right
/// angle, so its mouth is twice its depth and `mouth` is not used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrapGen {
    pub kinds: Vec<StaticKind>,
    pub depth: Span,
    pub mouth: Span,
    pub thickness: f32,
    pub start: TrapStart,
    pub target: TrapTarget,
    /// Gap (m) kept between the trap and the start. The generator's `clearance` cannot
    /// apply to a start inside or at the mouth of a 4 m wide trap; this one must still
    /// be at least the robot's circumradius.
    pub wall_clearance: f32,
}

impl Default for TrapGen {
    fn default() -> Self {
        Self {
            kinds: vec![StaticKind::UTrap, StaticKind::LTrap, StaticKind::VTrap],
            depth: Span(4.0, 8.0),
            mouth: Span(4.0, 7.0),
            thickness: 0.5,
            start: TrapStart::Outside {
                gap: Span(5.0, 8.0),
            },
            target: TrapTarget::Behind {
                distance: Span(3.0, 5.0),
            },
            wall_clearance: 1.0,
        }
    }
}

/// Dead-end corridors: two parallel walls `length` long and `width` apart, closed at the
/// far end, placed like a U of [`TrapGen`] (its axis from the start, its open end toward
/// it), the first target beyond the closed end or beside a side wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CorridorGen {
    pub length: Span,
    pub width: Span,
    pub thickness: f32,
    pub start: TrapStart,
    pub target: TrapTarget,
    pub wall_clearance: f32,
}

impl Default for CorridorGen {
    fn default() -> Self {
        Self {
            length: Span(8.0, 15.0),
            width: Span(2.5, 4.0),
            thickness: 0.5,
            start: TrapStart::Outside {
                gap: Span(1.0, 4.0),
            },
            target: TrapTarget::Behind {
                distance: Span(3.0, 5.0),
            },
            wall_clearance: 0.8,
        }
    }
}

/// What the generator builds around the start before its random obstacles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Layout {
    /// Nothing: the targets are drawn by [`TargetGen`] alone (every generator written
    /// before layouts existed).
    #[default]
    Open,
    Trap(TrapGen),
    DeadEnd(CorridorGen),
    /// Walls across the map with one door each (issue 27).
    Doorway(DoorwayGen),
    /// Rooms joined by doors, the start and every target each in a room (issue 27).
    Rooms(RoomsGen),
}

impl Layout {
    pub fn is_open(&self) -> bool {
        matches!(self, Layout::Open)
    }

    /// The gap the layout keeps between its walls and the start, if it has walls.
    pub fn wall_clearance(&self) -> Option<f32> {
        match self {
            Layout::Open => None,
            Layout::Trap(t) => Some(t.wall_clearance),
            Layout::DeadEnd(c) => Some(c.wall_clearance),
            Layout::Doorway(d) => Some(d.wall_clearance),
            Layout::Rooms(r) => Some(r.wall_clearance),
        }
    }
}

/// A seeded scenario generator. Defaults: the paper's training scenario (50 × 50 m,
/// start at the centre, 2 targets, 5 movers of radius 1.5–2.5 m at 1.0 m/s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioGenerator {
    pub name: String,
    /// Map width and height (m), centred on the origin.
    pub map_size: Vec2,
    pub start: Vec2,
    pub heading: Heading,
    pub targets: TargetGen,
    pub movers: MoverGen,
    pub statics: StaticGen,
    /// A trap or dead-end corridor across the first leg, placed before the random
    /// obstacles. Left out of the serialised form when open, so that configs and
    /// checkpoints written before it existed read and write as they did.
    #[serde(skip_serializing_if = "Layout::is_open")]
    pub layout: Layout,
    /// Obstacles placed in every generated scenario, before the random ones.
    pub fixed_obstacles: Vec<ShapeSpec>,
    /// Gap (m) kept at t = 0 between every obstacle and the start and every target.
    pub clearance: f32,
    /// Tries per placed item before the generator gives up with an error.
    pub max_tries: u32,
}

impl Default for ScenarioGenerator {
    fn default() -> Self {
        Self {
            name: "generated".into(),
            map_size: Vec2::new(50.0, 50.0),
            start: Vec2::ZERO,
            heading: Heading::Random,
            targets: TargetGen::default(),
            movers: MoverGen::default(),
            statics: StaticGen::default(),
            layout: Layout::Open,
            fixed_obstacles: vec![],
            clearance: 3.0,
            max_tries: 1000,
        }
    }
}

impl ScenarioGenerator {
    /// Checks the generator's own parameters.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_positive("map_size.x", self.map_size.x)?;
        check_positive("map_size.y", self.map_size.y)?;
        if !Bounds::centred(self.map_size.x, self.map_size.y).contains(self.start, 0.0) {
            return Err(invalid("start", "lies outside the map"));
        }
        if self.targets.count == 0 {
            return Err(invalid("targets.count", "at least one target is needed"));
        }
        if !(self.targets.wall_margin.is_finite() && self.targets.wall_margin >= 0.0) {
            return Err(invalid(
                "targets.wall_margin",
                "must be finite and not negative",
            ));
        }
        if !(self.targets.min_spacing >= 0.0
            && self.targets.max_spacing >= self.targets.min_spacing)
        {
            return Err(invalid(
                "targets.min_spacing",
                "needs 0 <= min_spacing <= max_spacing",
            ));
        }
        self.movers.radius.check("movers.radius", false)?;
        self.movers.speed.check("movers.speed", true)?;
        if !(self.movers.segment_length.is_finite() && self.movers.segment_length >= 0.0) {
            return Err(invalid(
                "movers.segment_length",
                "must be finite and not negative",
            ));
        }
        if let Placement::NearRoute { spread } = self.statics.placement
            && !(spread.is_finite() && spread >= 0.0)
        {
            return Err(invalid(
                "statics.placement.spread",
                "must be finite and not negative",
            ));
        }
        if let Placement::NearRoute { spread } = self.movers.placement
            && !(spread.is_finite() && spread >= 0.0)
        {
            return Err(invalid(
                "movers.placement.spread",
                "must be finite and not negative",
            ));
        }
        if self.statics.count > 0 && self.statics.kinds.is_empty() {
            return Err(invalid("statics.kinds", "list at least one kind"));
        }
        self.statics.size.check("statics.size", false)?;
        check_positive("statics.thickness", self.statics.thickness)?;
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return Err(invalid("clearance", "must be finite and not negative"));
        }
        if self.max_tries == 0 || self.max_tries > 1_000_000 {
            return Err(invalid(
                "max_tries",
                format!("must lie in 1..=1000000, got {}", self.max_tries),
            ));
        }
        for (field, n) in [
            ("targets.count", self.targets.count),
            ("movers.count", self.movers.count),
            ("statics.count", self.statics.count),
        ] {
            if n > 10_000 {
                return Err(invalid(field, format!("must be at most 10000, got {n}")));
            }
        }
        for (i, s) in self.fixed_obstacles.iter().enumerate() {
            s.parts()
                .map_err(|e| invalid(format!("fixed_obstacles[{i}]"), e.to_string()))?;
        }
        match &self.layout {
            Layout::Doorway(d) => d.validate()?,
            Layout::Rooms(r) => r.validate()?,
            other => {
                if let Some(g) = other.geometry() {
                    g.validate()?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_generator_values_name_the_field() {
        let g = ScenarioGenerator {
            movers: MoverGen {
                radius: Span(-1.0, 2.0),
                ..Default::default()
            },
            ..Default::default()
        };
        match g.generate(0) {
            Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "movers.radius"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_open_layout_is_left_out_of_the_serialised_generator() {
        // Configs and checkpoints embed generators; an open one must read and write as it
        // did before layouts existed.
        let text = ron::to_string(&ScenarioGenerator::default()).unwrap();
        assert!(!text.contains("layout"), "{text}");
    }
}
