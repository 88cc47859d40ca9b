//! Moving obstacles as the scan shows them: scan points that the static map does not
//! explain are clustered, each cluster fitted with a circle, associated with the tracks
//! of earlier steps and filtered with a constant-velocity Kalman filter.
//!
//! The classical planners that predict movers (MPPI, ORCA in `omninav-baselines`) and the
//! navigator's mover features ([`crate::observation::TrackedMovers`]) read the movers from
//! here, never from the environment's true mover states: a learned policy and a planner
//! see the same movers, with the same misses and errors. It lives in the environment
//! crate, below both, for that reason.

use glam::Vec2;
use omninav_plan::DistanceMap;
use serde::{Deserialize, Serialize};

/// Tracker parameters (ours).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// A scan point farther than this from every static obstacle and wall is a mover's (m).
    pub static_gap: f32,
    /// Consecutive mover points nearer than this belong to one cluster (m).
    pub cluster_gap: f32,
    /// Clusters with fewer points are dropped (noise, an edge grazed).
    pub min_points: usize,
    /// A cluster farther than this from a track's prediction starts a new track (m).
    pub gate: f32,
    /// Process noise: the movers' acceleration, white (m/s²).
    pub accel_noise: f32,
    /// Measurement noise of a fitted centre (m).
    pub measurement_noise: f32,
    /// Steps a track lives on unseen (occluded, out of range) before it is dropped.
    pub max_missed: u32,
    /// The radius assumed when a cluster's arc is too short for a circle fit (m).
    pub default_radius: f32,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            static_gap: 0.25,
            cluster_gap: 0.6,
            min_points: 3,
            gate: 1.5,
            accel_noise: 3.0,
            measurement_noise: 0.03,
            max_missed: 5,
            default_radius: 1.0,
        }
    }
}

/// One tracked mover: a disc with a velocity. Both axes share one covariance, since
/// the model and the measurement treat them alike.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    pub id: u32,
    pub position: Vec2,
    pub velocity: Vec2,
    pub radius: f32,
    /// Steps it was seen, and steps since it was last seen.
    pub hits: u32,
    pub missed: u32,
    /// Per-axis covariance of (position, velocity): [p_pp, p_pv, p_vv].
    cov: [f32; 3],
}

impl Track {
    /// Seen three times at least, so its velocity comes from motion, not from the prior.
    pub fn confirmed(&self) -> bool {
        self.hits >= 3
    }

    /// Where it will be `t` seconds on, at constant velocity.
    pub fn predict(&self, t: f32) -> Vec2 {
        self.position + self.velocity * t
    }
}

/// One cluster of mover points, fitted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    pub centre: Vec2,
    pub radius: f32,
    pub points: usize,
}

/// Least-squares circle through `pts` (Kåsa's algebraic fit), if well posed.
fn fit_circle(pts: &[Vec2]) -> Option<(Vec2, f32)> {
    let n = pts.len() as f64;
    let mean = pts.iter().fold(glam::DVec2::ZERO, |a, p| a + p.as_dvec2()) / n;
    let (mut suu, mut svv, mut suv, mut suuu, mut svvv, mut suvv, mut svuu) =
        (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for p in pts {
        let d = p.as_dvec2() - mean;
        let (u, v) = (d.x, d.y);
        suu += u * u;
        svv += v * v;
        suv += u * v;
        suuu += u * u * u;
        svvv += v * v * v;
        suvv += u * v * v;
        svuu += v * u * u;
    }
    let det = suu * svv - suv * suv;
    if det.abs() < 1e-9 * (suu + svv).powi(2).max(1e-12) {
        return None;
    }
    let (bu, bv) = (0.5 * (suuu + suvv), 0.5 * (svvv + svuu));
    let uc = (bu * svv - bv * suv) / det;
    let vc = (bv * suu - bu * suv) / det;
    let r = (uc * uc + vc * vc + (suu + svv) / n).sqrt();
    Some(((mean + glam::DVec2::new(uc, vc)).as_vec2(), r as f32))
}

/// Moving obstacles tracked from the scan. Serialisable whole, so that an environment's
/// snapshot carries its tracker.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MoverTracker {
    pub config: TrackerConfig,
    tracks: Vec<Track>,
    next_id: u32,
}

impl MoverTracker {
    pub fn new(config: TrackerConfig) -> Self {
        Self {
            config,
            tracks: Vec::new(),
            next_id: 0,
        }
    }

    /// Forgets every track (a new episode).
    pub fn reset(&mut self) {
        self.tracks.clear();
        self.next_id = 0;
    }

    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The clusters of scan points (in beam order, world frame) that `map` does not
    /// explain, seen from `origin`.
    pub fn detect(&self, points: &[Vec2], origin: Vec2, map: &DistanceMap) -> Vec<Detection> {
        let c = &self.config;
        let mover: Vec<bool> = points
            .iter()
            .map(|p| map.distance(*p) > c.static_gap)
            .collect();
        let mut clusters: Vec<Vec<Vec2>> = Vec::new();
        let mut current: Vec<Vec2> = Vec::new();
        for (p, &m) in points.iter().zip(&mover) {
            let joins = current
                .last()
                .is_some_and(|q: &Vec2| (*q - *p).length() < c.cluster_gap);
            if m && joins {
                current.push(*p);
                continue;
            }
            if !current.is_empty() {
                clusters.push(std::mem::take(&mut current));
            }
            if m {
                current.push(*p);
            }
        }
        if !current.is_empty() {
            clusters.push(current);
        }
        // The scan is a ring: a cluster cut by the ring's seam is one cluster.
        if clusters.len() > 1 {
            let (first, last) = (clusters[0][0], *clusters.last().unwrap().last().unwrap());
            if (first - last).length() < c.cluster_gap && mover[0] && *mover.last().unwrap() {
                let head = clusters.remove(0);
                clusters.last_mut().unwrap().extend(head);
            }
        }
        let mut out = Vec::new();
        for k in clusters.iter().filter(|k| k.len() >= c.min_points) {
            self.fit_or_split(k, origin, 2, &mut out);
        }
        out
    }

