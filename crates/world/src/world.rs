//! The world at one instant: map walls, static parts, movers; LiDAR and footprint
//! queries against it.

use crate::error::WorldError;
use crate::lidar::{Lidar, LidarScan, beam_window, ray_to_disc, ray_to_walls};
use crate::mover::MoverSpec;
use crate::scenario::{Bounds, Scenario};
use crate::shapes::{ConvexPart, Part};
use glam::Vec2;
use omninav_kinematics::{Footprint, Pose, wrap_angle};
use parry2d::math::Pose as PPose;
use parry2d::query;
use parry2d::shape::Cuboid;

/// Which obstacle a query result refers to. Static indices count the scenario's
/// `static_obstacles`, mover indices its `moving_obstacles`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObstacleId {
    Wall,
    Static(usize),
    Mover(usize),
}

/// The closest obstacle to the footprint and the clearance to it (m). Clearance is
/// the signed gap between footprint and obstacle boundary: 0 or less means contact, and
/// below 0 it is minus the penetration depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub obstacle: ObstacleId,
    pub clearance: f32,
}

/// [`World::nearest_by_kind`]: the closest fixed obstacle (walls included) and the
/// closest mover (clearance +∞ without movers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ByKind {
    pub fixed: Nearest,
    pub movers: Nearest,
}

impl ByKind {
    /// The closer of the two.
    pub fn nearest(&self) -> Nearest {
        if self.movers.clearance < self.fixed.clearance {
            self.movers
        } else {
            self.fixed
        }
    }
}

/// A moving obstacle's state at the world's current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoverState {
    pub position: Vec2,
    pub velocity: Vec2,
    pub radius: f32,
}

#[derive(Clone, Debug)]
struct StaticDisc {
    center: Vec2,
    radius: f32,
    owner: usize,
}

#[derive(Clone, Debug)]
struct StaticConvex {
    part: ConvexPart,
    owner: usize,
}

/// Obstacles and walls at the current time. Built from a [`Scenario`]; time advances
/// with [`World::set_time`]. Knows nothing of rewards or of the robot's goals.
#[derive(Clone, Debug)]
pub struct World {
    bounds: Bounds,
    discs: Vec<StaticDisc>,
    convex: Vec<StaticConvex>,
    static_count: usize,
    mover_specs: Vec<MoverSpec>,
    movers: Vec<MoverState>,
    time: f64,
}

