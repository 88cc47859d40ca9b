//! Classical baselines for omninav, driven by the same harness as the learned policies
//! (`omninav_env::harness::Controller`) and under the same physical limits.
//!
//! This crate owns:
//! - [`Apf`]: an artificial potential field (attraction to the target, repulsion from
//!   LiDAR hit points), the paper's k_att 1.0 and k_rep 60.0;
//! - [`AStar`]: A* on a 1 m occupancy grid of the static map inflated by 1.5 m
//!   (8-connected, octile heuristic, binary heap, no corner cutting), planned once per
//!   target, tracked by omnidirectional pure pursuit with a 2 m waypoint switch;
//! - [`Dwa`]: an omnidirectional dynamic window: 7 samples per axis of (v_x, v_y, v_ω)
//!   within the acceleration limits, 2 s rollouts at 0.1 s scored on goal distance,
//!   clearance to the current scan points and speed;
//! - beyond the paper (issue 27): [`Mppi`], MPPI-Omni after Nav2's MPPI controller with a
//!   critic on the movers as the scan shows them ([`MoverTracker`], re-exported from
//!   `omninav-env`, whose navigator observation reads the same tracker);
//!   [`Orca`], ORCA (by `dodgy_2d`) against the tracked movers and the static parts,
//!   along the same route ([`Route`]).
//!
//! It re-exports [`DistanceMap`], [`GlobalPlanner`] and [`PlanError`] from `omninav-plan`,
//! where the fine-grid global planner lives (also behind [`AStar`] when its `fine` field is
//! set), so that the environment's waypoint goal plans on the same planner.
//!
//! Architecture invariant: baselines never read the true state of moving obstacles.
//! They see what `EpisodeBrief` and `Percept` give: the static map in advance, the scan,
//! their own pose and velocity, the targets.

mod apf;
mod astar;
mod command;
mod dwa;
mod mppi;
mod orca;
mod route;

pub use apf::{Apf, ApfConfig};
pub use astar::{AStar, AStarConfig, Grid, plan};
pub use dwa::{Dwa, DwaConfig};
pub use mppi::{MoverModel, Mppi, MppiConfig};
pub use omninav_env::tracker::{Detection, MoverTracker, Track, TrackerConfig};
pub use omninav_plan::{DistanceMap, GlobalConfig, GlobalPlanner, PlanError};
pub use orca::{Orca, OrcaConfig};
pub use route::{Follower, ReplanConfig, Route};
