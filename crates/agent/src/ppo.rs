//! The PPO update, in the paper's order (Eq. 14–19): for each epoch, for each
//! minibatch — log-probabilities under the new policy, ratio, clipped surrogate, value
//! loss, entropy, one optimiser step.
//!
//! [`update`] runs on the training engine ([`crate::host`]); [`crate::reference`] states
//! the same loss on burn tensors, the oracle the engine's tests check it against.

use crate::config::PpoConfig;
use crate::host::loss::LossTerms;
use crate::host::{self, Adam, HostNet, ShardData};
use rand::Rng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// A rollout ready for the update, time-major (`index = t·N + i`).
#[derive(Clone, Debug, Default)]
pub struct Batch {
    pub steps: usize,
    pub envs: usize,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub observations: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f32>,
    pub values: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
    /// 1 where the observation is the first of an episode (the hidden state was zeroed
    /// before the policy saw it).
    pub starts: Vec<f32>,
    /// Each env's hidden state at the rollout start, `[N, H]` (empty for an MLP).
    pub initial_hidden: Vec<f32>,
    pub hidden: usize,
}

/// Per-update diagnostics, averaged over the minibatches run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    pub policy_loss: f32,
    pub value_loss: f32,
    pub entropy: f32,
    pub approx_kl: f32,
    pub clip_fraction: f32,
    pub grad_norm: f32,
    pub explained_variance: f32,
    pub epochs_run: usize,
    pub minibatches: usize,
    /// Mean squared error per action dimension on the demonstrations beside PPO's loss
    /// ([`ExtraLoss`]; NaN when there is none).
    #[serde(default)]
    pub demo_mse: f32,
}

/// A loss joining PPO's at every minibatch step: given the parameters and the step's
/// index within its epoch, the gradient to add (already weighted) and a diagnostic (the
/// demonstrations' error, averaged into [`UpdateStats::demo_mse`]); `None` adds nothing.
pub type ExtraLoss<'a> = &'a mut dyn FnMut(&[f32], usize) -> Option<(Vec<f32>, f32)>;

/// A NaN or infinity met during an update, and where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NumericalFault {
    /// Which quantity went bad: "loss", "gradient norm" or "parameters".
    pub quantity: &'static str,
    pub value: f32,
    /// The minibatch step (counted from 1 within the update) where it was seen.
    pub minibatch: usize,
}

