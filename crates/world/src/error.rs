//! Why a world cannot be built: the one error type of the geometry below the scenario
//! layer (shapes, the LiDAR, the world), apart so that each of them can name it.

use thiserror::Error;

/// A world that cannot be built as described.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    #[error("invalid shape: {0}")]
    InvalidShape(String),
    #[error("invalid LiDAR configuration: {0}")]
    InvalidLidar(String),
}
