//! The simulated 2-D LiDAR: beam layout, sector compression and the ray primitives.

use crate::error::WorldError;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::f32::consts::{PI, TAU};

/// LiDAR parameters. Defaults: 360 beams compressed to 36 sectors (our decision,
/// SPEC §2), range 20 m (the paper's Table 1). The real sensor has 1636 beams.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    pub beams: usize,
    pub sectors: usize,
    /// Maximum range in metres; a beam that hits nothing reads this.
    pub range: f32,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            beams: 360,
            sectors: 36,
            range: 20.0,
        }
    }
}

/// A LiDAR with its beam directions precomputed.
///
/// Beam `i` points at body angle `−π + i·2π/N` (counter-clockwise from straight
/// behind), and belongs to sector `⌊i·S/N⌋`, so with 36 sectors sector 18 starts
/// straight ahead.
#[derive(Clone, Debug)]
pub struct Lidar {
    config: LidarConfig,
    body_dirs: Vec<Vec2>,
    sector_of: Vec<u32>,
}

impl Lidar {
    pub fn new(config: LidarConfig) -> Result<Self, WorldError> {
        if config.beams == 0 || config.sectors == 0 || config.sectors > config.beams {
            return Err(WorldError::InvalidLidar(format!(
                "need 0 < sectors <= beams, got {} sectors of {} beams",
                config.sectors, config.beams
            )));
        }
        if !(config.range.is_finite() && config.range > 0.0) {
            return Err(WorldError::InvalidLidar(format!(
                "range must be positive and finite, got {}",
                config.range
            )));
        }
        let n = config.beams;
        let body_dirs = (0..n)
            .map(|i| Vec2::from_angle(Self::angle_of(n, i)))
            .collect();
        let sector_of = (0..n).map(|i| (i * config.sectors / n) as u32).collect();
        Ok(Self {
            config,
            body_dirs,
            sector_of,
        })
    }

    fn angle_of(n: usize, i: usize) -> f32 {
        -PI + i as f32 * TAU / n as f32
    }

    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// Body-frame angle of beam `i`.
    pub fn beam_angle(&self, i: usize) -> f32 {
        Self::angle_of(self.config.beams, i)
    }

    /// Body-frame unit direction of every beam.
    pub fn body_directions(&self) -> &[Vec2] {
        &self.body_dirs
    }

    /// Angular spacing between beams.
    pub fn beam_spacing(&self) -> f32 {
        TAU / self.config.beams as f32
    }

    pub fn sector_of_beam(&self, i: usize) -> usize {
        self.sector_of[i] as usize
    }

    /// An empty scan of the right size.
    pub fn new_scan(&self) -> LidarScan {
        LidarScan {
            ranges: vec![self.config.range; self.config.beams],
            sectors: vec![self.config.range; self.config.sectors],
        }
    }

    /// Fills `scan.sectors` with the minimum range of each sector's beams.
    pub fn compress(&self, scan: &mut LidarScan) {
        scan.sectors.fill(self.config.range);
        for (r, s) in scan.ranges.iter().zip(&self.sector_of) {
            let slot = &mut scan.sectors[*s as usize];
            if *r < *slot {
                *slot = *r;
            }
        }
    }
}

/// One LiDAR reading: every beam's range and the per-sector minima.
#[derive(Clone, Debug, PartialEq)]
pub struct LidarScan {
    pub ranges: Vec<f32>,
    pub sectors: Vec<f32>,
}

impl LidarScan {
    /// World coordinates of the beams that hit something (range below the maximum),
    /// for a sensor at `origin` with heading `theta`.
    pub fn hit_points(&self, lidar: &Lidar, origin: Vec2, theta: f32) -> Vec<Vec2> {
        let rot = Vec2::from_angle(theta);
        self.ranges
            .iter()
            .zip(lidar.body_directions())
            .filter(|(r, _)| **r < lidar.config.range)
            .map(|(r, d)| origin + rot.rotate(*d) * *r)
            .collect()
    }
}

