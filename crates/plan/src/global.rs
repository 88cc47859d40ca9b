//! The fine-grid global planner: A* on a 0.1–0.25 m grid of the static map, inflated
//! from the footprint (circumradius plus a margin), each cell costed by how near it
//! lies to an obstacle, and the path pulled taut where a straight line keeps the same
//! clearance. What the paper's 1 m / 1.5 m A* closes off (a 1.8 m doorway, a start inside
//! a 3 m corridor) stays open to a 0.63 m-wide robot here.

use crate::costmap::DistanceMap;
use crate::plan_error::PlanError;
use glam::Vec2;
use omninav_kinematics::Footprint;
use omninav_world::{Bounds, ShapeSpec};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Global planner parameters (ours; Nav2's costmap has the same ideas: an inscribed
/// radius from the footprint and a cost that decays away from obstacles).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GlobalConfig {
    /// Grid cell (m).
    pub resolution: f32,
    /// Clearance kept beyond the footprint's circumradius (m): cells nearer an obstacle
    /// than both together are blocked.
    pub margin: f32,
    /// Extra cost of a cell `d` from an obstacle: `weight · exp(−(d − inflation) / falloff)`
    /// per metre travelled, so paths keep off walls where there is room.
    pub cost_weight: f32,
    pub cost_falloff: f32,
    /// Pull the path taut: replace runs of cells by straight segments that keep at least
    /// the clearance the cells had (capped at `inflation + cost_falloff`).
    pub smooth: bool,
}

impl Default for GlobalConfig {
    fn default() -> Self {
        Self {
            resolution: 0.1,
            margin: 0.1,
            cost_weight: 3.0,
            cost_falloff: 0.5,
            smooth: true,
        }
    }
}

impl GlobalConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(0.02..=1.0).contains(&self.resolution) {
            return Err(format!(
                "resolution must lie in [0.02, 1] m, got {}",
                self.resolution
            ));
        }
        if !(self.margin >= 0.0 && self.cost_weight >= 0.0 && self.cost_falloff > 0.0) {
            return Err("margin and cost_weight must be ≥ 0 and cost_falloff > 0".into());
        }
        Ok(())
    }
}

/// The static map as a costed grid, planned on for every leg of an episode.
#[derive(Clone, Debug)]
pub struct GlobalPlanner {
    pub config: GlobalConfig,
    pub map: DistanceMap,
    /// Cells nearer an obstacle than this are blocked (m).
    pub inflation: f32,
}

