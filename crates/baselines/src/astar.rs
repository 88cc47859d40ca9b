//! A* on an inflated occupancy grid of the static map, tracked by omnidirectional pure
//! pursuit.

use crate::command::omni_command;
use glam::Vec2;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_kinematics::BodyTwist;
use omninav_plan::PlanError;
use omninav_plan::{GlobalConfig, GlobalPlanner};
use omninav_world::{Bounds, Part, ShapeSpec};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A* and tracking parameters. Defaults: the paper's grid 1.0 m, inflation 1.5 m and
/// waypoint switch 2.0 m (§4.3.2); the yaw gain is ours.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AStarConfig {
    pub resolution: f32,
    pub inflation: f32,
    pub waypoint_switch: f32,
    pub yaw_gain: f32,
    /// Plan on the fine-grid global planner instead (its own resolution, inflation from
    /// the footprint, costs and smoothing; `resolution` and `inflation` above are then
    /// unused). Absent in the paper's preset, and from its serialised form, so cached
    /// results of the paper's A* keep their keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine: Option<GlobalConfig>,
}

impl Default for AStarConfig {
    fn default() -> Self {
        Self {
            resolution: 1.0,
            inflation: 1.5,
            waypoint_switch: 2.0,
            yaw_gain: 2.0,
            fine: None,
        }
    }
}

/// An occupancy grid: cell (i, j) covers `[min + i·res, min + (i+1)·res)` in x, j in y.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    pub width: usize,
    pub height: usize,
    pub blocked: Vec<bool>,
    pub origin: Vec2,
    pub resolution: f32,
}

impl Grid {
    pub fn new(width: usize, height: usize, origin: Vec2, resolution: f32) -> Self {
        Self {
            width,
            height,
            blocked: vec![false; width * height],
            origin,
            resolution,
        }
    }

    /// The static map rasterised: a cell is blocked when its centre lies within
    /// `inflation` of an obstacle or of the map wall.
    pub fn from_map(
        bounds: &Bounds,
        shapes: &[ShapeSpec],
        resolution: f32,
        inflation: f32,
    ) -> Result<Self, String> {
        let size = bounds.size();
        let w = (size.x / resolution).ceil() as usize;
        let h = (size.y / resolution).ceil() as usize;
        let mut g = Grid::new(w, h, bounds.min, resolution);
        let mut parts = Vec::new();
        for s in shapes {
            parts.extend(s.parts().map_err(|e| e.to_string())?);
        }
        for j in 0..h {
            for i in 0..w {
                let c = g.centre(i, j);
                let wall = (c.x - bounds.min.x)
                    .min(bounds.max.x - c.x)
                    .min(c.y - bounds.min.y)
                    .min(bounds.max.y - c.y);
                let near = wall < inflation
                    || parts.iter().any(|p| match p {
                        Part::Disc { center, radius } => {
                            (c - *center).length() - radius < inflation
                        }
                        Part::Convex(cp) => cp.distance_to_point(c) < inflation,
                    });
                g.blocked[j * w + i] = near;
            }
        }
        Ok(g)
    }

    pub fn centre(&self, i: usize, j: usize) -> Vec2 {
        self.origin + (Vec2::new(i as f32, j as f32) + 0.5) * self.resolution
    }

    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.resolution;
        (q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < self.width && (q.y as usize) < self.height)
            .then_some((q.x as usize, q.y as usize))
    }

    pub fn is_blocked(&self, i: usize, j: usize) -> bool {
        self.blocked[j * self.width + i]
    }

    /// The 8-connected moves out of (i, j) with their costs; a diagonal needs both
    /// orthogonal neighbours free (no corner cutting).
    pub fn neighbours(
        &self,
        i: usize,
        j: usize,
    ) -> impl Iterator<Item = ((usize, usize), f64)> + '_ {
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
        MOVES.iter().filter_map(move |&(di, dj)| {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 || ni >= self.width as i64 || nj >= self.height as i64 {
                return None;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            if self.is_blocked(ni, nj) {
                return None;
            }
            if di != 0 && dj != 0 && (self.is_blocked(ni, j) || self.is_blocked(i, nj)) {
                return None;
            }
            Some((
                (ni, nj),
                if di != 0 && dj != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                },
            ))
        })
    }
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f, ties broken toward larger g (deeper nodes first), then cell.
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

fn octile(a: (usize, usize), b: (usize, usize)) -> f64 {
    let dx = (a.0 as f64 - b.0 as f64).abs();
    let dy = (a.1 as f64 - b.1 as f64).abs();
    dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
}

