//! Structured layouts (issue 27): walls across the map with one door each, and a block of
//! rooms joined by doors. Unlike a trap, neither can be driven round: the only way to the
//! target is through the doors, which is what separates a planner that knows the map's
//! topology from one that reacts to the scan.

use super::layouts::{distance_to_parts, parts_of};
use super::{Bounds, ScenarioError, ScenarioGenerator, Span, check_positive, invalid};
use crate::shapes::{Part, ShapeSpec};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Walls across the first leg, each from one map wall to the opposite one with a single
/// door in it, so that the straight route runs into a wall and the way on is through its
/// door. The walls are perpendicular to an axis drawn uniformly from the start; each door
/// is shifted sideways from the axis by `offset` (either side drawn for each wall).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoorwayGen {
    /// Walls across the route, 1 to 4.
    pub walls: usize,
    /// Start → first wall (m), along the axis.
    pub gap: Span,
    /// From one wall to the next (m).
    pub spacing: Span,
    /// Door width (m): the clear gap in the wall.
    pub door: Span,
    /// The door's centre from the axis (m), sideways.
    pub offset: Span,
    pub thickness: f32,
    /// Last wall → the first target (m), along the axis.
    pub distance: Span,
    /// Gap kept between the walls and the start.
    pub wall_clearance: f32,
}

impl Default for DoorwayGen {
    fn default() -> Self {
        Self {
            walls: 1,
            gap: Span(3.0, 8.0),
            spacing: Span(6.0, 10.0),
            door: Span(1.4, 2.5),
            offset: Span(2.0, 8.0),
            thickness: 0.3,
            distance: Span(3.0, 8.0),
            wall_clearance: 1.0,
        }
    }
}

/// A block of `rows × cols` rooms, each wall between two neighbours with a door or
/// none: the doors of a random spanning tree of the rooms (so every room is reachable),
/// and each other inner wall with probability `extra_doors` (0: one way between any two
/// rooms). The outer walls have no door. The block is turned by a uniform angle and laid
/// so that the start lies inside one of its rooms; every target lies in another room,
/// at least `rooms_apart` doors from the room of the waypoint before it (the generator's
/// `targets.count` is used, its spacings are not).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoomsGen {
    pub rows: usize,
    pub cols: usize,
    /// Width of each column and height of each row (m), drawn for each.
    pub room: Span,
    pub door: Span,
    pub thickness: f32,
    pub extra_doors: f32,
    /// Doors between a target's room and the room of the waypoint before it, at least.
    pub rooms_apart: usize,
    /// Gap kept between the walls and the start and every target.
    pub wall_clearance: f32,
}

impl Default for RoomsGen {
    fn default() -> Self {
        Self {
            rows: 2,
            cols: 3,
            room: Span(6.0, 9.0),
            door: Span(1.4, 2.2),
            thickness: 0.3,
            extra_doors: 0.3,
            rooms_apart: 2,
            wall_clearance: 1.0,
        }
    }
}

fn check_door(door: Span, thickness: f32) -> Result<(), ScenarioError> {
    door.check("layout.door", false)?;
    check_positive("layout.thickness", thickness)?;
    Ok(())
}

fn check_clearance(c: f32) -> Result<(), ScenarioError> {
    if c.is_finite() && c >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            "layout.wall_clearance",
            "must be finite and not negative",
        ))
    }
}

impl DoorwayGen {
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        if !(1..=4).contains(&self.walls) {
            return Err(invalid(
                "layout.walls",
                format!("must lie in 1..=4, got {}", self.walls),
            ));
        }
        self.gap.check("layout.gap", false)?;
        self.spacing.check("layout.spacing", false)?;
        self.offset.check("layout.offset", true)?;
        self.distance.check("layout.distance", false)?;
        check_door(self.door, self.thickness)?;
        check_clearance(self.wall_clearance)
    }
}