/// Distance along a unit ray from `p` inside an axis-aligned box to the box boundary.
/// Written without branches (selects and one division per axis) so the beam loop
/// vectorises; a zero direction component gives +∞ (or NaN, which `min` skips).
#[inline]
pub(crate) fn ray_to_walls(p: Vec2, d: Vec2, min: Vec2, max: Vec2) -> f32 {
    let gap_x = if d.x >= 0.0 { max.x - p.x } else { p.x - min.x };
    let gap_y = if d.y >= 0.0 { max.y - p.y } else { p.y - min.y };
    let t = (gap_x / d.x.abs()).min(gap_y / d.y.abs());
    t.max(0.0)
}

/// First hit of a unit ray from `p` with a solid disc of radius² `r2`, if any.
/// `oc = c − p` and `c2 = |oc|² − r²` are passed in because the caller reuses them
/// across beams. The discriminant is formed as `r² − h²`, `h` the distance from the
/// centre to the ray's line, which keeps grazing beams accurate in f32 (the textbook
/// `b² − c2` cancels two large numbers there).
#[inline]
pub(crate) fn ray_to_disc(oc: Vec2, r2: f32, c2: f32, d: Vec2) -> Option<f32> {
    let b = d.dot(oc);
    let h = oc - d * b;
    let disc = r2 - h.length_squared();
    if disc < 0.0 {
        return None;
    }
    let t = b - disc.sqrt();
    if t >= 0.0 {
        Some(t)
    } else if c2 <= 0.0 {
        Some(0.0)
    } else {
        None
    }
}

/// The inclusive beam-index window (possibly wrapping past N) whose beams can hit a
/// circle seen at relative bearing `rel` (radians, body frame) with angular half-width
/// `half`. Returns `None` when every beam must be tested.
#[inline]
pub(crate) fn beam_window(lidar: &Lidar, rel: f32, half: f32) -> Option<(i64, i64)> {
    if half >= PI / 2.0 {
        return None;
    }
    let step = lidar.beam_spacing();
    // One beam of margin on each side absorbs rounding in the angle arithmetic; the
    // exact test per beam rejects the extra ones.
    let lo = ((rel - half + PI) / step).ceil() as i64 - 1;
    let hi = ((rel + half + PI) / step).floor() as i64 + 1;
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sectors_take_the_minimum_of_their_beams() {
        let lidar = Lidar::new(LidarConfig {
            beams: 8,
            sectors: 4,
            range: 10.0,
        })
        .unwrap();
        let mut scan = lidar.new_scan();
        scan.ranges = vec![5.0, 3.0, 10.0, 10.0, 1.0, 9.0, 10.0, 2.0];
        lidar.compress(&mut scan);
        assert_eq!(scan.sectors, vec![3.0, 10.0, 1.0, 2.0]);
    }

    #[test]
    fn sector_assignment_works_for_uneven_counts() {
        let lidar = Lidar::new(LidarConfig {
            beams: 1636,
            sectors: 36,
            range: 20.0,
        })
        .unwrap();
        let mut counts = [0usize; 36];
        for i in 0..1636 {
            counts[lidar.sector_of_beam(i)] += 1;
        }
        assert!(counts.iter().all(|c| *c == 45 || *c == 46), "{counts:?}");
    }

    #[test]
    fn bad_configs_are_errors() {
        for cfg in [
            LidarConfig {
                beams: 0,
                ..Default::default()
            },
            LidarConfig {
                sectors: 400,
                ..Default::default()
            },
            LidarConfig {
                range: -1.0,
                ..Default::default()
            },
        ] {
            assert!(Lidar::new(cfg).is_err());
        }
    }

    #[test]
    fn beam_18_of_36_sectors_starts_straight_ahead() {
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        assert!(lidar.beam_angle(180).abs() < 1e-6);
        assert_eq!(lidar.sector_of_beam(180), 18);
    }
}
