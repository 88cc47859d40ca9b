//! ORCA (optimal reciprocal collision avoidance, van den Berg et al. 2011) for the
//! holonomic base, by the `dodgy_2d` crate (a port of RVO2): the robot is an agent that
//! takes the whole responsibility for avoiding the tracked movers (they do not react to
//! it), the static map's convex parts and the walls are ORCA obstacles, and the
//! preferred velocity points along the fine-grid global route.
//!
//! The movers' positions and velocities come from the scan-based tracker, never from
//! the environment.

use crate::command::omni_command;
use crate::route::{Follower, ReplanConfig};
use dodgy_2d::{Agent, AvoidanceOptions, Obstacle};
use glam::Vec2;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_env::tracker::{MoverTracker, TrackerConfig};
use omninav_kinematics::{BodyTwist, SpeedLimits, body_to_world};
use omninav_plan::{GlobalConfig, GlobalPlanner};
use omninav_world::Part;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// ORCA parameters (ours: RVO2's examples use a 10 s horizon for slow crowds; these
/// scenes' movers reach 4 m/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrcaConfig {
    /// How far ahead (s) collisions with movers are avoided.
    pub time_horizon: f32,
    /// How far ahead (s) collisions with static obstacles are avoided.
    pub obstacle_time_horizon: f32,
    /// Clearance kept beyond the footprint's circumradius, from movers and obstacles (m).
    pub margin: f32,
    /// Added to each tracked mover's radius (m): a constant-velocity prediction misses
    /// a mover that turns, so the robot keeps this much farther from movers.
    pub mover_margin: f32,
    /// The preferred velocity aims at the route this far ahead (m).
    pub lookahead: f32,
    /// Movers and obstacle parts farther than this are left out (m).
    pub neighbour_range: f32,
    /// Yaw gain turning the chassis along the route (1/s).
    pub yaw_gain: f32,
    /// A disc obstacle becomes this many-sided polygon around it.
    pub disc_sides: usize,
    pub global: GlobalConfig,
    pub replan: ReplanConfig,
    pub tracker: TrackerConfig,
}

impl Default for OrcaConfig {
    fn default() -> Self {
        Self {
            time_horizon: 2.0,
            obstacle_time_horizon: 1.0,
            margin: 0.1,
            mover_margin: 0.5,
            lookahead: 1.5,
            neighbour_range: 8.0,
            yaw_gain: 2.0,
            disc_sides: 12,
            global: GlobalConfig::default(),
            // MPPI's hysteresis did not help ORCA on tuning seeds (orca.ron).
            replan: ReplanConfig {
                hysteresis: 0.0,
                ..ReplanConfig::default()
            },
            tracker: TrackerConfig::default(),
        }
    }
}

impl OrcaConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.time_horizon > 0.0 && self.obstacle_time_horizon > 0.0) {
            return Err("time_horizon and obstacle_time_horizon must be positive".into());
        }
        if !(self.margin >= 0.0
            && self.mover_margin >= 0.0
            && self.lookahead > 0.0
            && self.neighbour_range > 0.0)
        {
            return Err(
                "margin and mover_margin must be ≥ 0, lookahead and neighbour_range > 0".into(),
            );
        }
        if self.disc_sides < 3 {
            return Err("disc_sides must be at least 3".into());
        }
        self.replan.validate()?;
        self.global.validate()
    }
}

/// One static obstacle as ORCA sees it, with a bounding circle for the range filter.
struct Solid {
    obstacle: Obstacle,
    center: Vec2,
    radius: f32,
}

fn dv(v: Vec2) -> dodgy_2d::Vec2 {
    dodgy_2d::Vec2::new(v.x, v.y)
}

/// ORCA as a harness controller.
pub struct Orca {
    pub config: OrcaConfig,
    follower: Option<Follower>,
    tracker: MoverTracker,
    solids: Vec<Solid>,
    /// The walls: a clockwise loop, which ORCA keeps the robot inside.
    walls: Option<Obstacle>,
    limits: SpeedLimits,
    radius: f32,
    env_dt: f32,
}

impl Orca {
    pub fn new(config: OrcaConfig) -> Self {
        Self {
            config,
            follower: None,
            tracker: MoverTracker::new(config.tracker),
            solids: Vec::new(),
            walls: None,
            limits: SpeedLimits::default(),
            radius: 0.5,
            env_dt: 0.1,
        }
    }