impl RoomsGen {
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        if self.rows == 0 || self.cols == 0 || self.rows * self.cols < 2 || self.rows > 10 {
            return Err(invalid(
                "layout.rows",
                format!(
                    "rows × cols must be at least 2 rooms, rows at most 10, got {} × {}",
                    self.rows, self.cols
                ),
            ));
        }
        if self.cols > 10 {
            return Err(invalid("layout.cols", "must be at most 10"));
        }
        self.room.check("layout.room", false)?;
        check_door(self.door, self.thickness)?;
        if !(0.0..=1.0).contains(&self.extra_doors) {
            return Err(invalid("layout.extra_doors", "is a probability in 0..=1"));
        }
        let diameter = self.rows + self.cols - 2;
        if self.rooms_apart > diameter {
            return Err(invalid(
                "layout.rooms_apart",
                format!(
                    "no two rooms of a {} × {} block are more than {diameter} doors apart, got {}",
                    self.rows, self.cols, self.rooms_apart
                ),
            ));
        }
        // A door needs its wall to be longer than itself, and a room must leave room for
        // the start away from its walls.
        let need = self.door.1 + 2.0 * self.thickness + 0.4;
        if self.room.0 < need || self.room.0 < 2.0 * self.wall_clearance + self.thickness + 0.2 {
            return Err(invalid(
                "layout.room",
                format!(
                    "a room of {} m leaves no room for a {} m door or the wall clearance",
                    self.room.0, self.door.1
                ),
            ));
        }
        check_clearance(self.wall_clearance)
    }
}

/// A wall from `a` to `b` (its centre line), `t` thick.
fn wall(a: Vec2, b: Vec2, t: f32) -> Option<ShapeSpec> {
    let d = b - a;
    let len = d.length();
    (len > 1e-3).then(|| ShapeSpec::Box {
        center: (a + b) / 2.0,
        half_extents: Vec2::new(len / 2.0, t / 2.0),
        angle: d.to_angle(),
    })
}

/// The line's chord through the map: the parameters `t` of `p + w·t` inside `bounds`.
fn chord(bounds: &Bounds, p: Vec2, w: Vec2) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    for (pi, wi, min, max) in [
        (p.x, w.x, bounds.min.x, bounds.max.x),
        (p.y, w.y, bounds.min.y, bounds.max.y),
    ] {
        if wi.abs() < 1e-6 {
            if pi < min || pi > max {
                return None;
            }
            continue;
        }
        let (a, b) = ((min - pi) / wi, (max - pi) / wi);
        lo = lo.max(a.min(b));
        hi = hi.min(a.max(b));
    }
    (hi > lo).then_some((lo, hi))
}

/// Doors between neighbouring rooms: `true` for every wall that has one. Walls are
/// indexed as in [`RoomWalls`].
struct RoomWalls {
    rows: usize,
    cols: usize,
    /// Wall between (r, c) and (r, c + 1): `r * (cols - 1) + c`.
    vertical: Vec<bool>,
    /// Wall between (r, c) and (r + 1, c): `r * cols + c`.
    horizontal: Vec<bool>,
}

impl RoomWalls {
    /// A random spanning tree (randomised Kruskal's), then each other wall opened with
    /// probability `extra`.
    fn draw(rng: &mut ChaCha8Rng, rows: usize, cols: usize, extra: f32) -> Self {
        let mut walls: Vec<(bool, usize)> = (0..rows * (cols - 1))
            .map(|i| (true, i))
            .chain((0..(rows - 1) * cols).map(|i| (false, i)))
            .collect();
        // Fisher–Yates with the scenario's stream, so the tree is the seed's.
        for i in (1..walls.len()).rev() {
            walls.swap(i, rng.random_range(0..=i));
        }
        let mut parent: Vec<usize> = (0..rows * cols).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        let mut out = Self {
            rows,
            cols,
            vertical: vec![false; rows * (cols - 1)],
            horizontal: vec![false; (rows - 1) * cols],
        };
        for (vertical, i) in walls {
            let (a, b) = out.rooms_of(vertical, i);
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            let open = if ra != rb {
                parent[ra] = rb;
                true
            } else {
                rng.random::<f32>() < extra
            };
            if vertical {
                out.vertical[i] = open;
            } else {
                out.horizontal[i] = open;
            }
        }
        out
    }