impl World {
    /// Builds the world of `scenario` at time 0.
    pub fn new(scenario: &Scenario) -> Result<Self, WorldError> {
        let mut discs = Vec::new();
        let mut convex = Vec::new();
        for (owner, spec) in scenario.static_obstacles.iter().enumerate() {
            for part in spec.parts()? {
                match part {
                    Part::Disc { center, radius } => discs.push(StaticDisc {
                        center,
                        radius,
                        owner,
                    }),
                    Part::Convex(part) => convex.push(StaticConvex { part, owner }),
                }
            }
        }
        let mut world = Self {
            bounds: scenario.bounds,
            discs,
            convex,
            static_count: scenario.static_obstacles.len(),
            mover_specs: scenario.moving_obstacles.clone(),
            movers: Vec::new(),
            time: 0.0,
        };
        world.set_time(0.0);
        Ok(world)
    }

    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Moves every mover to its position at time `t` (seconds since the episode start).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
        self.movers.clear();
        self.movers.extend(self.mover_specs.iter().map(|m| {
            let (position, velocity) = m.state_at(t);
            MoverState {
                position,
                velocity,
                radius: m.radius,
            }
        }));
    }

    /// Movers at the current time, in scenario order.
    pub fn movers(&self) -> &[MoverState] {
        &self.movers
    }

    /// Casts every beam of `lidar` from the robot centre at `pose` and fills `scan`
    /// (ranges and sector minima).
    ///
    /// Speed matters here: walls are an analytic slab exit per beam; each disc and
    /// each convex part is tested only on the beams inside the angular window its
    /// bounding circle subtends, so a step costs O(beams + covered beams).
    pub fn scan(&self, lidar: &Lidar, pose: &Pose, scan: &mut LidarScan) {
        let range = lidar.config().range;
        let n = lidar.config().beams;
        let p = pose.position();
        let rot = Vec2::from_angle(pose.theta);
        scan.ranges.resize(n, range);
        for (r, d) in scan.ranges.iter_mut().zip(lidar.body_directions()) {
            let d = rot.rotate(*d);
            *r = ray_to_walls(p, d, self.bounds.min, self.bounds.max).min(range);
        }
        let discs = self
            .discs
            .iter()
            .map(|d| (d.center, d.radius))
            .chain(self.movers.iter().map(|m| (m.position, m.radius)));
        for (c, radius) in discs {
            let oc = c - p;
            let dist2 = oc.length_squared();
            let r2 = radius * radius;
            let c2 = dist2 - r2;
            if c2 <= 0.0 {
                scan.ranges.fill(0.0);
                break;
            }
            let dist = dist2.sqrt();
            if dist - radius >= range {
                continue;
            }
            let rel = wrap_angle(oc.y.atan2(oc.x) - pose.theta);
            let half = (radius / dist).asin();
            for_each_beam(lidar, rel, half, |i| {
                let d = rot.rotate(lidar.body_directions()[i]);
                if let Some(t) = ray_to_disc(oc, r2, c2, d) {
                    let r = &mut scan.ranges[i];
                    if t < *r {
                        *r = t;
                    }
                }
            });
        }
        for c in &self.convex {
            let part = &c.part;
            let oc = part.center - p;
            if oc.length() - part.bound_radius >= range {
                continue;
            }
            if part.contains(p) {
                scan.ranges.fill(0.0);
                break;
            }
            // Seen from outside, a convex polygon spans less than π: its window runs
            // between the extreme vertex bearings, far tighter than the bounding
            // circle for the long thin walls traps are made of.
            let base = oc.y.atan2(oc.x);
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for v in part.vertices() {
                let w = *v - p;
                let a = wrap_angle(w.y.atan2(w.x) - base);
                lo = lo.min(a);
                hi = hi.max(a);
            }
            let rel = wrap_angle(base - pose.theta + (lo + hi) / 2.0);
            for_each_beam(lidar, rel, (hi - lo) / 2.0, |i| {
                let d = rot.rotate(lidar.body_directions()[i]);
                let r = &mut scan.ranges[i];
                if let Some(t) = part.cast_ray(p, d, *r)
                    && t < *r
                {
                    *r = t;
                }
            });
        }
        lidar.compress(scan);
    }

    /// Clearance from the footprint at `pose` to one obstacle (m; ≤ 0 in contact).
    /// Static obstacles made of several parts report their closest part.
    pub fn clearance_to(&self, footprint: &Footprint, pose: &Pose, id: ObstacleId) -> f32 {
        match id {
            ObstacleId::Wall => wall_clearance(footprint, pose, &self.bounds),
            ObstacleId::Mover(i) => {
                let m = &self.movers[i];
                disc_clearance(footprint, pose, m.position, m.radius)
            }
            ObstacleId::Static(k) => {
                let discs = self
                    .discs
                    .iter()
                    .filter(|d| d.owner == k)
                    .map(|d| disc_clearance(footprint, pose, d.center, d.radius));
                let convex = self
                    .convex
                    .iter()
                    .filter(|c| c.owner == k)
                    .map(|c| convex_clearance(footprint, pose, &c.part));
                discs.chain(convex).fold(f32::INFINITY, f32::min)
            }
        }
    }

    /// Every obstacle: the wall, each static obstacle, each mover.
    pub fn obstacle_ids(&self) -> impl Iterator<Item = ObstacleId> + '_ {
        std::iter::once(ObstacleId::Wall)
            .chain((0..self.static_count).map(ObstacleId::Static))
            .chain((0..self.movers.len()).map(ObstacleId::Mover))
    }

    /// Clearance from the footprint at `pose` to every obstacle, in
    /// [`World::obstacle_ids`] order.
    pub fn clearances(&self, footprint: &Footprint, pose: &Pose) -> Vec<(ObstacleId, f32)> {
        self.obstacle_ids()
            .map(|id| (id, self.clearance_to(footprint, pose, id)))
            .collect()
    }

    /// The closest obstacle of all (walls, static parts, movers) and its clearance.
    pub fn nearest(&self, footprint: &Footprint, pose: &Pose) -> Nearest {
        self.nearest_by_kind(footprint, pose).nearest()
    }

    /// The closest fixed obstacle (walls and static parts) and the closest mover, apart:
    /// contact with a mover that drove into the robot must not let the robot move deeper
    /// into a wall, and the other way round.
    pub fn nearest_by_kind(&self, footprint: &Footprint, pose: &Pose) -> ByKind {
        let mut movers = Nearest {
            obstacle: ObstacleId::Wall,
            clearance: f32::INFINITY,
        };
        for (i, m) in self.movers.iter().enumerate() {
            let c = disc_clearance(footprint, pose, m.position, m.radius);
            consider(&mut movers, ObstacleId::Mover(i), c);
        }
        ByKind {
            fixed: self.nearest_fixed(footprint, pose),
            movers,
        }
    }

    /// The closest fixed obstacle: the walls and the static parts, which never move.
    pub fn nearest_fixed(&self, footprint: &Footprint, pose: &Pose) -> Nearest {
        let mut best = Nearest {
            obstacle: ObstacleId::Wall,
            clearance: wall_clearance(footprint, pose, &self.bounds),
        };
        for d in &self.discs {
            let c = disc_clearance(footprint, pose, d.center, d.radius);
            consider(&mut best, ObstacleId::Static(d.owner), c);
        }
        let p = pose.position();
        let reach = footprint.circumradius();
        for c in &self.convex {
            // The GJK query is the expensive one: skip parts whose bounding circle
            // cannot beat the best clearance so far.
            let lower = (c.part.center - p).length() - c.part.bound_radius - reach;
            if lower < best.clearance {
                let d = convex_clearance(footprint, pose, &c.part);
                consider(&mut best, ObstacleId::Static(c.owner), d);
            }
        }
        best
    }

    /// Whether the footprint, carried along the straight segment from `from` to `to`
    /// (position and heading interpolated linearly, the heading the short way round),
    /// stays clear of every fixed obstacle, the end pose included. A step checked only at
    /// its ends could cut a corner or, fast enough, cross a thin wall.
    ///
    /// Conservative advancement, exact up to [`SWEEP_MARGIN`]: no point of the footprint
    /// moves farther than `|Δp| + R·|Δθ|` over the whole segment (R the circumradius),
    /// and a clearance cannot shrink faster than its points move, so from a pose with
    /// clearance `c` the next `c / (|Δp| + R·|Δθ|)` of the segment is clear. A segment that
    /// comes within the margin of an obstacle, or needs more than [`SWEEP_MAX_STEPS`]
    /// advances, counts as blocked. `from_clearance` is the clearance at `from` as
    /// [`World::nearest_fixed`] gives it, which a caller deciding whether to sweep at all
    /// already has.
    pub fn fixed_path_clear(
        &self,
        footprint: &Footprint,
        from: &Pose,
        from_clearance: f32,
        to: &Pose,
    ) -> bool {
        let dp = to.position() - from.position();
        let dth = wrap_angle(to.theta - from.theta);
        let reach = dp.length() + footprint.circumradius() * dth.abs();
        let at = |s: f32| Pose::new(from.x + dp.x * s, from.y + dp.y * s, from.theta + dth * s);
        let mut s = 0.0f32;
        let mut c = from_clearance;
        for step in 0..SWEEP_MAX_STEPS {
            if step > 0 {
                c = self.nearest_fixed(footprint, &at(s)).clearance;
            }
            if c <= SWEEP_MARGIN {
                return false;
            }
            if s >= 1.0 || reach <= 0.0 {
                return true;
            }
            s = (s + (c - SWEEP_MARGIN * 0.5) / reach).min(1.0);
        }
        false
    }

    /// Whether the footprint at `pose` touches any obstacle or the map wall.
    pub fn collides(&self, footprint: &Footprint, pose: &Pose) -> bool {
        self.nearest(footprint, pose).clearance <= 0.0
    }
}