#[derive(PartialEq)]
struct Open {
    f: f32,
    g: f32,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl GlobalPlanner {
    pub fn new(
        config: GlobalConfig,
        bounds: &Bounds,
        shapes: &[ShapeSpec],
        footprint: &Footprint,
    ) -> Result<Self, String> {
        config.validate()?;
        let map = DistanceMap::new(bounds, shapes, config.resolution)?;
        let circumradius = 0.5 * footprint.length.hypot(footprint.width);
        Ok(Self {
            config,
            map,
            inflation: circumradius + config.margin,
        })
    }

    /// The same planner with `discs` `(centre, radius)` added to its map: what a replan
    /// around the movers the scan shows plans on.
    pub fn around(&self, discs: &[(Vec2, f32)]) -> GlobalPlanner {
        // Beyond this distance a cell's cost no longer changes (exp(−6) ≈ 0.25%).
        let reach = self.inflation + 6.0 * self.config.cost_falloff;
        GlobalPlanner {
            config: self.config,
            map: self.map.with_discs(discs, reach),
            inflation: self.inflation,
        }
    }

    /// Cost per metre of entering a cell at distance `d` from the nearest obstacle.
    fn cell_cost(&self, d: f32) -> f32 {
        1.0 + self.config.cost_weight
            * (-(d - self.inflation).max(0.0) / self.config.cost_falloff).exp()
    }

    /// The nearest free cell to `c` within `reach` metres, for a goal inside the
    /// inflation (a target next to a wall is still reached within its radius).
    fn free_near(&self, c: (usize, usize), reach: f32) -> Option<(usize, usize)> {
        let m = &self.map;
        let r = (reach / m.resolution).ceil() as i64;
        let mut best: Option<((usize, usize), f32)> = None;
        for dj in -r..=r {
            for di in -r..=r {
                let (i, j) = (c.0 as i64 + di, c.1 as i64 + dj);
                if i < 0 || j < 0 || i >= m.width as i64 || j >= m.height as i64 {
                    continue;
                }
                let d2 = ((di * di + dj * dj) as f32).sqrt() * m.resolution;
                if d2 > reach || m.at(i as usize, j as usize) < self.inflation {
                    continue;
                }
                if best.is_none_or(|(_, b)| d2 < b) {
                    best = Some(((i as usize, j as usize), d2));
                }
            }
        }
        best.map(|b| b.0)
    }

    /// A path from `from` to `to` (both included), or why there is none. `goal_reach` is
    /// how far from `to` the path may end when `to` itself lies inside the inflation.
    pub fn plan(&self, from: Vec2, to: Vec2, goal_reach: f32) -> Result<Vec<Vec2>, PlanError> {
        let m = &self.map;
        let start = m.cell_of(from).ok_or(PlanError::OutsideGrid {
            what: "start",
            x: from.x,
            y: from.y,
        })?;
        let target = m.cell_of(to).ok_or(PlanError::OutsideGrid {
            what: "target",
            x: to.x,
            y: to.y,
        })?;
        let goal = if m.at(target.0, target.1) >= self.inflation {
            target
        } else {
            self.free_near(target, goal_reach)
                .ok_or(PlanError::GoalBlocked(target))?
        };
        let w = m.width;
        let n = m.dist.len();
        let idx = |c: (usize, usize)| c.1 * w + c.0;
        let h = |c: (usize, usize)| {
            let dx = (c.0 as f32 - goal.0 as f32).abs();
            let dy = (c.1 as f32 - goal.1 as f32).abs();
            (dx.max(dy) + (std::f32::consts::SQRT_2 - 1.0) * dx.min(dy)) * m.resolution
        };
        let mut g = vec![f32::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut closed = vec![false; n];
        let mut open = BinaryHeap::new();
        g[idx(start)] = 0.0;
        open.push(Open {
            f: h(start),
            g: 0.0,
            cell: idx(start),
        });
        const MOVES: [(i64, i64); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        while let Some(Open { g: gc, cell, .. }) = open.pop() {
            if closed[cell] {
                continue;
            }
            closed[cell] = true;
            let c = (cell % w, cell / w);
            if c == goal {
                let mut cells = vec![c];
                let mut k = cell;
                while parent[k] != usize::MAX {
                    k = parent[k];
                    cells.push((k % w, k / w));
                }
                cells.reverse();
                return Ok(self.finish(from, to, goal == target, &cells));
            }
            let here = m.dist[cell];
            for (di, dj) in MOVES {
                let (ni, nj) = (c.0 as i64 + di, c.1 as i64 + dj);
                if ni < 0 || nj < 0 || ni >= w as i64 || nj >= m.height as i64 {
                    continue;
                }
                let (ni, nj) = (ni as usize, nj as usize);
                let d = m.at(ni, nj);
                // Inside the inflation only to get out of it (a start next to a wall).
                if d < self.inflation && !(here < self.inflation && d >= here && d > 0.0) {
                    continue;
                }
                if di != 0 && dj != 0 && (m.at(ni, c.1) <= 0.0 || m.at(c.0, nj) <= 0.0) {
                    continue;
                }
                let len = if di != 0 && dj != 0 {
                    std::f32::consts::SQRT_2
                } else {
                    1.0
                } * m.resolution;
                let k = nj * w + ni;
                let ng = gc + len * self.cell_cost(d);
                if ng < g[k] {
                    g[k] = ng;
                    parent[k] = cell;
                    open.push(Open {
                        f: ng + h((ni, nj)),
                        g: ng,
                        cell: k,
                    });
                }
            }
        }
        Err(PlanError::NoPath {
            from: start,
            to: goal,
        })
    }

    /// The cells as world points from `from` to `to`, pulled taut where allowed.
    fn finish(&self, from: Vec2, to: Vec2, reached: bool, cells: &[(usize, usize)]) -> Vec<Vec2> {
        let m = &self.map;
        let mut pts: Vec<Vec2> = Vec::with_capacity(cells.len() + 2);
        pts.push(from);
        pts.extend(cells.iter().skip(1).map(|c| m.centre(c.0, c.1)));
        if reached && let Some(last) = pts.last_mut() {
            *last = to;
        }
        if pts.len() == 1 {
            pts.push(to);
        }
        if !self.config.smooth || pts.len() < 3 {
            return pts;
        }
        let cap = self.inflation + self.config.cost_falloff;
        let clear_along = |a: Vec2, b: Vec2, need: f32| {
            let steps = ((b - a).length() / (0.5 * m.resolution)).ceil().max(1.0) as usize;
            (0..=steps).all(|s| m.distance(a.lerp(b, s as f32 / steps as f32)) >= need)
        };
        let mut out = vec![pts[0]];
        let mut i = 0;
        while i + 1 < pts.len() {
            // The clearance the cells themselves keep, which a shortcut must not lose.
            let mut need = f32::INFINITY;
            let mut j = i + 1;
            while j + 1 < pts.len() {
                need = need.min(m.distance(pts[j]).min(cap));
                if !clear_along(
                    pts[i],
                    pts[j + 1],
                    need.min(m.distance(pts[j + 1]).min(cap)) - 1e-3,
                ) {
                    break;
                }
                j += 1;
            }
            out.push(pts[j]);
            i = j;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planner(shapes: &[ShapeSpec]) -> GlobalPlanner {
        GlobalPlanner::new(
            GlobalConfig::default(),
            &Bounds::centred(20.0, 12.0),
            shapes,
            &Footprint::default(),
        )
        .unwrap()
    }

    /// A wall across the map at x = 0 with a doorway of `gap` metres centred on y = 0.
    fn wall_with_door(gap: f32) -> Vec<ShapeSpec> {
        let half = 0.5 * (12.0 - gap) / 2.0;
        vec![
            ShapeSpec::Box {
                center: Vec2::new(0.0, 3.0 + gap / 4.0),
                half_extents: Vec2::new(0.15, half),
                angle: 0.0,
            },
            ShapeSpec::Box {
                center: Vec2::new(0.0, -3.0 - gap / 4.0),
                half_extents: Vec2::new(0.15, half),
                angle: 0.0,
            },
        ]
    }

    #[test]
    fn a_doorway_the_robot_fits_through_is_open() {
        let p = planner(&wall_with_door(1.8));
        let path = p
            .plan(Vec2::new(-6.0, 4.0), Vec2::new(6.0, -4.0), 1.0)
            .unwrap();
        assert_eq!(*path.last().unwrap(), Vec2::new(6.0, -4.0));
        // It goes through the door and keeps the inflation everywhere on the way.
        assert!(
            path.windows(2)
                .any(|w| w[0].x < 0.0 && w[1].x >= 0.0 && w[0].y.abs() < 0.9)
        );
        for w in path.windows(2) {
            for s in 0..=20 {
                let q = w[0].lerp(w[1], s as f32 / 20.0);
                assert!(
                    p.map.distance(q) >= p.inflation - 0.11,
                    "{q} too near a wall"
                );
            }
        }
    }

    #[test]
    fn a_doorway_narrower_than_the_footprint_is_closed() {
        let p = planner(&wall_with_door(0.8));
        assert!(matches!(
            p.plan(Vec2::new(-6.0, 4.0), Vec2::new(6.0, -4.0), 1.0),
            Err(PlanError::NoPath { .. })
        ));
    }

    #[test]
    fn smoothing_leaves_few_points_on_an_open_map() {
        let p = planner(&[]);
        let path = p
            .plan(Vec2::new(-5.0, -3.0), Vec2::new(5.0, 3.0), 1.0)
            .unwrap();
        assert!(path.len() <= 4, "{path:?}");
        let len: f32 = path.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        assert!(len < 1.02 * (10.0f32).hypot(6.0));
    }

    #[test]
    fn a_start_inside_the_inflation_gets_out() {
        // The robot stands 0.4 m from a wall, inside its 0.6 m inflation.
        let shapes = [ShapeSpec::Box {
            center: Vec2::new(0.0, 0.0),
            half_extents: Vec2::new(0.2, 4.0),
            angle: 0.0,
        }];
        let p = planner(&shapes);
        assert!(
            p.plan(Vec2::new(-0.6, 0.0), Vec2::new(-6.0, 0.0), 1.0)
                .is_ok()
        );
    }
}
