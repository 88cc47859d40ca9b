//! What the policy's observation shows of the LiDAR and the robot's motion: the paper's
//! full observation by default, or a degraded one for the conditions under which memory
//! should matter (issue 16): a slow LiDAR, a narrower field of view, sector dropout, no
//! velocity terms.
//!
//! Only the observation vector changes. The world, the contacts, the reward and what the
//! harness gives classical planners (`Percept::scan`) stay the true ones.
//!
//! Beyond the paper's observation it can also show the nearest movers as the scan-based
//! tracker sees them ([`TrackedMovers`], issue 31): what MPPI and ORCA plan against,
//! given to a policy that otherwise sees a mover only as a sector's minimum.

use crate::guidance::GoalFeatures;
use crate::tracker::{Track, TrackerConfig};
use crate::validate::{ConfigError, require_non_negative, require_positive};
use glam::Vec2;
use omninav_kinematics::{Pose, world_to_body};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;
use std::path::Path;

/// How the observation is degraded. Every default shows everything at every step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// The LiDAR part is read every `lidar_every` steps (1: every step, counting from the
    /// reset); in between the observation repeats the last reading.
    pub lidar_every: u32,
    /// Field of view centred ahead (degrees): a sector whose centre bearing lies outside
    /// ±fov/2 reads as free (the full range).
    pub fov_deg: f32,
    /// Probability that a sector's reading drops out (reads as free) when the LiDAR is
    /// read, drawn from a stream of the episode's own.
    pub dropout: f32,
    /// Whether the body velocity is observed; off, its three terms read 0 (the length of
    /// the observation stays the same, so one network fits every condition).
    pub velocity: bool,
    /// What the two goal features point at: the current target (the paper's), or a
    /// waypoint of the global path to it ([`GoalFeatures::Waypoint`], issue 31). Left out
    /// of the serialised form when it is the target, so every existing environment (and
    /// the fingerprint of every shipped policy's env.ron) reads and writes as before.
    #[serde(skip_serializing_if = "GoalFeatures::is_target")]
    pub goal: GoalFeatures,
    /// The nearest scan-tracked movers, appended after the velocity terms (issue 31,
    /// ours); none by default, and then left out of the serialised form, so every
    /// existing environment and fingerprint reads and writes as before.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub movers: Option<TrackedMovers>,
}

/// The movers part of the observation: the `count` nearest confirmed tracks of the
/// scan-based tracker ([`crate::tracker::MoverTracker`], the one MPPI and ORCA use), fed
/// the full scan at every step, nearest edge first. Each slot is
/// [`TrackedMovers::SLOT`] numbers, in the body frame:
/// `[present, x ÷ reach, y ÷ reach, v_x ÷ v_lin, v_y ÷ v_lin, clearance ÷ reach]`, the
/// centre relative to the robot, the mover's own velocity (not relative: the robot's is
/// in the velocity terms) over the robot's linear limit, and the distance from the
/// robot's centre to the mover's edge. An empty slot reads `[0, 0, 0, 0, 0, 1]`, as a
/// free sector reads 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackedMovers {
    /// How many movers the observation shows (slots).
    pub count: usize,
    /// Tracks whose edge is farther than this are left out; also the positions' scale (m).
    pub reach: f32,
    pub tracker: TrackerConfig,
}

impl Default for TrackedMovers {
    fn default() -> Self {
        Self {
            count: 3,
            reach: 8.0,
            tracker: TrackerConfig::default(),
        }
    }
}

impl TrackedMovers {
    /// Numbers per mover slot.
    pub const SLOT: usize = 6;

    /// The metres from the robot's centre to the nearest tracked mover's edge, read from
    /// an observation's slots (`slots` starts at the first); None when no mover is tracked.
    pub fn nearest_edge(&self, slots: &[f32]) -> Option<f32> {
        match slots {
            [present, _, _, _, _, clearance, ..] if *present > 0.5 => Some(clearance * self.reach),
            _ => None,
        }
    }

    /// Appends the slots for a robot at `pose` seeing `tracks` to `out`.
    pub fn write(&self, tracks: &[Track], pose: &Pose, linear_limit: f32, out: &mut Vec<f32>) {
        let here = pose.position();
        let mut near: Vec<(f32, u32, Vec2, Vec2)> = tracks
            .iter()
            .filter(|t| t.confirmed())
            .map(|t| {
                let clearance = ((t.position - here).length() - t.radius).max(0.0);
                (clearance, t.id, t.position, t.velocity)
            })
            .filter(|(c, ..)| *c <= self.reach)
            .collect();
        // Ties by id, so that the order never depends on the tracks' storage order.
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for k in 0..self.count {
            match near.get(k) {
                Some(&(clearance, _, centre, velocity)) => {
                    let p = pose.to_body(centre) / self.reach;
                    let v = world_to_body(pose.theta, velocity) / linear_limit;
                    out.extend([1.0, p.x, p.y, v.x, v.y, clearance / self.reach]);
                }
                None => out.extend([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            }
        }
    }
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            lidar_every: 1,
            fov_deg: 360.0,
            dropout: 0.0,
            velocity: true,
            goal: GoalFeatures::Target,
            movers: None,
        }
    }
}

impl ObservationConfig {
    /// Whether the LiDAR part is the plain per-sector minimum at every step.
    pub fn is_full_lidar(&self) -> bool {
        self.lidar_every == 1 && self.fov_deg >= 360.0 && self.dropout == 0.0
    }

