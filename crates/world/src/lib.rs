//! The world omninav's robot moves in.
//!
//! This crate owns:
//! - obstacles: static parry2d shapes (discs, rotated boxes, convex polygons, and the
//!   non-convex U/L/V traps built from convex parts) and moving discs in ping-pong
//!   motion ([`ShapeSpec`], [`MoverSpec`]); the map boundary is a wall;
//! - the simulated 2-D LiDAR: beam layout, ray casting and per-sector minimum
//!   compression ([`Lidar`], [`World::scan`]);
//! - footprint queries: clearance to each obstacle, the nearest one, collision;
//! - scenarios as data: a fixed layout ([`Scenario`]) or a seeded generator
//!   ([`ScenarioGenerator`]) that gives the same scenario for the same seed;
//! - whether the robot's footprint fits a scenario or every scenario a generator draws
//!   ([`Scenario::validate_robot`], [`ScenarioGenerator::validate_robot`]).
//!
//! Architecture invariant: the world knows nothing of rewards, goals-as-incentives,
//! episodes or learning. It answers "what is where at time t" and "what does the
//! sensor see", and never reads files (scenario structs are parsed by the caller).

mod error;
mod fit;
mod lidar;
mod mover;
mod scenario;
mod shapes;
mod world;

pub use error::WorldError;
pub use lidar::{Lidar, LidarConfig, LidarScan};
pub use mover::MoverSpec;
pub use scenario::{
    Bounds, CorridorGen, DoorwayGen, Heading, Layout, MoverGen, Placement, RoomsGen, Scenario,
    ScenarioError, ScenarioGenerator, Span, StaticGen, StaticKind, TargetGen, TrapGen, TrapStart,
    TrapTarget, segment_hits,
};
pub use shapes::{ConvexPart, Part, ShapeSpec};
pub use world::{
    ByKind, MoverState, Nearest, ObstacleId, SWEEP_MARGIN, SWEEP_MAX_STEPS, World, disc_clearance,
    wall_clearance,
};