/// Runs `cfg.epochs` epochs of minibatch updates on `batch` with the training engine,
/// updating `params` (in `net`'s layout) and `adam` in place. `lr_scale` multiplies both
/// learning rates (annealing). On a fault the caller must discard `params` and `adam`:
/// they may be part-way through the update.
///
/// Per minibatch, with advantages `Â` normalised within it (the engine computes these
/// in [`HostNet::minibatch_gradient`], [`crate::reference::ppo_loss`] states them on burn
/// tensors):
/// - ratio `r = exp(log π_θ(a|s) − log π_old(a|s))` (Eq. 14);
/// - `L_CLIP = mean(min(r·Â, clip(r, 1 − ε, 1 + ε)·Â))` (Eq. 15–16);
/// - `L_VF = mean((V_θ(s) − R)²)` (Eq. 17), `S` the Gaussian's entropy (Eq. 18);
/// - loss `L = −L_CLIP + c1·L_VF − c2·S` (Eq. 19), its gradient clipped to a global L2
///   norm of `max_grad_norm`, then one Adam step (actor and critic rates apart).
///
/// `extra`'s gradient, where given, is added to `L`'s before the clipping.
///
/// An epoch loop stops early once the minibatch's approximate KL exceeds `target_kl`.
#[allow(clippy::too_many_arguments)]
pub fn update(
    net: &HostNet,
    params: &mut [f32],
    adam: &mut Adam,
    batch: &Batch,
    cfg: &PpoConfig,
    lr_scale: f64,
    rng: &mut impl Rng,
    mut extra: Option<ExtraLoss>,
) -> Result<UpdateStats, NumericalFault> {
    let recurrent = net.hidden() > 0;
    let critic_start = net.layout().critic_start;
    let mut minibatch = 0usize;
    let mut stats = UpdateStats {
        explained_variance: explained_variance(&batch.values, &batch.returns),
        ..Default::default()
    };
    let (mut extra_sum, mut extra_n) = (0.0f64, 0usize);
    'epochs: for _ in 0..cfg.epochs {
        stats.epochs_run += 1;
        for (index, mb) in minibatches(batch, cfg, recurrent, rng)
            .into_iter()
            .enumerate()
        {
            let shards = shard_data(batch, &mb, cfg.shards);
            let r = net.minibatch_gradient(params, &shards, cfg);
            let LossTerms {
                total,
                policy,
                value,
                entropy,
                approx_kl: kl,
                clip_fraction,
            } = r.terms;
            minibatch += 1;
            if !total.is_finite() {
                return Err(NumericalFault {
                    quantity: "loss",
                    value: total,
                    minibatch,
                });
            }
            let mut grad = r.grad;
            if let Some((g, diagnostic)) = extra.as_mut().and_then(|f| f(params, index)) {
                for (a, b) in grad.iter_mut().zip(&g) {
                    *a += b;
                }
                extra_sum += diagnostic as f64;
                extra_n += 1;
            }
            let norm = host::clip_global_norm(&mut grad, cfg.max_grad_norm);
            if !norm.is_finite() {
                return Err(NumericalFault {
                    quantity: "gradient norm",
                    value: norm,
                    minibatch,
                });
            }
            adam.step(
                params,
                &grad,
                critic_start,
                (cfg.actor_lr * lr_scale) as f32,
                (cfg.critic_lr * lr_scale) as f32,
            );
            stats.policy_loss += policy;
            stats.value_loss += value;
            stats.entropy += entropy;
            stats.approx_kl += kl;
            stats.clip_fraction += clip_fraction;
            stats.grad_norm += norm;
            stats.minibatches += 1;
            if cfg.target_kl.is_some_and(|k| kl > k) {
                break 'epochs;
            }
        }
    }
    let m = stats.minibatches.max(1) as f32;
    stats.policy_loss /= m;
    stats.value_loss /= m;
    stats.entropy /= m;
    stats.approx_kl /= m;
    stats.clip_fraction /= m;
    stats.grad_norm /= m;
    stats.demo_mse = if extra_n > 0 {
        (extra_sum / extra_n as f64) as f32
    } else {
        f32::NAN
    };
    let norm = params
        .iter()
        .map(|p| (*p as f64).powi(2))
        .sum::<f64>()
        .sqrt() as f32;
    if !norm.is_finite() {
        return Err(NumericalFault {
            quantity: "parameters",
            value: norm,
            minibatch,
        });
    }
    Ok(stats)
}

/// What one minibatch of `batch` holds: env sequences (recurrent) or transitions.
fn minibatch_units(batch: &Batch, cfg: &PpoConfig, recurrent: bool) -> usize {
    if recurrent {
        (cfg.minibatch_size / batch.steps).clamp(1, batch.envs)
    } else {
        cfg.minibatch_size.min(batch.steps * batch.envs)
    }
}

/// How many minibatches one epoch of `batch` is cut into (see [`update`]).
pub fn minibatches_per_epoch(batch: &Batch, cfg: &PpoConfig, recurrent: bool) -> usize {
    let units = if recurrent {
        batch.envs
    } else {
        batch.steps * batch.envs
    };
    units.div_ceil(minibatch_units(batch, cfg, recurrent))
}

/// One minibatch as sequences: which `(env, t_start, len)` windows it holds.
pub struct Minibatch {
    /// `(env, first step)` of each sequence; all sequences have length `len`.
    pub sequences: Vec<(usize, usize)>,
    pub len: usize,
    /// Whether each sequence replays from the stored initial hidden state.
    pub from_rollout_start: bool,
}