/// A* from `start` to `goal` (cells). Returns the cells of a shortest path (both ends
/// included) and its cost in cells. The start cell may be blocked (the robot can stand
/// inside an inflation margin); the goal cell may not.
pub fn plan(
    grid: &Grid,
    start: (usize, usize),
    goal: (usize, usize),
) -> Result<(Vec<(usize, usize)>, f64), PlanError> {
    if grid.is_blocked(goal.0, goal.1) {
        return Err(PlanError::GoalBlocked(goal));
    }
    let w = grid.width;
    let idx = |c: (usize, usize)| c.1 * w + c.0;
    let mut g = vec![f64::INFINITY; grid.blocked.len()];
    let mut parent = vec![usize::MAX; grid.blocked.len()];
    let mut closed = vec![false; grid.blocked.len()];
    let mut open = BinaryHeap::new();
    g[idx(start)] = 0.0;
    open.push(Open {
        f: octile(start, goal),
        g: 0.0,
        cell: idx(start),
    });
    while let Some(Open { g: gc, cell, .. }) = open.pop() {
        if closed[cell] {
            continue;
        }
        closed[cell] = true;
        let c = (cell % w, cell / w);
        if c == goal {
            let mut path = vec![c];
            let mut k = cell;
            while parent[k] != usize::MAX {
                k = parent[k];
                path.push((k % w, k / w));
            }
            path.reverse();
            return Ok((path, gc));
        }
        for (n, cost) in grid.neighbours(c.0, c.1) {
            let k = idx(n);
            let ng = gc + cost;
            if ng < g[k] {
                g[k] = ng;
                parent[k] = cell;
                open.push(Open {
                    f: ng + octile(n, goal),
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

/// A* planned once per target on the static map, tracked by pure pursuit. It does not
/// replan around moving obstacles (the paper's point about A*).
pub struct AStar {
    pub config: AStarConfig,
    grid: Option<Grid>,
    /// Waypoints (world) of every leg, in target order.
    legs: Vec<Vec<Vec2>>,
    waypoint: usize,
    leg: usize,
    omega_max: f32,
}

impl AStar {
    pub fn new(config: AStarConfig) -> Self {
        Self {
            config,
            grid: None,
            legs: Vec::new(),
            waypoint: 0,
            leg: 0,
            omega_max: 2.0,
        }
    }

    /// The planned legs of the current episode (for plots).
    pub fn legs(&self) -> &[Vec<Vec2>] {
        &self.legs
    }

    pub fn grid(&self) -> Option<&Grid> {
        self.grid.as_ref()
    }
}

impl Controller for AStar {
    fn name(&self) -> String {
        if self.config.fine.is_some() {
            "A* (fine)".into()
        } else {
            "A*".into()
        }
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.waypoint = 0;
        self.leg = 0;
        self.omega_max = brief.limits.angular;
        if let Some(fine) = self.config.fine {
            let planner = GlobalPlanner::new(
                fine,
                &brief.bounds,
                brief.static_obstacles,
                &brief.footprint,
            )?;
            self.legs.clear();
            self.grid = None;
            let mut from = brief.start.position();
            for (k, t) in brief.targets.iter().enumerate() {
                let path = planner
                    .plan(from, *t, 0.9)
                    .map_err(|e| format!("target {k}: {e}"))?;
                self.legs.push(path.into_iter().skip(1).collect());
                from = *t;
            }
            return Ok(());
        }
        let grid = Grid::from_map(
            &brief.bounds,
            brief.static_obstacles,
            self.config.resolution,
            self.config.inflation,
        )?;
        let mut from = brief.start.position();
        self.legs.clear();
        for (k, t) in brief.targets.iter().enumerate() {
            let a = grid.cell_of(from).ok_or_else(|| {
                PlanError::OutsideGrid {
                    what: "start",
                    x: from.x,
                    y: from.y,
                }
                .to_string()
            })?;
            let b = grid.cell_of(*t).ok_or_else(|| {
                PlanError::OutsideGrid {
                    what: "target",
                    x: t.x,
                    y: t.y,
                }
                .to_string()
            })?;
            let (cells, _) = plan(&grid, a, b).map_err(|e| format!("target {k}: {e}"))?;
            let mut pts: Vec<Vec2> = cells
                .iter()
                .skip(1)
                .map(|c| grid.centre(c.0, c.1))
                .collect();
            if let Some(last) = pts.last_mut() {
                *last = *t;
            } else {
                pts.push(*t);
            }
            self.legs.push(pts);
            from = *t;
        }
        self.grid = Some(grid);
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        if p.target_index != self.leg {
            self.leg = p.target_index.min(self.legs.len().saturating_sub(1));
            self.waypoint = 0;
        }
        let Some(leg) = self.legs.get(self.leg) else {
            return BodyTwist::ZERO;
        };
        let pos = p.pose.position();
        while self.waypoint + 1 < leg.len()
            && (leg[self.waypoint] - pos).length() < self.config.waypoint_switch
        {
            self.waypoint += 1;
        }
        let aim = leg[self.waypoint] - pos;
        // Full speed along the path; the environment clamps to its limits.
        let v = aim.normalize_or_zero() * 10.0;
        omni_command(
            &p.pose,
            v,
            p.target - pos,
            self.config.yaw_gain,
            self.omega_max,
        )
    }
}
