//! The checkpoint folder: its file names, the errors of reading and writing it, and
//! which folder holds the newest complete save.
//!
//! Apart from the trainer so that the controller, which only reads checkpoints, does not
//! depend on the training loop.

use omninav_env::EnvError;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The run's state (config, counters, RNG, normaliser, environments) in a checkpoint.
pub const STATE_FILE: &str = "state.json";
/// The burn module's weights in a checkpoint.
pub const MODEL_FILE: &str = "model.bpk";
/// The optimiser's state in a checkpoint folder.
pub const ADAM_FILE: &str = "adam.bin";

#[derive(Debug, Error)]
pub enum TrainError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("{path}: {message}")]
    Checkpoint { path: PathBuf, message: String },
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The update was abandoned; the trainer kept its parameters and optimiser state
    /// from before it (and the last checkpoint is untouched).
    #[error(
        "update {update}: {quantity} became {value} at minibatch {minibatch}; kept the parameters from before the update"
    )]
    Numerical {
        update: usize,
        quantity: &'static str,
        value: f32,
        minibatch: usize,
    },
}

pub(crate) fn ck_err(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Checkpoint {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The folder holding the newest complete checkpoint saved as `dir`: `dir` itself, or
/// the previous checkpoint if a save was interrupted between its two renames.
pub fn checkpoint_to_read(dir: &Path) -> PathBuf {
    if dir.join(STATE_FILE).exists() {
        return dir.to_path_buf();
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let previous = dir.with_file_name(format!(".{name}.previous"));
    if previous.join(STATE_FILE).exists() {
        previous
    } else {
        dir.to_path_buf()
    }
}
