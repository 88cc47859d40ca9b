//! The route through an episode's targets on the fine-grid global planner, as the
//! local planners that follow it (MPPI, ORCA) read it: one polyline through every
//! target, sampled densely, the robot's progress along it, the point some metres
//! ahead, and the distance field to it.

use glam::Vec2;
use omninav_env::harness::{EpisodeBrief, Percept};
use omninav_env::tracker::MoverTracker;
use omninav_plan::DistanceMap;
use omninav_plan::GlobalPlanner;
use serde::{Deserialize, Serialize};

/// The planned legs (one per target) and the route through all of them: a local
/// planner looks ahead along the route past a target that is only to be passed within
/// its radius, so the robot does not slow down to park on every target.
pub struct Route {
    pub legs: Vec<Vec<Vec2>>,
    /// The route sampled every ~5 cm.
    pub points: Vec<Vec2>,
    /// Arc length at each point (m).
    pub arc: Vec<f32>,
    /// The index in `points` of each leg's end (its target).
    pub leg_ends: Vec<usize>,
    /// Distance to the route.
    pub field: DistanceMap,
}

impl Route {
    /// Plans every leg from `from` through `targets` on `planner`.
    pub fn plan(planner: &GlobalPlanner, from: Vec2, targets: &[Vec2]) -> Result<Self, String> {
        let mut legs = Vec::with_capacity(targets.len());
        let mut from = from;
        for (k, t) in targets.iter().enumerate() {
            let path = planner
                .plan(from, *t, 0.9)
                .map_err(|e| format!("target {k}: {e}"))?;
            legs.push(path);
            from = *t;
        }
        Ok(Self::from_legs(legs, from, &planner.map))
    }

    /// The route through `legs` (`end` when there are none), its field on `like`'s grid.
    pub fn from_legs(legs: Vec<Vec<Vec2>>, end: Vec2, like: &DistanceMap) -> Self {
        let from = end;
        let mut whole: Vec<Vec2> = Vec::new();
        let mut ends_whole = Vec::with_capacity(legs.len());
        for leg in &legs {
            let skip = usize::from(!whole.is_empty());
            whole.extend(leg.iter().skip(skip));
            ends_whole.push(whole.len().saturating_sub(1));
        }
        if whole.is_empty() {
            whole.push(from);
        }
        let mut points = vec![whole[0]];
        // `at[i]`: the index in `points` of `whole[i]`.
        let mut at = vec![0];
        for w in whole.windows(2) {
            let n = ((w[1] - w[0]).length() / 0.05).ceil().max(1.0) as usize;
            points.extend((1..=n).map(|k| w[0].lerp(w[1], k as f32 / n as f32)));
            at.push(points.len() - 1);
        }
        let leg_ends = ends_whole.iter().map(|&i| at[i]).collect();
        let mut arc = vec![0.0];
        for w in points.windows(2) {
            arc.push(arc.last().unwrap() + (w[1] - w[0]).length());
        }
        let field = DistanceMap::to_points(like, &points);
        Self {
            legs,
            points,
            arc,
            leg_ends,
            field,
        }
    }

    /// The index of the route point nearest `p`, searched from `from` on within a few
    /// metres (the robot moves along the route, never jumps back) and not past the end
    /// of leg `leg`, the target not yet reached: a route into a room and out through the
    /// same door passes the door twice, and the way out must not be taken for progress.
    pub fn progress(&self, p: Vec2, from: usize, leg: usize) -> usize {
        let end = self
            .leg_ends
            .get(leg)
            .map_or(self.points.len(), |&e| e + 1)
            .min(self.points.len());
        let from = from.min(end - 1);
        let limit = self.arc[from] + 6.0;
        (from..end)
            .take_while(|&k| self.arc[k] <= limit)
            .min_by(|&a, &b| {
                (self.points[a] - p)
                    .length_squared()
                    .total_cmp(&(self.points[b] - p).length_squared())
            })
            .unwrap_or(from)
    }

