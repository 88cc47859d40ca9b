//! One module per experiment, each with its profile section, its scoring, its
//! verdicts and its report. A study imports the shared modules of the crate, never
//! another study: what two studies need is moved down to a shared module, or to the
//! lower crate that owns the data (environment edits are methods of
//! `omninav_env::OmniWheelConfig`).

pub mod ablation;
pub mod compare;
pub mod dynamic;
pub mod generalise;
pub mod memory;
pub mod protocol;
pub mod regime;
pub mod sweep;
