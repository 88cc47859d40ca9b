//! Running statistics for observation normalisation and reward scaling.

use serde::{Deserialize, Serialize};

/// Running mean and variance per dimension, merged batch by batch (Chan et al.).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl RunningMeanStd {
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            // A tiny prior count keeps the first update from dividing by zero.
            count: 1e-4,
        }
    }

    /// Merges a batch of `rows` (row-major, `dim` columns).
    pub fn update(&mut self, rows: &[f32]) {
        let dim = self.mean.len();
        let n = rows.len() / dim;
        if n == 0 {
            return;
        }
        let mut mean = vec![0.0f64; dim];
        for r in rows.chunks(dim) {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += *v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut var = vec![0.0f64; dim];
        for r in rows.chunks(dim) {
            for ((s, v), m) in var.iter_mut().zip(r).zip(&mean) {
                let d = *v as f64 - m;
                *s += d * d;
            }
        }
        var.iter_mut().for_each(|s| *s /= n as f64);
        let (na, nb) = (self.count, n as f64);
        let total = na + nb;
        for i in 0..dim {
            let delta = mean[i] - self.mean[i];
            let m2 = self.var[i] * na + var[i] * nb + delta * delta * na * nb / total;
            self.mean[i] += delta * nb / total;
            self.var[i] = m2 / total;
        }
        self.count = total;
    }
}

/// `clip((x − μ)/√(σ² + 1e-8), ±clip)` per observation dimension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsNormalizer {
    pub stats: RunningMeanStd,
    pub clip: f32,
    pub enabled: bool,
}

impl ObsNormalizer {
    pub fn new(dim: usize, clip: f32, enabled: bool) -> Self {
        Self {
            stats: RunningMeanStd::new(dim),
            clip,
            enabled,
        }
    }

    /// Normalises `rows` in place.
    pub fn normalize(&self, rows: &mut [f32]) {
        if !self.enabled {
            return;
        }
        let dim = self.stats.mean.len();
        for r in rows.chunks_mut(dim) {
            for ((x, m), v) in r.iter_mut().zip(&self.stats.mean).zip(&self.stats.var) {
                let z = (*x as f64 - m) / (v + 1e-8).sqrt();
                *x = (z as f32).clamp(-self.clip, self.clip);
            }
        }
    }

    pub fn update(&mut self, rows: &[f32]) {
        if self.enabled {
            self.stats.update(rows);
        }
    }
}

/// Scales rewards by the running std of each env's discounted return, clipped
/// (SPEC §9: without it the critic never fits the ±1500 events).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    pub stats: RunningMeanStd,
    /// Discounted return so far, per env.
    pub returns: Vec<f64>,
    pub gamma: f64,
    pub clip: f32,
    pub enabled: bool,
}

impl RewardScaler {
    pub fn new(num_envs: usize, gamma: f32, clip: f32, enabled: bool) -> Self {
        Self {
            stats: RunningMeanStd::new(1),
            returns: vec![0.0; num_envs],
            gamma: gamma as f64,
            clip,
            enabled,
        }
    }

    /// Folds this step's raw rewards into the return statistics and returns the scaled
    /// rewards. `done[i]` ends env i's return after this step.
    pub fn scale(&mut self, rewards: &[f32], done: &[bool]) -> Vec<f32> {
        if !self.enabled {
            return rewards.to_vec();
        }
        let mut batch = Vec::with_capacity(rewards.len());
        for (ret, r) in self.returns.iter_mut().zip(rewards) {
            *ret = *ret * self.gamma + *r as f64;
            batch.push(*ret as f32);
        }
        self.stats.update(&batch);
        for (ret, d) in self.returns.iter_mut().zip(done) {
            if *d {
                *ret = 0.0;
            }
        }
        let std = (self.stats.var[0] + 1e-8).sqrt();
        rewards
            .iter()
            .map(|r| ((*r as f64 / std) as f32).clamp(-self.clip, self.clip))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_match_the_whole_sample() {
        let data: Vec<f32> = (0..200)
            .map(|i| ((i * 37) % 101) as f32 * 0.3 - 7.0)
            .collect();
        let mut s = RunningMeanStd::new(2);
        for chunk in data.chunks(20) {
            s.update(chunk);
        }
        for d in 0..2 {
            let col: Vec<f64> = data.iter().skip(d).step_by(2).map(|v| *v as f64).collect();
            let m = col.iter().sum::<f64>() / col.len() as f64;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / col.len() as f64;
            assert!((s.mean[d] - m).abs() < 1e-3, "{} vs {m}", s.mean[d]);
            assert!((s.var[d] - v).abs() / v < 1e-3);
        }
    }

    #[test]
    fn scaled_rewards_are_bounded_and_keep_sign() {
        let mut s = RewardScaler::new(2, 0.99, 10.0, true);
        let mut last = vec![];
        for t in 0..500 {
            let r = [if t % 50 == 0 { 1500.0 } else { -0.5 }, 1.0];
            last = s.scale(&r, &[t % 100 == 99, false]);
            assert!(last.iter().all(|x| x.abs() <= 10.0));
        }
        assert!(last[0] < 0.0 && last[1] > 0.0);
    }
}
