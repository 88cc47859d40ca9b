//! The checkpoint folder: its file names, what its `state.json` holds
//! ([`CheckpointState`], [`read_state`]), the errors of reading and writing it, and which
//! folder holds the newest complete save.
//!
//! Apart from the trainer so that the controller, which only reads checkpoints, does not
//! depend on the training loop.

use crate::config::TrainConfig;
use crate::normalize::{ObsNormalizer, RewardScaler};
use omninav_env::EnvError;
use rand_chacha::ChaCha8Rng;
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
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
    /// Demonstrations that do not fit the run, or cloning asked of a run without it.
    #[error("imitation: {0}")]
    Imitation(String),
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

/// What `state.json` holds: everything of a run besides the network's and the
/// optimiser's files. The trainer writes it and resumes from it; studies read it with
/// [`read_state`], which leaves the environments' state `envs` unread (`S` =
/// [`IgnoredAny`]), so that a study names these fields and a renamed one fails to compile.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckpointState<S = IgnoredAny> {
    /// The run's config, as resolved when it started (a resumed run keeps it).
    pub config: TrainConfig,
    /// Environment steps taken.
    pub steps: u64,
    /// PPO updates done.
    pub updates: usize,
    /// Episodes finished.
    pub episodes: u64,
    /// The trainer's generator (action noise, minibatch order), where it stopped.
    pub rng: ChaCha8Rng,
    /// The running observation statistics (mean, var, count) and whether they are used.
    pub obs_norm: ObsNormalizer,
    pub reward_scaler: RewardScaler,
    /// Every environment's recurrent state, `[N, S]` (empty for an MLP).
    pub hidden: Vec<f32>,
    /// Whether each environment's next observation starts an episode.
    pub starts: Vec<bool>,
    /// The raw return so far of each environment's running episode.
    pub episode_returns: Vec<f64>,
    /// `(raw return, success)` of the last `stats_window` episodes.
    pub recent: VecDeque<(f32, bool)>,
    /// The demonstrations PPO's loss holds, where it holds some
    /// ([`crate::ImitationConfig::ppo_coef`]; [`crate::imitation::DemoTerm`]): a resumed run must be given the same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstrations: Option<DemoFingerprint>,
    pub envs: S,
}

/// Which demonstrations a run's PPO loss holds: enough to refuse others on resume.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DemoFingerprint {
    pub episodes: usize,
    pub steps: usize,
    /// FNV-1a of every episode's seed, observations and commands.
    pub hash: u64,
}

/// The state of the checkpoint in `dir` (the folder itself: pass it through
/// [`checkpoint_to_read`] to fall back on the previous save of an interrupted one).
pub fn read_state(dir: &Path) -> Result<CheckpointState, TrainError> {
    read_state_with(dir)
}

/// [`read_state`] with the environments' state read as `S`.
pub(crate) fn read_state_with<S: DeserializeOwned>(
    dir: &Path,
) -> Result<CheckpointState<S>, TrainError> {
    let path = dir.join(STATE_FILE);
    let text = std::fs::read(&path).map_err(|e| ck_err(&path, e))?;
    serde_json::from_slice(&text).map_err(|e| ck_err(&path, e))
}

pub(crate) fn ck_err(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Checkpoint {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// 64-bit FNV-1a: enough to tell two sets of weights apart, with no dependency.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_extend(FNV_OFFSET, bytes)
}

/// FNV-1a's starting value.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// [`fnv1a`] of everything hashed into `h` so far followed by `bytes`.
pub fn fnv1a_extend(h: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// The name a policy's weights go by in caches and exported models: [`fnv1a`] of its
/// [`MODEL_FILE`], in hex. burn writes a random id per parameter into the file, so the
/// same weights trained twice hash differently.
pub fn model_hash(dir: &Path) -> Result<String, TrainError> {
    let path = dir.join(MODEL_FILE);
    let bytes = std::fs::read(&path).map_err(|e| ck_err(&path, e))?;
    Ok(format!("{:016x}", fnv1a(&bytes)))
}

/// The sibling of `dir` that a save of it goes through: `.<name>.<suffix>`, beside it.
fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "checkpoint".into());
    dir.with_file_name(format!(".{name}.{suffix}"))
}

/// Where a save of `dir` moves the checkpoint it replaces until the new one is in place.
pub fn previous_dir(dir: &Path) -> PathBuf {
    sibling(dir, "previous")
}

/// Where a save of `dir` writes its files before renaming them into place.
pub(crate) fn staging_dir(dir: &Path) -> PathBuf {
    sibling(dir, "writing")
}

/// The folder holding the newest complete checkpoint saved as `dir`: `dir` itself, or
/// the previous checkpoint if a save was interrupted between its two renames.
pub fn checkpoint_to_read(dir: &Path) -> PathBuf {
    if dir.join(STATE_FILE).exists() {
        return dir.to_path_buf();
    }
    let previous = previous_dir(dir);
    if previous.join(STATE_FILE).exists() {
        previous
    } else {
        dir.to_path_buf()
    }
}

/// Deletes the checkpoint saved as `dir` together with what an interrupted save of it
/// leaves beside it (the previous checkpoint and the staging folder), so that no later
/// [`checkpoint_to_read`] of `dir` finds any of them.
pub fn remove_checkpoint(dir: &Path) -> std::io::Result<()> {
    for d in [dir.to_path_buf(), previous_dir(dir), staging_dir(dir)] {
        if d.exists() {
            std::fs::remove_dir_all(&d)?;
        }
    }
    Ok(())
}
