//! Scenarios as data: a fixed layout, or a generator config plus a seed (SPEC §5).
//!
//! Everything here is plain data and the rules it must obey; nothing needs a built
//! [`World`](crate::World), which is made from a [`Scenario`]. Whether the robot's
//! footprint fits a layout does need one, so those checks live above both, in
//! `crate::fit`.
//!
//! - [`bounds`]: the map rectangle;
//! - [`fixed`]: one concrete layout and its validation;
//! - [`generator`]: the generator's config, as a config file writes it, and its
//!   validation;
//! - [`layouts`]: the trap or dead-end corridor laid across the first leg;
//! - [`structures`]: walls with doorways and rooms joined by doors;
//! - [`placement`]: drawing a scenario from the generator and a seed.

mod bounds;
mod fixed;
mod generator;
mod layouts;
mod placement;
mod structures;

pub use bounds::Bounds;
pub use fixed::Scenario;
pub use generator::{
    CorridorGen, Heading, Layout, MoverGen, Placement, ScenarioGenerator, Span, StaticGen,
    StaticKind, TargetGen, TrapGen, TrapStart, TrapTarget,
};
pub use layouts::segment_hits;
pub use structures::{DoorwayGen, RoomsGen};

use thiserror::Error;

/// Why a scenario or a generator config is unusable.
#[derive(Debug, Error, PartialEq)]
pub enum ScenarioError {
    #[error("{field}: {rule}")]
    Invalid { field: String, rule: String },
    #[error(
        "could not place {what} after {tries} tries; loosen the generator's clearances or lower its counts"
    )]
    Placement { what: String, tries: u32 },
}

pub(crate) fn invalid(field: impl Into<String>, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        rule: rule.into(),
    }
}

fn check_positive(field: &str, v: f32) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}
