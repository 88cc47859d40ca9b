//! PPO's loss (Eq. 14–19) on host buffers, with its gradient w.r.t. the action means,
//! log σ and the values worked out by hand.
//!
//! The same loss as [`crate::reference::ppo_loss`] on burn tensors (which the tests compare
//! against): advantages normalised over the whole minibatch, the clipped surrogate, the
//! squared value error and the Gaussian's entropy.

use crate::config::PpoConfig;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// `log N(action | mean, e^{log_std})` summed over the action's dimensions, computed as
/// [`shard_loss`] computes it, so that a rollout's log-probabilities and the first
/// epoch's agree to the bit.
pub fn gaussian_log_prob(mean: &[f32], log_std: &[f32], action: &[f32]) -> f32 {
    let mut quad = 0.0f32;
    for k in 0..log_std.len() {
        let z = (action[k] - mean[k]) * (-log_std[k]).exp();
        quad += z * z;
    }
    let log_std_sum: f32 = log_std.iter().sum();
    -0.5 * quad - log_std_sum - 0.5 * log_std.len() as f32 * LN_2PI as f32
}

/// Normalisation of the advantages over one minibatch: `(A − mean) / (std + 1e-8)`,
/// `std` the sample standard deviation (1 for a single sample).
#[derive(Clone, Copy, Debug)]
pub struct AdvantageScale {
    pub mean: f32,
    pub inv_std: f32,
}

impl AdvantageScale {
    pub fn of(advantages: impl Iterator<Item = f32> + Clone) -> Self {
        let (mut n, mut sum) = (0usize, 0.0f64);
        for a in advantages.clone() {
            n += 1;
            sum += a as f64;
        }
        let mean = sum / n.max(1) as f64;
        let std = if n > 1 {
            let ss: f64 = advantages.map(|a| (a as f64 - mean).powi(2)).sum();
            (ss / (n as f64 - 1.0)).sqrt()
        } else {
            1.0
        };
        Self {
            mean: mean as f32,
            inv_std: (1.0 / (std + 1e-8)) as f32,
        }
    }
}

/// The loss's sums over some samples; added up over shards in a fixed order, then
/// divided by the minibatch size.
#[derive(Clone, Copy, Debug, Default)]
pub struct LossSums {
    pub surrogate: f64,
    pub squared_error: f64,
    pub kl: f64,
    pub clipped: f64,
}

impl LossSums {
    pub fn add(&mut self, o: &LossSums) {
        self.surrogate += o.surrogate;
        self.squared_error += o.squared_error;
        self.kl += o.kl;
        self.clipped += o.clipped;
    }
}

/// One shard's samples and what the loss needs of them.
pub struct LossInput<'a> {
    pub mean: &'a [f32],
    pub value: &'a [f32],
    pub log_std: &'a [f32],
    pub actions: &'a [f32],
    pub old_log_prob: &'a [f32],
    pub advantages: &'a [f32],
    pub returns: &'a [f32],
}

/// The shard's loss sums, and the gradients of the *minibatch* loss (`total` of Eq. 19,
/// `minibatch` samples in all) w.r.t. this shard's means and values, and its share of the
/// gradient w.r.t. log σ (the entropy term is left to the caller: it is not per sample).
pub fn shard_loss(
    input: &LossInput,
    scale: AdvantageScale,
    minibatch: usize,
    cfg: &PpoConfig,
    d_mean: &mut [f32],
    d_value: &mut [f32],
    d_log_std: &mut [f64],
) -> LossSums {
    let a = input.log_std.len();
    let n = input.value.len();
    let inv_n = 1.0 / minibatch as f32;
    let inv_sigma: Vec<f32> = input.log_std.iter().map(|s| (-s).exp()).collect();
    let log_std_sum: f32 = input.log_std.iter().sum();
    let eps = cfg.clip_epsilon;
    let mut sums = LossSums::default();
    let mut z = vec![0.0f32; a];
    for i in 0..n {
        let mut quad = 0.0f32;
        for k in 0..a {
            z[k] = (input.actions[i * a + k] - input.mean[i * a + k]) * inv_sigma[k];
            quad += z[k] * z[k];
        }
        let log_prob = -0.5 * quad - log_std_sum - 0.5 * a as f32 * LN_2PI as f32;
        let adv = (input.advantages[i] - scale.mean) * scale.inv_std;
        let log_ratio = log_prob - input.old_log_prob[i];
        let ratio = log_ratio.exp();
        let unclipped = ratio * adv;
        let clipped = ratio.clamp(1.0 - eps, 1.0 + eps) * adv;
        sums.surrogate += unclipped.min(clipped) as f64;
        sums.kl += ((ratio - 1.0) - log_ratio) as f64;
        if (ratio - 1.0).abs() > eps {
            sums.clipped += 1.0;
        }
        // The minimum takes the unclipped branch (or ties with it, inside the clip range):
        // d(−min)/d log π = −A·r. Otherwise the clipped branch is flat in r.
        let g_log_prob = if unclipped <= clipped {
            -adv * ratio * inv_n
        } else {
            0.0
        };
        for k in 0..a {
            d_mean[i * a + k] = g_log_prob * z[k] * inv_sigma[k];
            d_log_std[k] += (g_log_prob * (z[k] * z[k] - 1.0)) as f64;
        }
        let err = input.value[i] - input.returns[i];
        sums.squared_error += (err * err) as f64;
        d_value[i] = cfg.value_coef * 2.0 * err * inv_n;
    }
    sums
}

/// The terms of Eq. 19 for one minibatch, with the update's diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossTerms {
    /// `−L_CLIP + c1·L_VF − c2·S`.
    pub total: f32,
    /// `−L_CLIP`: the negated clipped surrogate (Eq. 14–15).
    pub policy: f32,
    /// `L_VF`: mean squared error of the value (Eq. 17).
    pub value: f32,
    /// `S`: the policy's entropy (Eq. 18).
    pub entropy: f32,
    /// `mean((r − 1) − log r)`, an estimate of KL(old ‖ new).
    pub approx_kl: f32,
    /// Fraction of samples whose ratio left `[1 − ε, 1 + ε]`.
    pub clip_fraction: f32,
}

/// The minibatch's loss terms from the summed shards.
pub fn totals(sums: &LossSums, log_std: &[f32], minibatch: usize, cfg: &PpoConfig) -> LossTerms {
    let n = minibatch as f64;
    let a = log_std.len() as f64;
    let policy = -sums.surrogate / n;
    let value = sums.squared_error / n;
    let entropy = log_std.iter().map(|s| *s as f64).sum::<f64>() + 0.5 * a * (1.0 + LN_2PI);
    let total = policy + cfg.value_coef as f64 * value - cfg.entropy_coef as f64 * entropy;
    LossTerms {
        total: total as f32,
        policy: policy as f32,
        value: value as f32,
        entropy: entropy as f32,
        approx_kl: (sums.kl / n) as f32,
        clip_fraction: (sums.clipped / n) as f32,
    }
}
