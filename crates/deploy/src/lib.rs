//! Trained omninav policies outside omninav: ONNX export and an ONNX runtime controller.
//!
//! This crate owns:
//! - the exported policy's contract: observation layout and scaling, action units and
//!   limits, dt, recurrent state and when to reset it ([`contract`]), written into the
//!   model's metadata;
//! - the export of a checkpoint's policy (MLP, GRU, LSTM; the observation normaliser
//!   inside the graph) as an ONNX graph written from the engine's own parameters
//!   ([`export`]);
//! - an exported policy run by tract, as a controller of the one harness, and the
//!   engine-against-runtime rollout trace that the parity tests compare ([`runtime`],
//!   [`trace`]).
//!
//! It does not own the policies' arithmetic or their training (`omninav-agent`), the
//! environment or the scoring (`omninav-env`'s harness), nor any experiment.

pub mod contract;
pub mod export;
pub mod runtime;
pub mod trace;

pub use contract::Contract;
pub use export::{ExportError, Exported, export, export_checkpoint};
pub use runtime::{OnnxController, OnnxPolicy};
pub use trace::Trace;