    fn rooms_of(&self, vertical: bool, i: usize) -> (usize, usize) {
        if vertical {
            let (r, c) = (i / (self.cols - 1), i % (self.cols - 1));
            (r * self.cols + c, r * self.cols + c + 1)
        } else {
            let (r, c) = (i / self.cols, i % self.cols);
            (r * self.cols + c, (r + 1) * self.cols + c)
        }
    }

    /// Doors between room `from` and every room (breadth first).
    fn doors_from(&self, from: usize) -> Vec<usize> {
        let n = self.rows * self.cols;
        let mut dist = vec![usize::MAX; n];
        dist[from] = 0;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(a) = queue.pop_front() {
            let (r, c) = (a / self.cols, a % self.cols);
            let mut next = Vec::with_capacity(4);
            if c + 1 < self.cols && self.vertical[r * (self.cols - 1) + c] {
                next.push(a + 1);
            }
            if c > 0 && self.vertical[r * (self.cols - 1) + c - 1] {
                next.push(a - 1);
            }
            if r + 1 < self.rows && self.horizontal[r * self.cols + c] {
                next.push(a + self.cols);
            }
            if r > 0 && self.horizontal[(r - 1) * self.cols + c] {
                next.push(a - self.cols);
            }
            for b in next {
                if dist[b] == usize::MAX {
                    dist[b] = dist[a] + 1;
                    queue.push_back(b);
                }
            }
        }
        dist
    }
}