    /// The route point `metres` ahead of point `k`, and its index.
    pub fn ahead(&self, k: usize, metres: f32) -> (Vec2, usize) {
        let want = self.arc[k] + metres;
        let j = self
            .arc
            .partition_point(|a| *a < want)
            .min(self.points.len() - 1);
        (self.points[j], j)
    }

    /// The farthest route point at most `metres` ahead of point `k` that `from` sees: the
    /// straight segment to it keeps `clearance` (or, when `from` is nearer a wall than
    /// that, as much as `from` has) from the static map `map`. Where the route winds
    /// round a wall (out of a room and into the next), the point `metres` ahead along it
    /// can lie just behind the wall; aiming a rollout at it presses the robot against the
    /// wall instead of along the route. Candidates are tried back from `metres` in
    /// quarter metres; the nearest one, 0.25 m ahead, is taken if none is seen.
    pub fn visible_ahead(
        &self,
        k: usize,
        metres: f32,
        from: Vec2,
        map: &DistanceMap,
        clearance: f32,
    ) -> (Vec2, usize) {
        let need = clearance.min(map.distance(from)) - 0.05;
        let step = map.resolution.max(0.02);
        let sees = |q: Vec2| {
            let n = ((q - from).length() / step).ceil() as usize;
            (1..=n).all(|i| map.distance(from.lerp(q, i as f32 / n as f32)) >= need)
        };
        let mut m = metres;
        loop {
            let (q, j) = self.ahead(k, m);
            if m <= 0.25 || sees(q) {
                return (q, j);
            }
            m -= 0.25;
        }
    }

    /// The route's heading (radians) about `metres` ahead of point `k`.
    pub fn heading_ahead(&self, k: usize, metres: f32) -> f32 {
        let (_, j) = self.ahead(k, metres);
        let along =
            self.points[(j + 1).min(self.points.len() - 1)] - self.points[j.saturating_sub(1)];
        along.y.atan2(along.x)
    }
}

/// When the route is planned again (ours; Nav2's navigator replans its global path at
/// 1 Hz on a costmap that holds what the sensors see).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReplanConfig {
    /// Seconds between replans around the tracked movers (0: the route planned at the
    /// start on the static map is kept).
    pub period: f32,
    /// A new plan replaces the route only when it is this much shorter (m) than what is
    /// left of the route's leg, or when the movers block the route within
    /// `blocked_ahead`. Without it a mover near one of two doors flips the route from
    /// one door to the other and back at every replan, and the robot goes neither way.
    /// 0: every new plan replaces the route.
    pub hysteresis: f32,
    /// How far along the route (m) a mover disc inside the inflation counts as blocking.
    pub blocked_ahead: f32,
}

impl Default for ReplanConfig {
    fn default() -> Self {
        Self {
            period: 1.0,
            hysteresis: 1.0,
            blocked_ahead: 5.0,
        }
    }
}

impl ReplanConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.period.is_finite() && self.period >= 0.0) {
            return Err(format!(
                "replan.period must be ≥ 0 s (0: never), got {}",
                self.period
            ));
        }
        for (name, v) in [
            ("hysteresis", self.hysteresis),
            ("blocked_ahead", self.blocked_ahead),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("replan.{name} must be finite and ≥ 0 m, got {v}"));
            }
        }
        Ok(())
    }
}

/// The route a local planner follows: planned on the static map at the start, then
/// every `period` seconds from the robot through the targets still ahead with the
/// movers where the scan shows them now as discs on the map. Without it a mover that
/// stands on the route (or a slow one that blocks it) holds the path critics' pull
/// against the mover critic's push, and the robot waits in front of it.
pub struct Follower {
    pub planner: GlobalPlanner,
    targets: Vec<Vec2>,
    /// The legs planned at the start, from the start pose (what a replay draws).
    pub initial: Vec<Vec<Vec2>>,
    route: Route,
    /// The target the route's first leg leads to (the one current at its last replan).
    first_target: usize,
    progress: usize,
    clock: f32,
    config: ReplanConfig,
    /// Replans that found no path (the last good route was kept).
    pub failed_replans: u32,
    /// Replans whose path was not enough shorter to replace an unblocked route.
    pub kept_routes: u32,
}

