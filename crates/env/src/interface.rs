//! The Gymnasium-style interface every environment here implements: [`Env`] (reset and
//! step), [`Snapshot`] (save and restore a whole environment, for exact resume), the
//! [`Step`] they return and the [`EnvError`]s a caller can see. The agent drives
//! environments through these alone.

use crate::validate::ConfigError;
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
