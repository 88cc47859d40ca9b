//! The experiment commands' flags, mapped one to one onto [`omninav_lab::RunOptions`].

use omninav_agent::{ActionMode, Backend};
use omninav_lab::{ProfileName, RunOptions, default_results};
use std::path::PathBuf;

/// `--actions`: how the learned policies are scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ActionsArg {
    /// The Gaussian's mean (deterministic; the default protocol).
    Mean,
    /// A sample of the Gaussian per step, seeded by the episode's seed (reproducible).
    Sampled,
}

impl From<ActionsArg> for ActionMode {
    fn from(a: ActionsArg) -> Self {
        match a {
            ActionsArg::Mean => ActionMode::Mean,
            ActionsArg::Sampled => ActionMode::Sampled,
        }
    }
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
    /// Only assemble the outputs from trained policies and cached evaluations (those
    /// `cargo xtask run-unit` made on a cluster); anything missing is an error, nothing
    /// is trained or evaluated.
    #[arg(long)]
    pub assemble: bool,
    /// Train every policy here instead of reusing the profile's shipped pretrained ones
    /// (a complete policy in `<out>/policies/` is still reused).
    #[arg(long)]
    pub no_pretrained: bool,
}

impl ExperimentArgs {
    pub fn options(&self) -> RunOptions {
        RunOptions {
            profile: self.profile,
            config: self.config.clone(),
            seeds: self.seeds,
            out: self.out.clone(),
            backend: self.backend,
            retrain: self.retrain,
            force: self.force,
            jobs: self.jobs,
            actions: self.actions.map(Into::into),
            assemble: self.assemble,
            no_pretrained: self.no_pretrained,
        }
    }
}
