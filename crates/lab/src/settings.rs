//! What every study of a profile shares: the training seeds, the episode seeds, the
//! scoring protocol, the two learned policies' and the classical planners' files, and
//! the grid type the sweeps use. Each study's own section lives beside the study
//! (`studies/`); the whole file is read by [`crate::profile::Profile`].

use omninav_agent::ActionMode;
use omninav_env::config::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Evenly spaced values `from, from + step, …, to` (both ends included).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    pub from: f32,
    pub to: f32,
    pub step: f32,
}

impl Grid {
    /// Whether `v` is one of the grid's values (to 1e-4).
    pub fn contains(&self, v: f32) -> bool {
        self.values().iter().any(|a| (a - v).abs() < 1e-4)
    }

    /// The grid's values, computed from the index so that 0.1-steps do not drift
    /// (0.30000001 would print and compare badly), rounded to 1e-6.
    pub fn values(&self) -> Vec<f32> {
        if self.step <= 0.0 || self.to < self.from {
            return vec![self.from];
        }
        let n = ((self.to - self.from) / self.step + 1e-3).floor() as usize;
        (0..=n)
            .map(|i| {
                let v = self.from as f64 + i as f64 * self.step as f64;
                ((v * 1e6).round() / 1e6) as f32
            })
            .collect()
    }

    pub fn validate(&self, file: &Path, field: &str) -> Result<(), ConfigError> {
        let finite = self.from.is_finite() && self.to.is_finite() && self.step.is_finite();
        if !finite || self.step <= 0.0 || self.to < self.from {
            return Err(ConfigError::invalid(
                file,
                field,
                format!(
                    "needs finite from <= to and step > 0, got from {} to {} step {}",
                    self.from, self.to, self.step
                ),
            ));
        }
        if self.values().len() > 10_000 {
            return Err(ConfigError::invalid(
                file,
                field,
                "more than 10000 grid points",
            ));
        }
        Ok(())
    }
}

/// Training configs of the two learned policies, relative to the profile file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFiles {
    pub ppo: String,
    pub ppo_gru: String,
}

/// Parameter files of the classical planners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineFiles {
    pub apf: String,
    pub astar: String,
    pub dwa: String,
    /// Beyond the paper (issue 27): the classical rivals that follow a fine-grid route
    /// replanned around the tracked movers, scored wherever the paper's planners are
    /// (compare-baselines, generalise). Left out, a study runs as before, with the same
    /// cache keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mppi: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orca: Option<String>,
}

/// The profile's part that is not one study's: what [`crate::ctx::Ctx`] knows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Training seeds per learned policy; tables report mean and spread over them.
    pub seeds: usize,
    /// Episode k of an evaluation uses seed `first_seed + k`, for every planner.
    pub first_seed: u64,
    /// Caps every evaluation episode (the smoke profile's shortcut); `None` keeps each
    /// environment file's own limit.
    pub max_steps: Option<u32>,
    /// How the learned policies are scored: `Mean` (the default) or `Sampled` (seeded per
    /// episode). docs/AGENT.md says why the default is what it is.
    pub policy_actions: ActionMode,
    pub policies: PolicyFiles,
    /// A folder of pretrained policies (`<slug>-seed<k>/`), relative to the profile file.
    pub pretrained: Option<String>,
    pub baselines: BaselineFiles,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_hit_both_ends_without_drift() {
        let taus = Grid {
            from: 0.05,
            to: 0.45,
            step: 0.05,
        }
        .values();
        assert_eq!(taus.len(), 9);
        assert_eq!(taus[5], 0.3);
        assert_eq!(*taus.last().unwrap(), 0.45);
        let speeds = Grid {
            from: 0.0,
            to: 4.0,
            step: 0.1,
        }
        .values();
        assert_eq!(speeds.len(), 41, "the paper's 0.0..4.0 step 0.1");
        assert_eq!(speeds[3], 0.3);
        let mus = Grid {
            from: 0.2,
            to: 0.9,
            step: 0.1,
        }
        .values();
        assert_eq!(mus, vec![0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]);
    }
}