/// Keeps the closer of `best` and (`obstacle`, `clearance`).
fn consider(best: &mut Nearest, obstacle: ObstacleId, clearance: f32) {
    if clearance < best.clearance {
        *best = Nearest {
            obstacle,
            clearance,
        };
    }
}

/// The gap (m) under which [`World::fixed_path_clear`] calls a swept footprint blocked.
pub const SWEEP_MARGIN: f32 = 1e-4;
/// The advances [`World::fixed_path_clear`] takes at most before it calls a sweep blocked
/// (a sweep grazing an obstacle at just above the margin).
pub const SWEEP_MAX_STEPS: usize = 64;

/// Visits beam indices in the window, wrapping around N.
#[inline]
fn for_each_beam(lidar: &Lidar, rel: f32, half: f32, mut f: impl FnMut(usize)) {
    let n = lidar.config().beams as i64;
    match beam_window(lidar, rel, half) {
        None => (0..n as usize).for_each(f),
        Some((lo, hi)) => {
            let hi = hi.min(lo + n - 1);
            // The window lies within one turn of [0, N), so one add or subtract wraps
            // it (an integer remainder per beam costs more than the beam test).
            for k in lo..=hi {
                let i = if k < 0 {
                    k + n
                } else if k >= n {
                    k - n
                } else {
                    k
                };
                f(i as usize);
            }
        }
    }
}

