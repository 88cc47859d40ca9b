//! How an experiment run is set up, and the project's default folders, which the
//! command line's other commands (evaluate, demo, train, bench-training) resolve their
//! paths against too.

use omninav_agent::{ActionMode, Backend};
use std::path::{Path, PathBuf};

/// A shipped profile: `configs/experiments/<name>.ron`. With the `clap` feature it is
/// also the command line's `--profile` value, so the two cannot drift apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ProfileName {
    /// Seconds: checks the pipeline (tests, CI).
    Smoke,
    /// Minutes per experiment on 2 cores.
    Quick,
    /// The paper's budgets (hours).
    Paper,
}

/// How an experiment run is set up: which profile, where results go, what to redo.
/// xtask's flags map onto it one to one.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub profile: ProfileName,
    /// A profile file of one's own instead; outputs are named after its file stem.
    pub config: Option<PathBuf>,
    /// Training seeds per learned policy (overrides the profile's `seeds`).
    pub seeds: Option<usize>,
    /// Results root: `<out>/<experiment>/<profile>/` and `<out>/policies/<profile>/`.
    pub out: PathBuf,
    /// CPU backend for the policies.
    pub backend: Backend,
    /// Train the policies again even when complete ones exist.
    pub retrain: bool,
    /// Rewrite an experiment's figures, tables and report even when its folder is
    /// complete (evaluations whose inputs are unchanged still come from work/).
    pub force: bool,
    /// Evaluation threads (default: all cores); results do not depend on it.
    pub jobs: Option<usize>,
    /// How the learned policies are scored (overrides the profile's `policy_actions`).
    pub actions: Option<ActionMode>,
    /// Assemble only: every policy and evaluation must exist already (trained and cached
    /// by `cargo xtask run-unit`); anything missing is an error instead of being computed.
    pub assemble: bool,
    /// Never reuse the profile's shipped pretrained policies: train each one here (a
    /// complete one in `<out>/policies/` is still reused).
    pub no_pretrained: bool,
}

impl RunOptions {
    /// The given profile with every other option at its default.
    pub fn new(profile: ProfileName) -> Self {
        Self {
            profile,
            config: None,
            seeds: None,
            out: default_results(),
            backend: Backend::default(),
            retrain: false,
            force: false,
            jobs: None,
            actions: None,
            assemble: false,
            no_pretrained: false,
        }
    }
}

/// The project's root folder, wherever the command runs from.
pub fn repo_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

/// The default results root: `<workspace>/results`.
pub fn default_results() -> PathBuf {
    repo_root().join("results")
}

/// The project's `configs/` folder.
pub fn configs_dir() -> PathBuf {
    repo_root().join("configs")
}

/// `p` relative to the project root when it lies inside it, so that reports written
/// on one machine read the same on another.
pub fn shown(p: &Path) -> String {
    let abs = p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    abs.strip_prefix(repo_root())
        .map(Path::to_path_buf)
        .unwrap_or(abs)
        .display()
        .to_string()
}

pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
