//! What the goal features point at: the current target (the paper's Eq. 3), or a waypoint
//! some metres ahead on the global planner's path to it (issue 31's navigator).
//!
//! A reactive policy that sees only the final target and its LiDAR sectors has no way to
//! know that the way to a target behind a wall starts by moving away from it. Navigation
//! stacks that run a learned local planner (Arena-Rosnav, Nav2 with an RL controller) give
//! it a waypoint of a global path instead. With [`GoalFeatures::Waypoint`] the environment
//! plans that path itself at every reset, on the static map only (the movers are the
//! policy's to avoid), with the same fine-grid planner the classical planners use
//! ([`omninav_plan::GlobalPlanner`]), one leg per target.
//!
//! Per step the guide keeps the robot's progress along the current leg (the nearest path
//! point, searched forward from the last one); a robot more than [`LOST`] from every point
//! of that stretch (it gave way to a mover, or a training episode let it be pushed) gets
//! the leg planned again from where it stands, as a navigation stack replans, so the
//! waypoint never lies far off the robot. The guide then gives:
//! - the waypoint: the path point `lookahead` metres further on (the target itself at the
//!   leg's end), pulled back along the path while the straight line to it would pass
//!   nearer a static obstacle than the footprint's inscribed half-width;
//! - the remaining length: the distance to the progress point plus the path length from
//!   there to the target. The goal-attraction term is paid on it instead of the straight
//!   line, so that progress is rewarded where the path goes, also away from the target.
//!
//! A leg with no path (a target inside an inflated obstacle, a start walled in) is the
//! straight line to its target: the guide then points at the target, as without guidance.

use glam::Vec2;
use omninav_kinematics::Footprint;
use omninav_plan::{GlobalConfig, GlobalPlanner};
use omninav_world::Scenario;
use serde::{Deserialize, Serialize};

/// What the two goal features of the observation (distance and bearing) point at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum GoalFeatures {
    /// The current target; distance normalised by the map diagonal (the paper's).
    #[default]
    Target,
    /// A look-ahead waypoint on the global path to the current target; distance
    /// normalised by the look-ahead, so it reads 1 until the target comes within it.
    Waypoint(WaypointConfig),
}

impl GoalFeatures {
    pub fn is_target(&self) -> bool {
        *self == GoalFeatures::Target
    }

    pub fn waypoint(&self) -> Option<&WaypointConfig> {
        match self {
            GoalFeatures::Target => None,
            GoalFeatures::Waypoint(w) => Some(w),
        }
    }
}

/// The waypoint's parameters (ours).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaypointConfig {
    /// How far along the path the waypoint lies (m).
    pub lookahead: f32,
    /// The global planner the path comes from. Its default here is a 0.2 m grid (the
    /// classical planners' is 0.1 m): a 60 × 60 m map is 90,000 cells, planned at every
    /// reset of every training environment, and a 0.63 m-wide robot still passes a
    /// 1.8 m doorway on it.
    pub planner: GlobalConfig,
}

impl Default for WaypointConfig {
    fn default() -> Self {
        Self {
            lookahead: 3.0,
            planner: GlobalConfig {
                resolution: 0.2,
                ..GlobalConfig::default()
            },
        }
    }
}

impl WaypointConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.lookahead.is_finite() && self.lookahead >= 0.5) {
            return Err(format!(
                "lookahead must be at least 0.5 m, got {}",
                self.lookahead
            ));
        }
        self.planner.validate()
    }
}

/// Spacing of the points a leg is resampled to (m): the progress search and the
/// look-ahead step along them.
const SPACING: f32 = 0.1;
/// How far ahead of the last progress point the nearest point is searched (m): more than
/// a step can move (0.4 m at 4 m/s), less than a hairpin's two sides are apart along it.
const SEARCH_AHEAD: f32 = 2.0;
/// Farther than this from the searched stretch of the path the robot has left it (m), and
/// the leg is planned again from where it stands.
pub(crate) const LOST: f32 = 2.0;
/// The waypoint's distance along the path when no farther point is in sight (m).
const NEAR: f32 = 0.5;

/// One leg: the path to one target, resampled every [`SPACING`].
#[derive(Clone, Debug, PartialEq)]
struct Leg {
    points: Vec<Vec2>,
    /// Path length from each point to the leg's end (m).
    to_go: Vec<f32>,
}

impl Leg {
    fn new(path: &[Vec2]) -> Self {
        let mut points = vec![path[0]];
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = ((b - a).length() / SPACING).ceil().max(1.0) as usize;
            points.extend((1..=n).map(|s| a.lerp(b, s as f32 / n as f32)));
        }
        let mut to_go = vec![0.0; points.len()];
        for k in (0..points.len().saturating_sub(1)).rev() {
            to_go[k] = to_go[k + 1] + (points[k + 1] - points[k]).length();
        }
        Self { points, to_go }
    }
}