impl Follower {
    pub fn new(
        planner: GlobalPlanner,
        brief: &EpisodeBrief,
        config: ReplanConfig,
    ) -> Result<Self, String> {
        let route = Route::plan(&planner, brief.start.position(), brief.targets)?;
        Ok(Self {
            planner,
            targets: brief.targets.to_vec(),
            initial: route.legs.clone(),
            route,
            first_target: 0,
            progress: 0,
            clock: 0.0,
            config,
            failed_replans: 0,
            kept_routes: 0,
        })
    }

    /// How many targets the episode has.
    pub fn targets(&self) -> usize {
        self.targets.len()
    }

    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The route point nearest the robot.
    pub fn progress(&self) -> usize {
        self.progress
    }

    /// Whether the route's leg to `target_index` stays: the movers on `around`'s map
    /// leave it free for `blocked_ahead` metres and `new_leg` is not `hysteresis`
    /// shorter than what is left of it.
    fn keeps_route(&self, around: &GlobalPlanner, target_index: usize, new_leg: &[Vec2]) -> bool {
        if self.config.hysteresis <= 0.0 {
            return false;
        }
        let Some(&end) = target_index
            .checked_sub(self.first_target)
            .and_then(|leg| self.route.leg_ends.get(leg))
        else {
            return false;
        };
        let (r, k) = (&self.route, self.progress.min(end));
        let horizon = r.arc[k] + self.config.blocked_ahead;
        let blocked = (k..=end)
            .take_while(|&i| r.arc[i] <= horizon)
            .any(|i| around.map.distance(r.points[i]) < around.inflation);
        let new_len: f32 = new_leg.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        !blocked && new_len > r.arc[end] - r.arc[k] - self.config.hysteresis
    }

    /// How far along the route (m) target `target_index` lies from the robot's progress
    /// point; infinite for a target the route does not lead to.
    pub fn along_to_target(&self, target_index: usize) -> f32 {
        target_index
            .checked_sub(self.first_target)
            .and_then(|leg| self.route.leg_ends.get(leg))
            .map_or(f32::INFINITY, |&e| {
                self.route.arc[e] - self.route.arc[self.progress.min(e)]
            })
    }

    /// What MPPI and ORCA do first every control period: `tracker` updated from the
    /// scan, then the route replanned when due around the movers it sees now (around
    /// none when `around_movers` is false: the static map alone).
    pub fn perceive(
        &mut self,
        tracker: &mut MoverTracker,
        p: &Percept,
        dt: f32,
        around_movers: bool,
    ) {
        let pos = p.pose.position();
        tracker.update(p.scan_points, pos, &self.planner.map, dt);
        let seen: Vec<(Vec2, f32)> = tracker
            .tracks()
            .iter()
            .filter(|t| t.missed == 0 && around_movers)
            .map(|t| (t.position, t.radius))
            .collect();
        self.update(pos, p.target_index, &seen, dt);
    }

