//! The OmniWheel environment (the paper's OmniWheel-v0) and the Gym-style interface
//! the learners and planners drive.
//!
//! This crate owns:
//! - the [`Env`] trait: `reset(seed) -> (obs, info)` and
//!   `step(action) -> (obs, reward, terminated, truncated, info)`;
//! - [`OmniWheel`]: observation (Eq. 3), actions scaled to the limits and saturated
//!   through the kinematics, the six-term composite reward (Eq. 4–13, Table 5) with
//!   every term reported, multi-target episodes, training and evaluation modes, and the
//!   realism filters (Eq. 20–26) between command and actual velocity;
//! - [`VecEnv`]: N copies with automatic reset, the final observation of each ended
//!   episode kept for bootstrapping, optional parallel stepping with results that do
//!   not depend on the thread count;
//! - the RON configuration loader every layer above uses ([`config`]);
//! - the one harness every planner is scored by ([`harness`]): a `Controller` trait and
//!   `evaluate` over seeded episodes;
//! - what the goal features point at ([`guidance`]): the target, or a look-ahead waypoint
//!   of the global path to it, planned per episode on the static map by `omninav-plan`;
//! - the movers as the scan shows them ([`tracker`]): clustered, fitted and tracked at
//!   constant velocity, for the observation's mover features
//!   ([`observation::TrackedMovers`]) and for the classical planners that predict movers;
//! - the scripted go-to-goal reference ([`GoToGoal`]), a harness controller that also
//!   acts from a bare observation.
//!
//! Architecture invariant: env knows nothing of neural networks, optimisers or
//! planners' internals. It turns actions into observations and rewards.

pub mod config;
mod frame_stack;
pub mod guidance;
pub mod harness;
mod interface;
pub mod observation;
mod omniwheel;
pub mod realism;
pub mod reward;
mod scripted;
pub mod tracker;
mod validate;
mod vec_env;

pub use config::{
    ConfigError, EpisodeConfig, EpisodeMode, FinalTarget, MixtureEntry, OmniWheelConfig,
    ScenarioSource, TimeLimit,
};
pub use frame_stack::{FrameHistory, FrameStack, FrameStackState};
pub use guidance::{GoalFeatures, WaypointConfig};
pub use interface::{Env, EnvError, Snapshot, Step};
pub use observation::{ObservationConfig, TrackedMovers};
pub use omniwheel::{
    ACTION_DIM, Events, ObservationLayout, OmniWheel, OmniWheelState, PHYSICS_STREAM, StepInfo,
};
pub use realism::{LagModel, RealismConfig};
pub use reward::{RewardConfig, RewardTerms};
pub use scripted::GoToGoal;
pub use vec_env::{VecEnv, VecEnvState, derive_seed};
// The environment hands out world types (its scenario, the world, LiDAR scans), so a
// crate built on env alone names them through it rather than declaring the world crate.
pub use omninav_world as world;
