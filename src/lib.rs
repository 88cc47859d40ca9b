//! omninav: learned and classical navigation for X-type Mecanum robots among moving
//! obstacles, reproducing An, Yang and Kong (Machines 2026, 14(4), 382).
//!
//! This facade re-exports the layers so that a user can depend on one crate:
//! [`kinematics`] ← [`world`] ← [`env`] ← [`agent`], [`baselines`]. It owns no code of its own apart from the
//! workspace-level integration tests in `tests/`.

pub use omninav_agent as agent;
pub use omninav_baselines as baselines;
pub use omninav_env as env;
pub use omninav_kinematics as kinematics;
pub use omninav_world as world;

/// The repository's `configs/` folder, for tests and examples run from a checkout.
pub fn configs_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs")
}

/// The README's code blocks are compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