    /// One control period of `dt` seconds at `pos`, heading for target `target_index`,
    /// with the movers seen now as `(centre, radius)`.
    pub fn update(&mut self, pos: Vec2, target_index: usize, movers: &[(Vec2, f32)], dt: f32) {
        self.clock += dt;
        if self.config.period > 0.0
            && self.clock + 1e-4 >= self.config.period
            && target_index < self.targets.len()
        {
            self.clock = 0.0;
            // Only the leg to the current target is planned again: the movers will have
            // moved by the time the robot drives the later legs, which keep their plans
            // on the static map.
            let around = self.planner.around(movers);
            let target = self.targets[target_index];
            match around.plan(pos, target, 0.9) {
                Ok(first) if self.keeps_route(&around, target_index, &first) => {
                    self.kept_routes += 1;
                }
                Ok(first) => {
                    let mut legs = vec![first];
                    legs.extend(self.initial.iter().skip(target_index + 1).cloned());
                    self.route = Route::from_legs(legs, pos, &self.planner.map);
                    self.first_target = target_index;
                    self.progress = 0;
                }
                Err(_) => self.failed_replans += 1,
            }
        }
        let leg = target_index.saturating_sub(self.first_target);
        self.progress = self.route.progress(pos, self.progress, leg);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use omninav_world::Bounds;

    #[test]
    fn progress_stays_on_the_leg_to_the_target_not_yet_reached() {
        // Into a room through a door at (0, 0) to a target at (0, -2), and back out
        // through the same door to a target at (0, 4): 2 m past the door the robot is as
        // near the way out as the way in.
        let map = DistanceMap::new(&Bounds::centred(20.0, 20.0), &[], 0.1).unwrap();
        let legs = vec![
            vec![Vec2::new(0.0, 3.0), Vec2::new(0.0, -2.0)],
            vec![
                Vec2::new(0.0, -2.0),
                Vec2::new(0.2, -1.8),
                Vec2::new(0.2, 4.0),
            ],
        ];
        let route = Route::from_legs(legs, Vec2::new(0.2, 4.0), &map);
        assert_eq!(route.leg_ends.len(), 2);
        assert!((route.points[route.leg_ends[0]] - Vec2::new(0.0, -2.0)).length() < 1e-4);
        assert_eq!(route.leg_ends[1], route.points.len() - 1);
        let at_door = route.progress(Vec2::new(0.0, 0.0), 0, 0);
        // Nearer the way out (x = 0.2) than the way in (x = 0).
        let k = route.progress(Vec2::new(0.15, -1.0), at_door, 0);
        assert!(k <= route.leg_ends[0], "jumped to the way out: {k}");
        assert!((route.points[k] - Vec2::new(0.0, -1.0)).length() < 0.1);
        // Once the first target is reached, the way out is the leg.
        let out = route.progress(Vec2::new(0.15, 1.0), route.leg_ends[0], 1);
        assert!(out > route.leg_ends[0]);
    }

    #[test]
    fn the_point_ahead_in_sight_stops_short_of_the_wall_the_route_goes_round() {
        // A wall along x = 0 up to y = 1; the route goes up its left side, over its end
        // and down the right. From (-2, 0) the route point 9 m on, at (2, 1), lies
        // straight through the wall (the segment crosses x = 0 at y = 0.5).
        let wall = omninav_world::ShapeSpec::Box {
            center: Vec2::new(0.0, -4.0),
            half_extents: Vec2::new(0.1, 5.0),
            angle: 0.0,
        };
        let bounds = Bounds::centred(20.0, 20.0);
        let map = DistanceMap::new(&bounds, &[wall], 0.1).unwrap();
        let legs = vec![vec![
            Vec2::new(-2.0, 0.0),
            Vec2::new(-2.0, 3.0),
            Vec2::new(2.0, 3.0),
            Vec2::new(2.0, -2.0),
        ]];
        let route = Route::from_legs(legs, Vec2::new(2.0, -2.0), &map);
        let from = Vec2::new(-2.0, 0.0);
        let (far, _) = route.ahead(0, 9.0);
        assert!((far - Vec2::new(2.0, 1.0)).length() < 0.1, "{far}");
        let (seen, j) = route.visible_ahead(0, 9.0, from, &map, 0.5);
        assert!(j < route.points.len());
        assert!(
            seen.y > 2.9 && seen.x < 1.9,
            "{seen}: not on the top before the corner"
        );
        // Every point of the segment keeps the clearance; with no wall the far point is
        // in sight.
        for i in 0..=20 {
            assert!(map.distance(from.lerp(seen, i as f32 / 20.0)) >= 0.45);
        }
        let open = DistanceMap::new(&bounds, &[], 0.1).unwrap();
        let (q, _) = route.visible_ahead(0, 9.0, from, &open, 0.5);
        assert!((q - far).length() < 1e-4);
    }
}