/// Minibatches for one epoch. A recurrent policy gets whole env sequences (so the
/// hidden state can be replayed from the rollout start); a feed-forward one gets
/// random single transitions.
fn minibatches(
    batch: &Batch,
    cfg: &PpoConfig,
    recurrent: bool,
    rng: &mut impl Rng,
) -> Vec<Minibatch> {
    if recurrent {
        let mut envs: Vec<usize> = (0..batch.envs).collect();
        envs.shuffle(rng);
        envs.chunks(minibatch_units(batch, cfg, recurrent))
            .map(|c| Minibatch {
                sequences: c.iter().map(|e| (*e, 0)).collect(),
                len: batch.steps,
                from_rollout_start: true,
            })
            .collect()
    } else {
        let mut idx: Vec<usize> = (0..batch.steps * batch.envs).collect();
        idx.shuffle(rng);
        idx.chunks(minibatch_units(batch, cfg, recurrent))
            .map(|c| Minibatch {
                sequences: c.iter().map(|k| (k % batch.envs, k / batch.envs)).collect(),
                len: 1,
                from_rollout_start: false,
            })
            .collect()
    }
}

/// One minibatch's rows as the engine's shards: a recurrent minibatch's sequences, or a
/// feed-forward one's transitions, cut into `shards` contiguous groups (empty ones
/// dropped), each time-major.
pub fn shard_data(batch: &Batch, mb: &Minibatch, shards: usize) -> Vec<ShardData> {
    let per = mb.sequences.len().div_ceil(shards.max(1)).max(1);
    mb.sequences
        .chunks(per)
        .map(|seqs| gather_shard(batch, seqs, mb.len, mb.from_rollout_start))
        .collect()
}

pub(crate) fn gather_shard(
    batch: &Batch,
    seqs: &[(usize, usize)],
    len: usize,
    from_start: bool,
) -> ShardData {
    let (n, d, a) = (batch.envs, batch.obs_dim, batch.act_dim);
    let b = seqs.len();
    let rows = b * len;
    let mut s = ShardData {
        steps: len,
        batch: b,
        obs: Vec::with_capacity(rows * d),
        starts: Vec::with_capacity(rows),
        h0: Vec::new(),
        actions: Vec::with_capacity(rows * a),
        old_log_prob: Vec::with_capacity(rows),
        advantages: Vec::with_capacity(rows),
        returns: Vec::with_capacity(rows),
    };
    for step in 0..len {
        for &(e, t0) in seqs {
            let k = (t0 + step) * n + e;
            s.obs
                .extend_from_slice(&batch.observations[k * d..(k + 1) * d]);
            s.starts.push(batch.starts[k]);
            s.actions
                .extend_from_slice(&batch.actions[k * a..(k + 1) * a]);
            s.old_log_prob.push(batch.log_probs[k]);
            s.advantages.push(batch.advantages[k]);
            s.returns.push(batch.returns[k]);
        }
    }
    let h = batch.hidden;
    if h > 0 {
        s.h0 = vec![0.0; b * h];
        if from_start {
            for (j, &(e, _)) in seqs.iter().enumerate() {
                s.h0[j * h..(j + 1) * h].copy_from_slice(&batch.initial_hidden[e * h..(e + 1) * h]);
            }
        }
    }
    s
}

/// `1 − Var(R − V) / Var(R)` over the rollout: how much of the returns' variance the
/// value function explained before the update (NaN when the returns are constant).
fn explained_variance(values: &[f32], returns: &[f32]) -> f32 {
    let n = returns.len() as f64;
    let mean = returns.iter().map(|r| *r as f64).sum::<f64>() / n;
    let var_r = returns
        .iter()
        .map(|r| (*r as f64 - mean).powi(2))
        .sum::<f64>()
        / n;
    let res: Vec<f64> = returns
        .iter()
        .zip(values)
        .map(|(r, v)| (*r - *v) as f64)
        .collect();
    let mean_res = res.iter().sum::<f64>() / n;
    let var_res = res.iter().map(|x| (x - mean_res).powi(2)).sum::<f64>() / n;
    if var_r == 0.0 {
        f32::NAN
    } else {
        (1.0 - var_res / var_r) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn explained_variance_of_perfect_and_useless_critics() {
        let r = [1.0, 2.0, 3.0, 4.0];
        assert!((explained_variance(&r, &r) - 1.0).abs() < 1e-6);
        assert!(explained_variance(&[2.5; 4], &r).abs() < 1e-6);
    }
}
