//! The experiment commands' flags and the project's default folders, which the other
//! commands (evaluate, demo, train, bench-training) resolve their paths against too.

use crate::runner::ActionsArg;
use omninav_agent::Backend;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileName {
    /// Seconds: checks the pipeline (tests, CI).
    Smoke,
    /// Minutes per experiment on 2 cores.
    Quick,
    /// The paper's budgets (hours).
    Paper,
}

/// Flags every experiment command takes.
#[derive(Clone, Debug, clap::Args)]
pub struct ExperimentArgs {
    /// Budget profile: configs/experiments/<profile>.ron.
    #[arg(long, value_enum, default_value = "quick")]
    pub profile: ProfileName,
    /// A profile file of your own instead; outputs are named after its file stem.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Training seeds per learned policy (overrides the profile's `seeds`).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Results root: <out>/<experiment>/<profile>/ and <out>/policies/<profile>/
    /// [default: the workspace's results/, whatever the current directory].
    #[arg(long, default_value_os_t = default_results())]
    pub out: PathBuf,
    /// CPU backend for the policies: flex (default) or ndarray (needs `--features ndarray`).
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// Train the policies again even when complete ones exist.
    #[arg(long)]
    pub retrain: bool,
    /// Rewrite an experiment's figures, tables and report even when its folder is
    /// complete (evaluations whose inputs are unchanged still come from work/).
    #[arg(long)]
    pub force: bool,
    /// Evaluation threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Score the learned policies with their mean action or with sampled actions
    /// (overrides the profile's `policy_actions`). Sampled results go to
    /// `<out>/<experiment>/<profile>-sampled/`; the policies are the same.
    #[arg(long, value_enum)]
    pub actions: Option<ActionsArg>,
}

/// The project's root folder, wherever the command runs from.
pub fn repo_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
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
