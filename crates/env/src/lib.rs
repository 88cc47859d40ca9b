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
//! - the scripted go-to-goal reference ([`GoToGoal`]), a harness controller that also
//!   acts from a bare observation.
//!
//! Architecture invariant: env knows nothing of neural networks, optimisers or
//! planners' internals. It turns actions into observations and rewards.

pub mod config;
mod frame_stack;
pub mod harness;
pub mod observation;
mod omniwheel;
pub mod realism;
pub mod reward;
mod scripted;
mod validate;
mod vec_env;

pub use config::{
    ConfigError, EpisodeConfig, EpisodeMode, MixtureEntry, OmniWheelConfig, ScenarioSource,
};
pub use frame_stack::{FrameHistory, FrameStack, FrameStackState};
pub use observation::ObservationConfig;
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

use omninav_world::{ScenarioError, WorldError};
use thiserror::Error;

/// The result of one step, in Gymnasium's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Step<I> {
    pub observation: Vec<f32>,
    pub reward: f32,
    /// The episode reached a terminal state (success or failure): do not bootstrap.
    pub terminated: bool,
    /// The episode was cut by the step limit: bootstrap from `observation`.
    pub truncated: bool,
    pub info: I,
}

/// A Gymnasium-style environment with flat `f32` observations and actions.
pub trait Env {
    type Info: Clone + Send;

    fn observation_dim(&self) -> usize;
    fn action_dim(&self) -> usize;

    /// Starts an episode. `Some(seed)` re-seeds the environment's own RNG stream;
    /// `None` continues it, so consecutive episodes differ but stay reproducible.
    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f32>, Self::Info), EnvError>;

    /// Advances one control period.
    fn step(&mut self, action: &[f32]) -> Result<Step<Self::Info>, EnvError>;
}

/// An environment whose whole state can be saved and restored, so that a training run
/// resumed from a checkpoint continues exactly where it stopped.
pub trait Snapshot {
    type State: serde::Serialize + serde::de::DeserializeOwned + Clone;

    fn snapshot(&self) -> Self::State;

    /// Puts the environment back in a saved state (config and code must be the same).
    fn restore(&mut self, state: Self::State) -> Result<(), EnvError>;
}

/// Errors a caller of an environment can see.
#[derive(Debug, Error)]
pub enum EnvError {
    #[error("action has {got} components, expected {expected}")]
    ActionSize { expected: usize, got: usize },
    #[error("action component {index} is not finite ({value})")]
    NonFiniteAction { index: usize, value: f32 },
    #[error("step called after the episode ended; call reset first")]
    EpisodeOver,
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Config(#[from] ConfigError),
}