/// The paths of one episode and how to read them.
#[derive(Clone, Debug)]
pub(crate) struct Guide {
    config: WaypointConfig,
    planner: GlobalPlanner,
    targets: Vec<Vec2>,
    reach: f32,
    legs: Vec<Leg>,
    /// A straight line to the waypoint must keep this far from static obstacles (m): the
    /// planner's inflation (the clearance its path keeps) plus half a cell for the
    /// distance field's interpolation. Half the footprint's width, as the first
    /// navigators had it, let the line cut a door's jamb by the chassis' corners: a
    /// go-to-waypoint controller finished 3 of 40 doorway episodes with it, and 40 with
    /// this and the two fallbacks of [`Guide::waypoint`] (`tests/guidance.rs`).
    sight: f32,
}

impl Guide {
    /// Plans every leg of `scenario` (start → target 0 → target 1 → …). `reach` is how far
    /// from a target a leg may end when the target lies inside the inflation.
    pub(crate) fn new(
        config: WaypointConfig,
        scenario: &Scenario,
        footprint: &Footprint,
        reach: f32,
    ) -> Result<Self, String> {
        let planner = GlobalPlanner::new(
            config.planner,
            &scenario.bounds,
            &scenario.static_obstacles,
            footprint,
        )?;
        let sight = planner.inflation + 0.5 * config.planner.resolution;
        let mut from = scenario.start.position();
        let legs = scenario
            .targets
            .iter()
            .map(|&t| {
                let leg = Self::plan(&planner, from, t, reach);
                from = t;
                leg
            })
            .collect();
        Ok(Self {
            config,
            planner,
            targets: scenario.targets.clone(),
            reach,
            legs,
            sight,
        })
    }

    /// The static map the paths are planned on.
    pub(crate) fn map(&self) -> &omninav_plan::DistanceMap {
        &self.planner.map
    }

    fn plan(planner: &GlobalPlanner, from: Vec2, to: Vec2, reach: f32) -> Leg {
        Leg::new(
            &planner
                .plan(from, to, reach)
                .unwrap_or_else(|_| vec![from, to]),
        )
    }

    /// Plans leg `leg` again, from `from` to its target.
    pub(crate) fn replan(&mut self, leg: usize, from: Vec2) {
        let leg = leg.min(self.legs.len() - 1);
        self.legs[leg] = Self::plan(&self.planner, from, self.targets[leg], self.reach);
    }

    fn leg(&self, leg: usize) -> &Leg {
        &self.legs[leg.min(self.legs.len() - 1)]
    }

