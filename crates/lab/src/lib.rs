//! The experiments library: the paper's experiments and the studies beyond it, as code a
//! researcher can call, change and extend; `xtask` is the command line over it.
//!
//! It owns what an experiment is: a profile (`configs/experiments/<profile>.ron`) and
//! its sections, training or reusing the learned policies under
//! `<out>/policies/<profile>/`, naming every planner as data ([`Planner`]) and scoring
//! it through the one harness (`omninav_env::harness::evaluate`) on the same seeded
//! episodes, the statistics and the verdicts on the paper's claims, and the results
//! folder `<out>/<experiment>/<profile>/` (CSV, figures, `report.md` and, last, so that
//! its presence means the folder is complete, `summary.json`).
//!
//! It does not own any simulation, learning or planning (the crates below do), the
//! figures' drawing (`omninav-plot`), or the terminal: progress and messages go through
//! [`Progress`], which the command line implements.
//!
//! Work is kept, not redone: a policy whose checkpoint is complete and whose config is
//! unchanged is reused (a partial one is resumed), each evaluation's records are cached
//! under `work/` keyed by everything they depend on (planner, model-file hash, resolved
//! environment config, seeds), and an experiment whose summary.json records the same
//! inputs and whose files all exist is skipped.
//!
//! Layout: the shared machinery is one concern to a module ([`ctx`], [`settings`],
//! [`policies`], [`planner`], [`episodes`], [`stats`], [`report`], [`replays`],
//! [`train`], and [`imitation`]: a teacher's demonstrations for cloning); each
//! study lives in `studies/` with its profile section beside it, and imports only the
//! shared modules, never another study; [`profile`] alone knows every study.

mod cache;
pub mod ctx;
pub mod curves;
pub mod episodes;
pub mod files;
pub mod imitation;
pub mod markdown;
pub mod options;
pub mod planner;
pub mod policies;
pub mod profile;
pub mod progress;
pub mod replays;
pub mod report;
pub mod settings;
pub mod stats;
pub mod studies;
pub mod train;
pub mod units;

pub use ctx::Ctx;
pub use options::{
    ProfileName, RunOptions, configs_dir, default_jobs, default_results, repo_root, shown,
};
pub use planner::{Planner, PolicyRef};
pub use profile::{Experiment, Lab, Profile};
pub use progress::{Progress, Quiet, Task};