impl ScenarioGenerator {
    /// The doorway walls and the first target: redrawn until every wall crosses the map
    /// with its door inside it, the walls keep `wall_clearance` from the start and
    /// `clearance` from the target, and the straight route runs into a wall.
    pub(super) fn place_doorways(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        g: &DoorwayGen,
    ) -> Result<(Vec<ShapeSpec>, Vec2), ScenarioError> {
        let s = self.start;
        let fixed = self.fixed_parts()?;
        'draw: for _ in 0..self.max_tries {
            let u = Vec2::from_angle(rng.random_range(-PI..PI));
            let w = u.perp();
            let mut shapes = Vec::with_capacity(2 * g.walls);
            let mut at = g.gap.sample(rng);
            for k in 0..g.walls {
                if k > 0 {
                    at += g.spacing.sample(rng);
                }
                let p = s + u * at;
                let Some((lo, hi)) = chord(bounds, p, w) else {
                    continue 'draw;
                };
                let half = g.door.sample(rng) / 2.0;
                let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let centre = side * g.offset.sample(rng);
                // The door and a robot's width either side of it inside the map.
                if centre - half < lo + 1.0 || centre + half > hi - 1.0 {
                    continue 'draw;
                }
                shapes.extend(wall(p + w * lo, p + w * (centre - half), g.thickness));
                shapes.extend(wall(p + w * (centre + half), p + w * hi, g.thickness));
            }
            let target = s + u * (at + g.thickness / 2.0 + g.distance.sample(rng));
            if !bounds.contains(target, self.targets.wall_margin) {
                continue;
            }
            let parts = parts_of(&shapes, "layout")?;
            if self.layout_keeps_clear(&parts, &fixed, target, g.wall_clearance) {
                return Ok((shapes, target));
            }
        }
        Err(ScenarioError::Placement {
            what: "the doorway walls across the route and the first target".into(),
            tries: self.max_tries,
        })
    }

    /// The block of rooms around the start and every target, one per room (see
    /// [`RoomsGen`]).
    pub(super) fn place_rooms(
        &self,
        rng: &mut ChaCha8Rng,
        bounds: &Bounds,
        g: &RoomsGen,
    ) -> Result<(Vec<ShapeSpec>, Vec<Vec2>), ScenarioError> {
        let (t, c) = (g.thickness, g.wall_clearance);
        let fixed = self.fixed_parts()?;
        for _ in 0..self.max_tries {
            let widths: Vec<f32> = (0..g.cols).map(|_| g.room.sample(rng)).collect();
            let heights: Vec<f32> = (0..g.rows).map(|_| g.room.sample(rng)).collect();
            // Wall lines in the block's frame, the block's corner at the origin.
            let xs: Vec<f32> = std::iter::once(0.0)
                .chain(widths.iter().scan(0.0, |a, w| {
                    *a += w;
                    Some(*a)
                }))
                .collect();
            let ys: Vec<f32> = std::iter::once(0.0)
                .chain(heights.iter().scan(0.0, |a, h| {
                    *a += h;
                    Some(*a)
                }))
                .collect();
            let doors = RoomWalls::draw(rng, g.rows, g.cols, g.extra_doors);
            // A point of room `i` at least `c` from its walls' faces.
            let inside = |rng: &mut ChaCha8Rng, i: usize| {
                let (r, k) = (i / g.cols, i % g.cols);
                let m = t / 2.0 + c;
                Vec2::new(
                    rng.random_range(xs[k] + m..=xs[k + 1] - m),
                    rng.random_range(ys[r] + m..=ys[r + 1] - m),
                )
            };
            let start_room = rng.random_range(0..g.rows * g.cols);
            let local_start = inside(rng, start_room);
            let turn = Vec2::from_angle(rng.random_range(-PI..PI));
            let to_world = |q: Vec2| self.start + turn.rotate(q - local_start);

            let mut segments: Vec<(Vec2, Vec2)> = vec![
                (Vec2::new(0.0, 0.0), Vec2::new(xs[g.cols], 0.0)),
                (
                    Vec2::new(0.0, ys[g.rows]),
                    Vec2::new(xs[g.cols], ys[g.rows]),
                ),
                (Vec2::new(0.0, 0.0), Vec2::new(0.0, ys[g.rows])),
                (
                    Vec2::new(xs[g.cols], 0.0),
                    Vec2::new(xs[g.cols], ys[g.rows]),
                ),
            ];
            // Each inner wall is one room long; a door splits it in two. The door keeps a
            // wall's thickness and 0.2 m from the corners, so it never opens into a
            // crossing wall.
            let mut inner = |a: Vec2, b: Vec2, open: bool, rng: &mut ChaCha8Rng| {
                if !open {
                    segments.push((a, b));
                    return;
                }
                let len = (b - a).length();
                let d = (b - a) / len;
                let half = g.door.sample(rng).min(len - 2.0 * t - 0.4) / 2.0;
                let m = t + 0.2 + half;
                let centre = rng.random_range(m..=(len - m).max(m));
                segments.push((a, a + d * (centre - half)));
                segments.push((a + d * (centre + half), b));
            };
            for r in 0..g.rows {
                for k in 0..g.cols - 1 {
                    let x = xs[k + 1];
                    let open = doors.vertical[r * (g.cols - 1) + k];
                    inner(Vec2::new(x, ys[r]), Vec2::new(x, ys[r + 1]), open, rng);
                }
            }
            for r in 0..g.rows - 1 {
                for k in 0..g.cols {
                    let y = ys[r + 1];
                    let open = doors.horizontal[r * g.cols + k];
                    inner(Vec2::new(xs[k], y), Vec2::new(xs[k + 1], y), open, rng);
                }
            }
            // The outer walls run on past the corners by half a thickness, closing them.
            let shapes: Vec<ShapeSpec> = segments
                .iter()
                .enumerate()
                .filter_map(|(i, (a, b))| {
                    let d = (*b - *a).normalize_or_zero() * if i < 4 { t / 2.0 } else { 0.0 };
                    wall(to_world(*a - d), to_world(*b + d), t)
                })
                .collect();
            let corners = [
                Vec2::new(0.0, 0.0),
                Vec2::new(xs[g.cols], 0.0),
                Vec2::new(0.0, ys[g.rows]),
                Vec2::new(xs[g.cols], ys[g.rows]),
            ];
            if !corners.iter().all(|q| bounds.contains(to_world(*q), t)) {
                continue;
            }
            let mut targets = Vec::with_capacity(self.targets.count);
            let mut room = start_room;
            for _ in 0..self.targets.count {
                let dist = doors.doors_from(room);
                let far: Vec<usize> = (0..dist.len())
                    .filter(|j| dist[*j] >= g.rooms_apart.max(1) && dist[*j] != usize::MAX)
                    .collect();
                if far.is_empty() {
                    break;
                }
                room = far[rng.random_range(0..far.len())];
                targets.push(to_world(inside(rng, room)));
            }
            if targets.len() < self.targets.count
                || !targets.iter().all(|p| {
                    bounds.contains(*p, self.targets.wall_margin)
                        && distance_to_parts(&fixed, *p) >= self.clearance
                })
            {
                continue;
            }
            return Ok((shapes, targets));
        }
        Err(ScenarioError::Placement {
            what: "the block of rooms around the start and the targets".into(),
            tries: self.max_tries,
        })
    }
}