/// Signed distance from a point (in the footprint's frame) to the footprint rectangle.
#[inline]
fn rect_signed_distance(half: Vec2, local: Vec2) -> f32 {
    let q = local.abs() - half;
    q.max(Vec2::ZERO).length() + q.x.max(q.y).min(0.0)
}

/// Clearance from the footprint to a disc: exact, and negative when they overlap.
pub fn disc_clearance(footprint: &Footprint, pose: &Pose, center: Vec2, radius: f32) -> f32 {
    rect_signed_distance(footprint.half_extents(), pose.to_body(center)) - radius
}

/// Clearance from the footprint to the map walls: the closest corner decides, since
/// the footprint is convex and each wall a half-plane. Negative once a corner is out.
pub fn wall_clearance(footprint: &Footprint, pose: &Pose, bounds: &Bounds) -> f32 {
    footprint
        .corners(pose)
        .iter()
        .map(|c| {
            (c.x - bounds.min.x)
                .min(bounds.max.x - c.x)
                .min(c.y - bounds.min.y)
                .min(bounds.max.y - c.y)
        })
        .fold(f32::INFINITY, f32::min)
}

/// Signed, as for discs and walls: the distance when apart, minus the penetration depth
/// when overlapping (parry's distance query stops at 0, its contact query goes below).
fn convex_clearance(footprint: &Footprint, pose: &Pose, part: &ConvexPart) -> f32 {
    let cuboid = Cuboid::new(footprint.half_extents());
    let fp_pose = PPose::new(pose.position(), pose.theta);
    let d = query::distance(&fp_pose, &cuboid, &PPose::identity(), &part.polygon)
        .map(|d| d.distance)
        .unwrap_or(0.0);
    if d > 0.0 {
        return d;
    }
    query::contact(&fp_pose, &cuboid, &PPose::identity(), &part.polygon, 0.0)
        .ok()
        .flatten()
        .map_or(0.0, |c| c.dist.min(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lidar::LidarConfig;
    use crate::shapes::ShapeSpec;

    fn empty(half: f32) -> Scenario {
        Scenario {
            name: "test".into(),
            bounds: Bounds {
                min: Vec2::splat(-half),
                max: Vec2::splat(half),
            },
            start: Pose::default(),
            targets: vec![Vec2::new(1.0, 0.0)],
            static_obstacles: vec![],
            moving_obstacles: vec![],
        }
    }

    #[test]
    fn wall_clearance_by_hand() {
        let f = Footprint::default();
        let b = empty(5.0).bounds;
        // Facing +x at x = 4: the front corners sit at 4.383, 0.617 from the wall.
        assert!((wall_clearance(&f, &Pose::new(4.0, 0.0, 0.0), &b) - 0.617).abs() < 1e-5);
        // Turned 90°: the half width 0.316 faces the wall.
        let c = wall_clearance(&f, &Pose::new(4.0, 0.0, std::f32::consts::FRAC_PI_2), &b);
        assert!((c - (1.0 - 0.316)).abs() < 1e-5);
        assert!(wall_clearance(&f, &Pose::new(4.8, 0.0, 0.0), &b) < 0.0);
    }

    #[test]
    fn disc_clearance_by_hand() {
        let f = Footprint::default();
        let pose = Pose::new(0.0, 0.0, 0.0);
        // Straight ahead: 2.0 − 0.383 − 0.5.
        let c = disc_clearance(&f, &pose, Vec2::new(2.0, 0.0), 0.5);
        assert!((c - 1.117).abs() < 1e-5);
        // Off the front-left corner (0.383, 0.316) by (3, 4): 5 − 1.
        let c = disc_clearance(&f, &pose, Vec2::new(3.383, 4.316), 1.0);
        assert!((c - 4.0).abs() < 1e-4);
        // Centre inside the footprint: penetration depth reported negative.
        assert!(disc_clearance(&f, &pose, Vec2::new(0.1, 0.0), 0.2) < 0.0);
    }

    #[test]
    fn box_clearance_by_hand_and_nearest_picks_it() {
        let f = Footprint::default();
        let mut s = empty(25.0);
        s.static_obstacles.push(ShapeSpec::Box {
            center: Vec2::new(3.0, 0.0),
            half_extents: Vec2::new(0.5, 2.0),
            angle: 0.0,
        });
        s.static_obstacles.push(ShapeSpec::Disc {
            center: Vec2::new(-10.0, 0.0),
            radius: 1.0,
        });
        let w = World::new(&s).unwrap();
        let pose = Pose::default();
        let c = w.clearance_to(&f, &pose, ObstacleId::Static(0));
        assert!((c - (2.5 - 0.383)).abs() < 1e-4, "{c}");
        let n = w.nearest(&f, &pose);
        assert_eq!(n.obstacle, ObstacleId::Static(0));
        let all = w.clearances(&f, &pose);
        assert_eq!(all.len(), 3);
        let min = all.iter().map(|c| c.1).fold(f32::INFINITY, f32::min);
        assert_eq!(min, n.clearance);
        assert!((all[2].1 - (10.0 - 1.0 - 0.383)).abs() < 1e-4);
        assert!(!w.collides(&f, &pose));
        assert!(w.collides(&f, &Pose::new(2.2, 0.0, 0.0)));
        // Overlapping, the clearance is minus the penetration depth: the front face at
        // x + 0.383 is inside the box's face at 2.5 by 0.1.
        let deep = w.nearest(&f, &Pose::new(2.217, 0.0, 0.0));
        assert!((deep.clearance + 0.1).abs() < 1e-3, "{}", deep.clearance);
        let deeper = w.nearest(&f, &Pose::new(2.317, 0.0, 0.0));
        assert!(deeper.clearance < deep.clearance);
    }

    #[test]
    fn by_kind_keeps_movers_and_fixed_obstacles_apart() {
        let f = Footprint::default();
        let mut s = empty(25.0);
        s.static_obstacles.push(ShapeSpec::Box {
            center: Vec2::new(3.0, 0.0),
            half_extents: Vec2::new(0.5, 2.0),
            angle: 0.0,
        });
        let w0 = World::new(&s).unwrap();
        assert_eq!(
            w0.nearest_by_kind(&f, &Pose::default()).movers.clearance,
            f32::INFINITY
        );
        s.moving_obstacles.push(MoverSpec {
            start: Vec2::new(-1.5, 0.0),
            end: Vec2::new(-1.5, 1.0),
            radius: 1.0,
            speed: 0.0,
            phase: 0.0,
        });
        let w = World::new(&s).unwrap();
        let k = w.nearest_by_kind(&f, &Pose::default());
        assert_eq!(k.movers.obstacle, ObstacleId::Mover(0));
        assert!((k.movers.clearance - (1.5 - 0.383 - 1.0)).abs() < 1e-4);
        assert_eq!(k.fixed.obstacle, ObstacleId::Static(0));
        assert_eq!(w.nearest(&f, &Pose::default()), k.movers);
    }

    #[test]
    fn scan_sees_a_disc_ahead_and_walls_elsewhere() {
        let mut s = empty(10.0);
        s.static_obstacles.push(ShapeSpec::Disc {
            center: Vec2::new(5.0, 0.0),
            radius: 1.0,
        });
        let w = World::new(&s).unwrap();
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let mut scan = lidar.new_scan();
        w.scan(&lidar, &Pose::default(), &mut scan);
        assert!((scan.ranges[180] - 4.0).abs() < 1e-5); // straight ahead
        assert!((scan.ranges[0] - 10.0).abs() < 1e-5); // straight behind: the wall
        assert!((scan.ranges[90] - 10.0).abs() < 1e-4); // right (−90°)
        assert!((scan.sectors[18] - 4.0).abs() < 1e-5);
        // Turned around, the disc is behind.
        w.scan(
            &lidar,
            &Pose::new(0.0, 0.0, std::f32::consts::PI),
            &mut scan,
        );
        assert!((scan.ranges[0] - 4.0).abs() < 1e-4);
    }

    #[test]
    fn movers_follow_time() {
        let mut s = empty(20.0);
        s.moving_obstacles.push(MoverSpec {
            start: Vec2::new(5.0, -3.0),
            end: Vec2::new(5.0, 3.0),
            radius: 1.0,
            speed: 1.0,
            phase: 0.0,
        });
        let mut w = World::new(&s).unwrap();
        w.set_time(3.0);
        assert!((w.movers()[0].position - Vec2::new(5.0, 0.0)).length() < 1e-5);
        let f = Footprint::default();
        let c = w.clearance_to(&f, &Pose::default(), ObstacleId::Mover(0));
        assert!((c - (5.0 - 0.383 - 1.0)).abs() < 1e-5);
    }
}