    /// The planned legs of the current episode.
    pub fn paths(&self) -> Vec<&[Vec2]> {
        self.follower
            .iter()
            .flat_map(|f| f.initial.iter().map(Vec::as_slice))
            .collect()
    }
}

impl Controller for Orca {
    fn name(&self) -> String {
        "ORCA".into()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        self.config.validate()?;
        let planner = GlobalPlanner::new(
            self.config.global,
            &brief.bounds,
            brief.static_obstacles,
            &brief.footprint,
        )?;
        self.follower = Some(Follower::new(planner, brief, self.config.replan)?);
        self.tracker = MoverTracker::new(self.config.tracker);
        self.solids.clear();
        let n = self.config.disc_sides;
        for shape in brief.static_obstacles {
            for part in shape.parts().map_err(|e| e.to_string())? {
                let (vertices, center, radius) = match part {
                    // The polygon around the disc (its edges touch the disc), counter-
                    // clockwise: ORCA keeps the robot out of a counter-clockwise loop.
                    Part::Disc { center, radius } => {
                        let r = radius / (std::f32::consts::PI / n as f32).cos();
                        let vertices = (0..n)
                            .map(|k| {
                                let a = std::f32::consts::TAU * k as f32 / n as f32;
                                center + r * Vec2::from_angle(a)
                            })
                            .collect();
                        (vertices, center, r)
                    }
                    Part::Convex(c) => (c.vertices().to_vec(), c.center, c.bound_radius),
                };
                self.solids.push(Solid {
                    obstacle: Obstacle::Closed {
                        vertices: vertices.into_iter().map(dv).collect(),
                    },
                    center,
                    radius,
                });
            }
        }
        let (lo, hi) = (brief.bounds.min, brief.bounds.max);
        self.walls = Some(Obstacle::Closed {
            vertices: [lo, Vec2::new(lo.x, hi.y), hi, Vec2::new(hi.x, lo.y)]
                .into_iter()
                .map(dv)
                .collect(),
        });
        self.limits = brief.limits;
        self.radius = brief.footprint.circumradius();
        self.env_dt = brief.dt;
        Ok(())
    }

    fn act(&mut self, p: &Percept) -> BodyTwist {
        let Some(follower) = self.follower.as_mut() else {
            return BodyTwist::ZERO;
        };
        let c = self.config;
        let pos = p.pose.position();
        follower.perceive(&mut self.tracker, p, self.env_dt, true);
        let (route, progress) = (follower.route(), follower.progress());
        let (aim, _) = route.ahead(progress, c.lookahead);
        let preferred = (aim - pos).normalize_or_zero() * self.limits.linear;
        let velocity = body_to_world(p.pose.theta, p.velocity.linear());
        let radius = self.radius + c.margin;
        let robot = Agent {
            position: dv(pos),
            velocity: dv(velocity),
            radius,
            avoidance_responsibility: 1.0,
        };
        let range = c.neighbour_range;
        let neighbours: Vec<Cow<Agent>> = self
            .tracker
            .tracks()
            .iter()
            .filter(|t| t.missed <= 2 && (t.position - pos).length() - t.radius < range)
            .map(|t| {
                let v = if t.confirmed() {
                    t.velocity
                } else {
                    Vec2::ZERO
                };
                Cow::Owned(Agent {
                    position: dv(t.position),
                    velocity: dv(v),
                    radius: t.radius + c.mover_margin,
                    // The movers do not avoid the robot: it takes the whole share.
                    avoidance_responsibility: 0.0,
                })
            })
            .collect();
        let obstacles: Vec<Cow<Obstacle>> = self
            .solids
            .iter()
            .filter(|s| (s.center - pos).length() - s.radius < range)
            .map(|s| Cow::Borrowed(&s.obstacle))
            .chain(self.walls.iter().map(Cow::Borrowed))
            .collect();
        let options = AvoidanceOptions {
            obstacle_margin: radius,
            time_horizon: c.time_horizon,
            obstacle_time_horizon: c.obstacle_time_horizon,
        };
        let v = robot.compute_avoiding_velocity(
            &neighbours,
            &obstacles,
            dv(preferred),
            self.limits.linear,
            self.env_dt,
            &options,
        );
        let heading = Vec2::from_angle(route.heading_ahead(progress, 1.0));
        omni_command(
            &p.pose,
            Vec2::new(v.x, v.y),
            heading,
            c.yaw_gain,
            self.limits.angular,
        )
    }
}