    /// The index of the path point nearest `p` on leg `leg`, searched from `from` up to
    /// [`SEARCH_AHEAD`] on; `None` when even that point is farther than [`LOST`]: the robot
    /// has left the path.
    pub(crate) fn progress(&self, leg: usize, p: Vec2, from: usize) -> Option<usize> {
        let pts = &self.leg(leg).points;
        let from = from.min(pts.len() - 1);
        let ahead = (SEARCH_AHEAD / SPACING) as usize;
        let (k, d2) = (from..(from + ahead + 1).min(pts.len()))
            .map(|k| (k, (pts[k] - p).length_squared()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a leg has points");
        (d2 <= LOST * LOST).then_some(k)
    }

    /// The path length still to go to the leg's target from `p`, at progress `k`.
    pub(crate) fn remaining(&self, leg: usize, k: usize, p: Vec2) -> f32 {
        let l = self.leg(leg);
        let k = k.min(l.points.len() - 1);
        (l.points[k] - p).length() + l.to_go[k]
    }

    /// The waypoint for a robot at `p` with progress `k` on leg `leg`.
    pub(crate) fn waypoint(&self, leg: usize, k: usize, p: Vec2) -> Vec2 {
        let l = self.leg(leg);
        let last = l.points.len() - 1;
        let k = k.min(last);
        // Pulled back at the leg's end as well: a target round a corner (in the next
        // room) is no waypoint to head for in a straight line.
        let mut w = (k + (self.config.lookahead / SPACING).round() as usize).min(last);
        while w > k && !self.in_sight(p, l.points[w]) {
            w -= 1;
        }
        // Nothing ahead in sight (in a door as narrow as the sight line's clearance): the
        // path point [`NEAR`] on, a short step along the path, rather than the point
        // beside the robot, which reads as "arrived".
        if w == k {
            w = (k + (NEAR / SPACING).round() as usize).min(last);
        }
        l.points[w]
    }

    fn in_sight(&self, a: Vec2, b: Vec2) -> bool {
        let map = &self.planner.map;
        let steps = ((b - a).length() / map.resolution).ceil().max(1.0) as usize;
        (1..=steps).all(|s| map.distance(a.lerp(b, s as f32 / steps as f32)) >= self.sight)
    }

    /// The leg's path as resampled (for plots and tests).
    #[cfg(test)]
    pub(crate) fn points(&self, leg: usize) -> &[Vec2] {
        &self.leg(leg).points
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use omninav_kinematics::Pose;
    use omninav_world::{Bounds, ShapeSpec};

    fn wall_scenario() -> Scenario {
        // A wall across the straight line from start to target, open at its upper end.
        Scenario {
            name: "wall".into(),
            bounds: Bounds::centred(20.0, 20.0),
            start: Pose::new(-6.0, 0.0, 0.0),
            targets: vec![Vec2::new(6.0, 0.0)],
            static_obstacles: vec![ShapeSpec::Box {
                center: Vec2::new(0.0, -2.0),
                half_extents: Vec2::new(0.25, 8.0),
                angle: 0.0,
            }],
            moving_obstacles: vec![],
        }
    }

    fn guide() -> Guide {
        Guide::new(
            WaypointConfig::default(),
            &wall_scenario(),
            &Footprint::default(),
            0.9,
        )
        .unwrap()
    }

    #[test]
    fn the_path_goes_round_the_wall_and_the_waypoint_leads_away_from_the_target() {
        let g = guide();
        let start = Vec2::new(-6.0, 0.0);
        // The wall spans y ∈ [−10, 6]: the path must climb above y = 6.
        assert!(g.points(0).iter().any(|p| p.y > 6.0));
        let w = g.waypoint(0, 0, start);
        assert!((w - start).length() <= 3.0 + 1e-3);
        // Straight at the target would be +x; the waypoint leads up more than across.
        assert!(w.y - start.y > (w.x - start.x).abs(), "{w}");
        let straight = (Vec2::new(6.0, 0.0) - start).length();
        assert!(g.remaining(0, 0, start) > straight + 6.0);
    }

    #[test]
    fn progress_moves_forward_and_remaining_falls_along_the_path() {
        let g = guide();
        let pts = g.points(0).to_vec();
        let mut k = 0;
        let mut last = f32::INFINITY;
        for (i, p) in pts.iter().enumerate().step_by(7) {
            k = g.progress(0, *p, k).unwrap();
            assert!(k >= i.saturating_sub(1), "{k} behind {i}");
            let r = g.remaining(0, k, *p);
            assert!(r < last + 1e-4, "{r} after {last}");
            last = r;
        }
        assert!(last < 1.0);
    }

    #[test]
    fn at_the_leg_end_the_waypoint_is_the_target() {
        let g = guide();
        let t = Vec2::new(6.0, 0.0);
        let near = Vec2::new(5.0, 1.0);
        let k = g.progress(0, near, g.points(0).len() - 30).unwrap();
        assert_eq!(g.waypoint(0, k, near), t);
    }

    #[test]
    fn a_robot_off_the_path_is_lost_and_a_replan_starts_where_it_stands() {
        let mut g = guide();
        let off = Vec2::new(-6.0, -6.0);
        assert_eq!(g.progress(0, off, 0), None);
        g.replan(0, off);
        assert_eq!(g.points(0)[0], off);
        assert_eq!(g.progress(0, off, 0), Some(0));
        let w = g.waypoint(0, 0, off);
        assert!(
            (w - off).length() <= 3.0 + 1e-3 && (w - off).length() > 2.0,
            "{w}"
        );
    }

    #[test]
    fn an_open_map_gives_the_target_direction() {
        let mut s = wall_scenario();
        s.static_obstacles.clear();
        let g = Guide::new(WaypointConfig::default(), &s, &Footprint::default(), 0.9).unwrap();
        let start = Vec2::new(-6.0, 0.0);
        let w = g.waypoint(0, 0, start);
        assert!(((w - start).normalize() - Vec2::X).length() < 0.05, "{w}");
        assert!((g.remaining(0, 0, start) - 12.0).abs() < 0.3);
    }

    #[test]
    fn a_walled_in_target_falls_back_to_the_straight_line() {
        let mut s = wall_scenario();
        s.static_obstacles = vec![ShapeSpec::Disc {
            center: Vec2::new(6.0, 0.0),
            radius: 3.0,
        }];
        let g = Guide::new(WaypointConfig::default(), &s, &Footprint::default(), 0.9).unwrap();
        assert_eq!(g.points(0).first(), Some(&Vec2::new(-6.0, 0.0)));
        assert_eq!(g.points(0).last(), Some(&Vec2::new(6.0, 0.0)));
    }

    #[test]
    fn config_checks() {
        assert!(WaypointConfig::default().validate().is_ok());
        let short = WaypointConfig {
            lookahead: 0.1,
            ..Default::default()
        };
        assert!(short.validate().is_err());
    }
}