    pub(crate) fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        if self.lidar_every == 0 {
            return Err(ConfigError::invalid(
                file,
                "observation.lidar_every",
                "must be at least 1",
            ));
        }
        require_positive(file, "observation.fov_deg", self.fov_deg)?;
        if self.fov_deg > 360.0 {
            return Err(ConfigError::invalid(
                file,
                "observation.fov_deg",
                format!("must be at most 360, got {}", self.fov_deg),
            ));
        }
        require_non_negative(file, "observation.dropout", self.dropout)?;
        if self.dropout >= 1.0 {
            return Err(ConfigError::invalid(
                file,
                "observation.dropout",
                format!("must be below 1, got {}", self.dropout),
            ));
        }
        if let Some(w) = self.goal.waypoint() {
            w.validate()
                .map_err(|e| ConfigError::invalid(file, "observation.goal", e))?;
        }
        if let Some(m) = &self.movers {
            if !(1..=16).contains(&m.count) {
                return Err(ConfigError::invalid(
                    file,
                    "observation.movers.count",
                    format!("must be 1 to 16, got {}", m.count),
                ));
            }
            require_positive(file, "observation.movers.reach", m.reach)?;
            // The tracker reads the true, full scan at every step: under a degraded LiDAR
            // the movers part would see what the sectors do not.
            if !self.is_full_lidar() {
                return Err(ConfigError::invalid(
                    file,
                    "observation.movers",
                    "needs the full LiDAR (lidar_every 1, fov_deg 360, dropout 0)",
                ));
            }
        }
        Ok(())
    }

    /// Which of `sectors` sectors lie in the field of view. Sector `j` spans the beams
    /// from body angle `−π + j·2π/S` (the LiDAR's layout), so its centre is half a sector
    /// further on.
    pub fn visible_sectors(&self, sectors: usize) -> Vec<bool> {
        let half = self.fov_deg.to_radians() / 2.0;
        (0..sectors)
            .map(|j| {
                let centre = -PI + (j as f32 + 0.5) * 2.0 * PI / sectors as f32;
                self.fov_deg >= 360.0 || centre.abs() <= half + 1e-6
            })
            .collect()
    }

    /// The LiDAR part of the observation from the sectors' ranges normalised by the
    /// range (`1.0` is free), written into `seen`: masked outside the field of view,
    /// dropped out at random.
    pub fn read_lidar(
        &self,
        normalised: impl Iterator<Item = f32>,
        visible: &[bool],
        rng: &mut ChaCha8Rng,
        seen: &mut Vec<f32>,
    ) {
        seen.clear();
        for (r, &v) in normalised.zip(visible) {
            // One draw per sector whatever the outcome, so that the stream's position
            // depends only on the step count.
            let dropped = self.dropout > 0.0 && rng.random::<f32>() < self.dropout;
            seen.push(if v && !dropped { r } else { 1.0 });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn field_of_view_keeps_the_sectors_ahead() {
        let c = ObservationConfig {
            fov_deg: 90.0,
            ..Default::default()
        };
        let v = c.visible_sectors(36);
        // 10° sectors centred at −175°, −165°, …, 175°: ±45° (edges included) keeps the
        // ten centred at −45° … 45°, sectors 13 to 22.
        assert_eq!(v.iter().filter(|x| **x).count(), 10);
        assert!(v[13] && v[22] && !v[12] && !v[23] && !v[0] && !v[35]);
        assert!(
            ObservationConfig::default()
                .visible_sectors(36)
                .iter()
                .all(|x| *x)
        );
    }

    #[test]
    fn dropout_blanks_about_its_share_and_is_seeded() {
        let c = ObservationConfig {
            dropout: 0.25,
            ..Default::default()
        };
        let visible = vec![true; 36];
        let mut seen = Vec::new();
        let mut blank = 0;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..1000 {
            c.read_lidar(std::iter::repeat_n(0.5, 36), &visible, &mut rng, &mut seen);
            blank += seen.iter().filter(|r| **r == 1.0).count();
        }
        let share = blank as f64 / 36_000.0;
        assert!((share - 0.25).abs() < 0.01, "{share}");
        let mut again = Vec::new();
        c.read_lidar(
            std::iter::repeat_n(0.5, 36),
            &visible,
            &mut ChaCha8Rng::seed_from_u64(9),
            &mut seen,
        );
        c.read_lidar(
            std::iter::repeat_n(0.5, 36),
            &visible,
            &mut ChaCha8Rng::seed_from_u64(9),
            &mut again,
        );
        assert_eq!(seen, again);
    }

    #[test]
    fn bad_values_name_their_field() {
        let f = Path::new("env.ron");
        let bad = |c: ObservationConfig, field: &str| {
            let e = c.validate(f).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        };
        let d = ObservationConfig::default();
        bad(
            ObservationConfig {
                lidar_every: 0,
                ..d
            },
            "observation.lidar_every",
        );
        bad(
            ObservationConfig {
                fov_deg: 400.0,
                ..d
            },
            "observation.fov_deg",
        );
        bad(
            ObservationConfig { fov_deg: 0.0, ..d },
            "observation.fov_deg",
        );
        bad(
            ObservationConfig { dropout: 1.0, ..d },
            "observation.dropout",
        );
        bad(
            ObservationConfig { dropout: -0.1, ..d },
            "observation.dropout",
        );
        assert!(d.validate(f).is_ok());
    }
}