    /// A circle through `k` if one fits it; else, two movers side by side (they pass
    /// through each other), the halves fitted apart, `depth` times at most; else the
    /// centroid pushed back by a default radius.
    fn fit_or_split(&self, k: &[Vec2], origin: Vec2, depth: u32, out: &mut Vec<Detection>) {
        let c = &self.config;
        let centroid = k.iter().copied().sum::<Vec2>() / k.len() as f32;
        let away = (centroid - origin).normalize_or_zero();
        // Trust a fit whose points lie on its circle at a plausible radius, with its
        // centre behind the points seen from the sensor (or around the sensor, when a
        // mover has run over the robot).
        let fitted = fit_circle(k).filter(|(centre, r)| {
            let residual = (k
                .iter()
                .map(|p| ((*p - *centre).length() - r).powi(2))
                .sum::<f32>()
                / k.len() as f32)
                .sqrt();
            let around = (*centre - origin).length() < *r;
            *r > 0.1
                && *r < 5.0
                && residual < 0.01 + 0.005 * r
                && (around || (*centre - centroid).dot(away) > 0.0)
        });
        match fitted {
            Some((centre, radius)) => out.push(Detection {
                centre,
                radius,
                points: k.len(),
            }),
            None if depth > 0 && k.len() >= 2 * c.min_points => {
                let (a, b) = k.split_at(k.len() / 2);
                self.fit_or_split(a, origin, depth - 1, out);
                self.fit_or_split(b, origin, depth - 1, out);
            }
            None => out.push(Detection {
                centre: centroid + away * c.default_radius,
                radius: c.default_radius,
                points: k.len(),
            }),
        }
    }

    /// One step: predicts every track `dt` on, associates this scan's detections with
    /// them (nearest first, within the gate), corrects the matched ones, starts tracks
    /// for the rest and drops tracks unseen for too long.
    pub fn update(
        &mut self,
        points: &[Vec2],
        origin: Vec2,
        map: &DistanceMap,
        dt: f32,
    ) -> &[Track] {
        let dets = self.detect(points, origin, map);
        let c = self.config;
        let q = c.accel_noise * c.accel_noise;
        for t in &mut self.tracks {
            t.position += t.velocity * dt;
            let [pp, pv, vv] = t.cov;
            // F = [1 dt; 0 1], Q from white acceleration.
            t.cov = [
                pp + 2.0 * dt * pv + dt * dt * vv + q * dt.powi(4) / 4.0,
                pv + dt * vv + q * dt.powi(3) / 2.0,
                vv + q * dt * dt,
            ];
        }
        let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
        for (ti, t) in self.tracks.iter().enumerate() {
            for (di, d) in dets.iter().enumerate() {
                let e = (t.position - d.centre).length();
                if e < c.gate {
                    pairs.push((e, ti, di));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let (mut track_used, mut det_used) =
            (vec![false; self.tracks.len()], vec![false; dets.len()]);
        let r = c.measurement_noise * c.measurement_noise;
        for (_, ti, di) in pairs {
            if track_used[ti] || det_used[di] {
                continue;
            }
            track_used[ti] = true;
            det_used[di] = true;
            let (t, d) = (&mut self.tracks[ti], &dets[di]);
            let [pp, pv, vv] = t.cov;
            let s = pp + r;
            let (kp, kv) = (pp / s, pv / s);
            let innov = d.centre - t.position;
            t.position += innov * kp;
            t.velocity += innov * kv;
            t.cov = [(1.0 - kp) * pp, (1.0 - kp) * pv, vv - kv * pv];
            t.radius += 0.3 * (d.radius - t.radius);
            t.hits += 1;
            t.missed = 0;
        }
        for (ti, t) in self.tracks.iter_mut().enumerate() {
            if !track_used[ti] {
                t.missed += 1;
            }
        }
        self.tracks.retain(|t| t.missed <= c.max_missed);
        for (di, d) in dets.iter().enumerate() {
            if !det_used[di] {
                self.tracks.push(Track {
                    id: self.next_id,
                    position: d.centre,
                    velocity: Vec2::ZERO,
                    radius: d.radius,
                    hits: 1,
                    missed: 0,
                    // Unknown velocity: up to a few m/s.
                    cov: [r, 0.0, 9.0],
                });
                self.next_id += 1;
            }
        }
        &self.tracks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_fit_recovers_an_arc_centre() {
        let (c, r) = (Vec2::new(3.0, -2.0), 1.7);
        let pts: Vec<Vec2> = (0..12)
            .map(|k| c + Vec2::from_angle(2.5 + 0.08 * k as f32) * r)
            .collect();
        let (fc, fr) = fit_circle(&pts).unwrap();
        assert!(
            (fc - c).length() < 1e-3 && (fr - r).abs() < 1e-3,
            "{fc} {fr}"
        );
        assert!(fit_circle(&[Vec2::ZERO, Vec2::X, Vec2::X * 2.0]).is_none());
    }
}
