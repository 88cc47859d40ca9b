//! omninav-replay: recorded episodes as one self-contained HTML player.
//!
//! [`html`] turns one seeded scenario and the recorded episodes of any number of
//! planners on it (the harness's [`EpisodeRecord`] and [`TrajectoryStep`]s) into a
//! single `.html` file: the map as inline SVG (bounds, static obstacles, mover lanes,
//! targets), and an embedded JSON document that the inline script plays back — the
//! movers moving, each planner's footprint with heading, trail, LiDAR sector fan and
//! commanded and actual velocity, contacts highlighted, a timeline with play/pause,
//! step, scrub, playback speed and keyboard shortcuts, and plots of the reward terms,
//! clearance and speed with a cursor at the current step. `#step=N` in the URL opens it
//! at step `N`.
//!
//! The file needs no network (no CDN, no fonts, no images) and the same input gives the
//! same bytes: numbers are written at fixed precision and the controllers' timing
//! fields, which differ between runs, are left out. [`read_data`] reads the embedded
//! document back, for tests and for anyone who wants the numbers.
//!
//! This crate owns the page and its data format. It does not run episodes (the lab
//! does, through the one harness) and knows no planner: a track is a name, a record
//! and its steps.

mod data;
mod page;

pub use data::{SCHEMA, outcome};

use omninav_env::OmniWheelConfig;
use omninav_env::harness::{EpisodeRecord, TrajectoryStep};
use omninav_env::world::Scenario;
use thiserror::Error;

/// What every track of a page shares: the scenario of one seed under one config.
#[derive(Clone, Debug)]
pub struct Scene<'a> {
    /// The page's heading, e.g. "Table 6 episode, seed 7".
    pub title: String,
    /// A line under it: where the episode comes from (config file, profile).
    pub subtitle: String,
    pub config: &'a OmniWheelConfig,
    pub scenario: &'a Scenario,
    pub seed: u64,
}

/// One planner's recorded episode on the scene.
#[derive(Clone, Copy, Debug)]
pub struct Track<'a> {
    pub name: &'a str,
    pub record: &'a EpisodeRecord,
    pub steps: &'a [TrajectoryStep],
}

#[derive(Debug, Error)]
pub enum ReplayError {
    #[error("a replay needs at least one track")]
    NoTracks,
    #[error("track {name:?} is episode seed {got}, the scene is seed {expected}")]
    WrongSeed {
        name: String,
        expected: u64,
        got: u64,
    },
    #[error(
        "track {name:?}'s movers differ from the other tracks' at step {step}: the tracks did not run the same scenario"
    )]
    DifferentMovers { name: String, step: usize },
    #[error("track {name:?} has {got} steps recorded but its record says {expected}")]
    StepCount {
        name: String,
        expected: u32,
        got: usize,
    },
    #[error("the lidar config is invalid: {0}")]
    Lidar(String),
}

/// The player page for `tracks` on `scene`.
pub fn html(scene: &Scene, tracks: &[Track]) -> Result<String, ReplayError> {
    let data = data::build(scene, tracks)?;
    Ok(page::render(scene, &data))
}

/// The JSON document embedded in a page written by [`html`], if it holds one.
pub fn read_data(html: &str) -> Option<serde_json::Value> {
    let open = html.find(page::DATA_OPEN)? + page::DATA_OPEN.len();
    let len = html[open..].find("</script>")?;
    serde_json::from_str(&html[open..open + len]).ok()
}