/// Whether a mover of `radius` sweeping `a → b` keeps `margin` from every part.
pub(super) fn sweep_clear(parts: &[Part], a: Vec2, b: Vec2, radius: f32, margin: f32) -> bool {
    let n = ((b - a).length() / 0.1).ceil().max(1.0) as usize;
    (0..=n).all(|i| {
        let q = a + (b - a) * (i as f32 / n as f32);
        distance_to_parts(parts, q) >= radius + margin
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::layouts::segment_hits;
    use crate::scenario::{Layout, MoverGen, Scenario, TargetGen};
    use omninav_kinematics::Footprint;

    fn doorway(walls: usize) -> ScenarioGenerator {
        ScenarioGenerator {
            map_size: Vec2::new(60.0, 60.0),
            targets: TargetGen {
                count: 1,
                ..Default::default()
            },
            movers: MoverGen {
                count: 0,
                ..Default::default()
            },
            layout: Layout::Doorway(DoorwayGen {
                walls,
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    fn rooms(rows: usize, cols: usize, targets: usize) -> ScenarioGenerator {
        ScenarioGenerator {
            map_size: Vec2::new(60.0, 60.0),
            targets: TargetGen {
                count: targets,
                wall_margin: 1.0,
                ..Default::default()
            },
            movers: MoverGen {
                count: 4,
                radius: Span(0.3, 0.5),
                speed: Span(0.5, 1.5),
                segment_length: 4.0,
                avoid_statics: true,
                ..Default::default()
            },
            layout: Layout::Rooms(RoomsGen {
                rows,
                cols,
                ..Default::default()
            }),
            clearance: 1.0,
            ..Default::default()
        }
    }

    /// Which cells of a 0.1 m grid a disc of `r` can reach from `from` (flood fill over
    /// the static parts and the map's walls): the layouts' promise that a way exists.
    fn reachable(s: &Scenario, from: Vec2, to: Vec2, r: f32) -> bool {
        let parts: Vec<Part> = s
            .static_obstacles
            .iter()
            .flat_map(|o| o.parts().unwrap())
            .collect();
        let h = 0.1;
        let size = s.bounds.size();
        let (nx, ny) = ((size.x / h) as usize, (size.y / h) as usize);
        let cell = |q: Vec2| {
            let g = (q - s.bounds.min) / h;
            (g.x as usize).min(nx - 1) + (g.y as usize).min(ny - 1) * nx
        };
        let centre =
            |i: usize| s.bounds.min + (Vec2::new((i % nx) as f32, (i / nx) as f32) + 0.5) * h;
        let free = |i: usize| {
            let q = centre(i);
            s.bounds.contains(q, r) && distance_to_parts(&parts, q) >= r
        };
        let mut seen = vec![false; nx * ny];
        let (a, b) = (cell(from), cell(to));
        let mut stack = vec![a];
        seen[a] = true;
        while let Some(i) = stack.pop() {
            if i == b {
                return true;
            }
            let (x, y) = (i % nx, i / nx);
            let mut next = vec![];
            if x > 0 {
                next.push(i - 1);
            }
            if x + 1 < nx {
                next.push(i + 1);
            }
            if y > 0 {
                next.push(i - nx);
            }
            if y + 1 < ny {
                next.push(i + nx);
            }
            for j in next {
                if !seen[j] && free(j) {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        false
    }

    #[test]
    fn doorway_walls_block_the_straight_route_and_their_doors_let_the_robot_through() {
        for walls in [1, 2, 3] {
            let g = doorway(walls);
            g.validate_robot(&Footprint::default(), 1.0).unwrap();
            for seed in 0..15 {
                let s = g.generate(seed).unwrap();
                assert_eq!(s.static_obstacles.len(), 2 * walls, "{}", s.name);
                let parts: Vec<Part> = s
                    .static_obstacles
                    .iter()
                    .flat_map(|o| o.parts().unwrap())
                    .collect();
                let (a, b) = (s.start.position(), s.targets[0]);
                assert!(segment_hits(&parts, a, b), "{}", s.name);
                assert!(distance_to_parts(&parts, a) >= 1.0 - 1e-4);
                // Through the doors (the robot's circumradius, 0.5 m, fits a 1.4 m door)
                // and not round the walls' ends: the same disc widened to 0.8 m is stopped.
                assert!(reachable(&s, a, b, 0.5), "{}", s.name);
                assert!(!reachable(&s, a, b, 1.3), "{}: round the wall", s.name);
                s.validate().unwrap();
            }
        }
    }

    #[test]
    fn rooms_put_every_target_in_another_room_reachable_only_through_doors() {
        // A straight leg may pass two doors in line; nearly every leg runs into a wall.
        let (mut legs, mut blocked) = (0, 0);
        for (rows, cols) in [(2, 3), (3, 3), (1, 4)] {
            let g = rooms(rows, cols, 3);
            g.validate_robot(&Footprint::default(), 1.0).unwrap();
            for seed in 0..10 {
                let s = g.generate(seed).unwrap();
                let parts: Vec<Part> = s
                    .static_obstacles
                    .iter()
                    .flat_map(|o| o.parts().unwrap())
                    .collect();
                let mut prev = s.start.position();
                assert!(distance_to_parts(&parts, prev) >= 1.0 - 1e-4);
                for t in &s.targets {
                    assert!(distance_to_parts(&parts, *t) >= 1.0 - 1e-4, "{}", s.name);
                    legs += 1;
                    blocked += segment_hits(&parts, prev, *t) as usize;
                    assert!(reachable(&s, prev, *t, 0.5), "{}: closed", s.name);
                    assert!(!reachable(&s, prev, *t, 1.2), "{}: a gap", s.name);
                    prev = *t;
                }
                // The movers keep to the rooms: their swept discs clear of every wall.
                assert_eq!(s.moving_obstacles.len(), 4);
                for m in &s.moving_obstacles {
                    assert!(sweep_clear(&parts, m.start, m.end, m.radius, 0.0));
                }
                s.validate().unwrap();
            }
        }
        assert!(blocked * 10 >= legs * 9, "{blocked} of {legs} legs blocked");
    }

    #[test]
    fn a_spanning_tree_opens_one_way_between_any_two_rooms() {
        use rand::SeedableRng;
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let w = RoomWalls::draw(&mut rng, 3, 4, 0.0);
            let open = w
                .vertical
                .iter()
                .chain(&w.horizontal)
                .filter(|o| **o)
                .count();
            assert_eq!(open, 11, "a tree of 12 rooms has 11 doors");
            assert!(w.doors_from(0).iter().all(|d| *d != usize::MAX));
            let all = RoomWalls::draw(&mut rng, 3, 4, 1.0);
            assert!(all.vertical.iter().chain(&all.horizontal).all(|o| *o));
        }
    }

    #[test]
    fn structured_layouts_are_the_seeds_and_name_their_bad_fields() {
        let g = rooms(2, 3, 2);
        assert_eq!(g.generate(5).unwrap(), g.generate(5).unwrap());
        assert_ne!(g.generate(5).unwrap(), g.generate(6).unwrap());
        let d = doorway(2);
        assert_eq!(d.generate(5).unwrap(), d.generate(5).unwrap());
        let field = |layout: Layout| match (ScenarioGenerator {
            layout,
            ..Default::default()
        })
        .validate()
        {
            Err(ScenarioError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let bad_walls = DoorwayGen {
            walls: 0,
            ..Default::default()
        };
        assert_eq!(field(Layout::Doorway(bad_walls)), "layout.walls");
        let bad_door = DoorwayGen {
            door: Span(0.0, 1.0),
            ..Default::default()
        };
        assert_eq!(field(Layout::Doorway(bad_door)), "layout.door");
        let bad_apart = RoomsGen {
            rooms_apart: 5,
            ..Default::default()
        };
        assert_eq!(field(Layout::Rooms(bad_apart)), "layout.rooms_apart");
        let small = RoomsGen {
            room: Span(2.0, 3.0),
            ..Default::default()
        };
        assert_eq!(field(Layout::Rooms(small)), "layout.room");
        let one = RoomsGen {
            rows: 1,
            cols: 1,
            ..Default::default()
        };
        assert_eq!(field(Layout::Rooms(one)), "layout.rows");
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(24))]
            #[test]
            fn any_doorway_layout_blocks_the_straight_route_and_leaves_its_doors(
                seed in any::<u64>(),
                walls in 1usize..=3,
                door in 1.2f32..2.5,
                thickness in 0.1f32..0.6,
            ) {
                let mut g = doorway(walls);
                g.layout = Layout::Doorway(DoorwayGen {
                    walls,
                    door: Span(door, door + 0.1),
                    thickness,
                    ..Default::default()
                });
                let s = g.generate(seed).unwrap();
                let parts: Vec<Part> =
                    s.static_obstacles.iter().flat_map(|o| o.parts().unwrap()).collect();
                let (a, b) = (s.start.position(), s.targets[0]);
                prop_assert!(segment_hits(&parts, a, b));
                prop_assert!(reachable(&s, a, b, 0.5));
                prop_assert_eq!(&s, &g.generate(seed).unwrap());
            }

            #[test]
            fn any_block_of_rooms_keeps_every_target_reachable(
                seed in any::<u64>(),
                rows in 1usize..=3,
                cols in 2usize..=3,
                extra in 0.0f32..=1.0,
            ) {
                let mut g = rooms(rows, cols, 2);
                g.layout = Layout::Rooms(RoomsGen {
                    rows,
                    cols,
                    extra_doors: extra,
                    rooms_apart: 1,
                    ..Default::default()
                });
                let s = g.generate(seed).unwrap();
                let parts: Vec<Part> =
                    s.static_obstacles.iter().flat_map(|o| o.parts().unwrap()).collect();
                let mut prev = s.start.position();
                for t in &s.targets {
                    prop_assert!(distance_to_parts(&parts, *t) >= 1.0 - 1e-4);
                    prop_assert!(reachable(&s, prev, *t, 0.5));
                    prev = *t;
                }
            }
        }
    }

    #[test]
    fn the_chord_of_a_line_ends_on_the_map_walls() {
        let b = Bounds::centred(20.0, 10.0);
        let (lo, hi) = chord(&b, Vec2::ZERO, Vec2::X).unwrap();
        assert_eq!((lo, hi), (-10.0, 10.0));
        let w = Vec2::new(1.0, 1.0).normalize();
        let (lo, hi) = chord(&b, Vec2::ZERO, w).unwrap();
        assert!((lo + 5.0 * 2f32.sqrt()).abs() < 1e-4 && (hi - 5.0 * 2f32.sqrt()).abs() < 1e-4);
        assert!(chord(&b, Vec2::new(0.0, 20.0), Vec2::X).is_none());
    }
}
