//! Global planning on the static map, below every layer that follows a path.
//!
//! This crate owns:
//! - [`DistanceMap`]: for every cell of a fine grid, the distance to the nearest static
//!   obstacle or map wall;
//! - [`GlobalPlanner`]: A* on that grid, inflated from the footprint (circumradius plus a
//!   margin), each cell costed by its nearness to an obstacle, the path pulled taut;
//! - [`PlanError`]: why no path was found.
//!
//! It sits between the world and the environment so that the environment's waypoint goal
//! (issue 31: a learned navigator that follows a global path) and the classical planners
//! (A* on the fine grid, MPPI, ORCA) plan on one and the same planner.
//!
//! It does not own routes through several targets, progress along them or replanning
//! around tracked movers: the environment's `guidance` and the baselines' `Route` do that,
//! each for what it serves. It knows nothing of episodes, rewards or moving obstacles.

mod costmap;
mod global;
mod plan_error;

pub use costmap::DistanceMap;
pub use global::{GlobalConfig, GlobalPlanner};
pub use plan_error::PlanError;
