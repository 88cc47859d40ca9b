//! Scenarios as data: a fixed layout, or a generator config plus a seed (SPEC §5).

use crate::mover::MoverSpec;
use crate::shapes::ShapeSpec;
use crate::world::{ObstacleId, World};
use glam::Vec2;
use omninav_kinematics::{Footprint, Pose};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f32::consts::{PI, TAU};
use thiserror::Error;

/// An axis-aligned map; its edges are walls.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: Vec2,
    pub max: Vec2,
}

impl Bounds {
    /// A `width × height` map centred on the origin.
    pub fn centred(width: f32, height: f32) -> Self {
        let h = Vec2::new(width, height) / 2.0;
        Self { min: -h, max: h }
    }

    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    pub fn diagonal(&self) -> f32 {
        self.size().length()
    }

    /// Whether `p` lies at least `margin` inside every wall.
    pub fn contains(&self, p: Vec2, margin: f32) -> bool {
        p.x >= self.min.x + margin
            && p.x <= self.max.x - margin
            && p.y >= self.min.y + margin
            && p.y <= self.max.y - margin
    }
}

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

/// Why a scenario or a generator config is unusable.
#[derive(Debug, Error, PartialEq)]
pub enum ScenarioError {
    #[error("{field}: {rule}")]
    Invalid { field: String, rule: String },
    #[error(
        "could not place {what} after {tries} tries; loosen the generator's clearances or lower its counts"
    )]
    Placement { what: String, tries: u32 },
}

fn invalid(field: impl Into<String>, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        rule: rule.into(),
    }
}

fn check_positive(field: &str, v: f32) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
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
                    "the robot's footprint ({} x {} m at heading {} rad) touches {}{};                      move the start or the obstacle",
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
                        "the robot cannot reach it: no pose of its footprint ({} x {} m) with                          the centre within the target radius ({reach} m) is clear of {}",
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

/// An inclusive range `(low, high)` sampled uniformly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Span(pub f32, pub f32);

impl Span {
    fn sample(&self, rng: &mut impl Rng) -> f32 {
        if self.1 > self.0 {
            rng.random_range(self.0..=self.1)
        } else {
            self.0
        }
    }

    fn check(&self, field: &str, allow_zero: bool) -> Result<(), ScenarioError> {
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
}

impl Default for MoverGen {
    fn default() -> Self {
        Self {
            count: 5,
            radius: Span(1.5, 2.5),
            speed: Span(1.0, 1.0),
            segment_length: 6.0,
            placement: Placement::Uniform,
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
}

impl Layout {
    pub fn is_open(&self) -> bool {
        matches!(self, Layout::Open)
    }
}

/// A trap or a corridor in common terms, with the field names errors use.
struct TrapGeometry<'a> {
    kinds: &'a [StaticKind],
    depth: Span,
    mouth: Span,
    thickness: f32,
    start: TrapStart,
    target: TrapTarget,
    wall_clearance: f32,
    depth_field: &'static str,
    mouth_field: &'static str,
}

impl Layout {
    fn geometry(&self) -> Option<TrapGeometry<'_>> {
        match self {
            Layout::Open => None,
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
    fn validate(&self) -> Result<(), ScenarioError> {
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
fn distance_to_parts(parts: &[crate::shapes::Part], q: Vec2) -> f32 {
    parts
        .iter()
        .map(|p| match p {
            crate::shapes::Part::Convex(c) if c.contains(q) => -1.0,
            other => other.distance_to_point(q),
        })
        .fold(f32::INFINITY, f32::min)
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
        if let Some(g) = self.layout.geometry() {
            g.validate()?;
        }
        Ok(())
    }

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
        if let Some(g) = self.layout.geometry()
            && g.wall_clearance < r
        {
            return Err(invalid(
                "layout.wall_clearance",
                format!(
                    "must be at least the robot's circumradius ({r:.3} m) so that the robot \
                     starts clear of the trap at any heading, got {}",
                    g.wall_clearance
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
        let targets = match self.layout.geometry() {
            None => self.place_targets(&mut rng, &bounds, None, &[])?,
            Some(g) => {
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
        let mut moving_obstacles = Vec::with_capacity(self.movers.count);
        for k in 0..self.movers.count {
            moving_obstacles.push(self.place_mover(&mut rng, &bounds, &keep_clear, k)?);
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
        let fixed: Vec<crate::shapes::Part> = self
            .fixed_obstacles
            .iter()
            .map(|s| s.parts())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| invalid("fixed_obstacles", e.to_string()))?
            .into_iter()
            .flatten()
            .collect();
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

    /// The trap across the first leg and the first target: redrawn until the trap lies
    /// in the map, keeps `wall_clearance` from the start and `clearance` from the
    /// target, the target lies `wall_margin` inside the walls and clear of the fixed
    /// obstacles, and the straight segment start → target runs into the trap.
    fn place_trap(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        g: &TrapGeometry,
    ) -> Result<(ShapeSpec, Vec2), ScenarioError> {
        let fixed: Vec<crate::shapes::Part> = self
            .fixed_obstacles
            .iter()
            .map(|s| s.parts())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| invalid("fixed_obstacles", e.to_string()))?
            .into_iter()
            .flatten()
            .collect();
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
            if distance_to_parts(&parts, s) >= g.wall_clearance
                && distance_to_parts(&parts, target) >= self.clearance
                && distance_to_parts(&fixed, target) >= self.clearance
                && segment_hits(&parts, s, target)
            {
                return Ok((shape, target));
            }
        }
        Err(ScenarioError::Placement {
            what: "the trap across the route and the first target".into(),
            tries: self.max_tries,
        })
    }

    fn place_mover(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        keep_clear: &[Vec2],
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

    #[test]
    fn an_open_layout_is_left_out_of_the_serialised_generator() {
        // Configs and checkpoints embed generators; an open one must read and write as it
        // did before layouts existed.
        let text = ron::to_string(&ScenarioGenerator::default()).unwrap();
        assert!(!text.contains("layout"), "{text}");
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
                    prop_assume!(room - t.thickness / 2.0 > t.wall_clearance + 0.2);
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
