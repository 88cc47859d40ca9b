//! The training engine: the actor-critics' forward and backward passes, PPO's loss and
//! Adam on flat `f32` parameter vectors in host memory.
//!
//! Why not burn's autodiff: at these sizes (batches of 10 sequences, 205 steps, 512
//! units) its per-op bookkeeping, scalar activations and one-core products cost 3–4× the
//! arithmetic (docs/PERFORMANCE.md has the profile). The networks stay burn modules —
//! checkpoints, evaluation and the tests' reference gradients are burn's — and
//! [`crate::policy::ActorCritic`] converts between a module and its flat parameters,
//! placed as [`layout`] says.
//!
//! Two networks: the MLPs ([`mlp`]), and one recurrent layer with heads ([`recurrent`]:
//! the masked time loop, BPTT and the weight-gradient products, written once) whose cell
//! is the GRU's ([`gru`]) or the LSTM's ([`lstm`]).
//!
//! Determinism: a minibatch is cut into a fixed number of shards (`PpoConfig::shards`,
//! not the thread count); each shard's gradient is computed on one thread with
//! single-threaded products, and the shards' gradients and loss sums are added in shard
//! order. So 1 or 2 threads (or 16) give the same bits.

pub mod gru;
mod heads;
pub mod layout;
pub mod linalg;
pub mod loss;
pub mod lstm;
pub mod mlp;
pub mod recurrent;
pub mod small;

use crate::config::PpoConfig;
pub use layout::{Layout, Param, Segment};
use loss::{AdvantageScale, LossInput, LossSums, LossTerms};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The architecture of an actor-critic, as the engine runs it.
#[derive(Clone, Debug)]
pub enum HostNet {
    Mlp(mlp::MlpNet),
    /// A GRU or LSTM layer (its [`recurrent::Cell`]) feeding linear heads.
    Recurrent(recurrent::RecurrentNet),
}

/// The rows of one shard: `steps × batch` samples, time-major (`row = t·batch + b`).
#[derive(Clone, Debug, Default)]
pub struct ShardData {
    pub steps: usize,
    pub batch: usize,
    pub obs: Vec<f32>,
    pub starts: Vec<f32>,
    pub h0: Vec<f32>,
    pub actions: Vec<f32>,
    pub old_log_prob: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl ShardData {
    pub fn rows(&self) -> usize {
        self.steps * self.batch
    }
}

/// A minibatch's gradient and loss terms.
pub struct MinibatchResult {
    pub grad: Vec<f32>,
    pub terms: LossTerms,
}

impl HostNet {
    pub fn layout(&self) -> &Layout {
        match self {
            HostNet::Mlp(n) => n.layout(),
            HostNet::Recurrent(n) => n.layout(),
        }
    }

    /// Where log σ lies in the flat parameters.
    pub fn log_std_range(&self) -> std::ops::Range<usize> {
        self.layout().range(Param::LogStd)
    }

    /// Size of the observation the network takes.
    pub fn obs_dim(&self) -> usize {
        match self {
            HostNet::Mlp(n) => n.obs_dim(),
            HostNet::Recurrent(n) => n.obs_dim(),
        }
    }

    /// Size of the action.
    pub fn act_dim(&self) -> usize {
        self.log_std_range().len()
    }

    /// Size of the recurrent state the engine carries per row (0 for an MLP, `H` for a
    /// GRU, `2H` for an LSTM: `h | c`).
    pub fn hidden(&self) -> usize {
        match self {
            HostNet::Mlp(_) => 0,
            HostNet::Recurrent(n) => n.state_size(),
        }
    }

    /// One step for `batch` observations `[B, D]`: means `[B, A]` and values `[B]`;
    /// a recurrent state `[B, H]` is replaced by the next one.
    pub fn step(
        &self,
        p: &[f32],
        obs: &[f32],
        hidden: &mut [f32],
        batch: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) {
        match self {
            HostNet::Mlp(n) => {
                n.forward(p, obs, batch, mean, value);
            }
            HostNet::Recurrent(n) => n.step(p, obs, hidden, batch, mean, value),
        }
    }

    /// [`HostNet::step`] with the batch cut into `shards` contiguous groups run in
    /// parallel. Each row's result depends on the shard count (a product's blocking
    /// follows its row count), never on the thread count.
    #[allow(clippy::too_many_arguments)]
    pub fn step_sharded(
        &self,
        p: &[f32],
        obs: &[f32],
        hidden: &mut [f32],
        batch: usize,
        shards: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) {
        let (d, a, h) = (self.obs_dim(), self.act_dim(), self.hidden());
        let per = batch.div_ceil(shards.max(1)).max(1);
        let hidden_chunks: Vec<&mut [f32]> = if h > 0 {
            hidden.chunks_mut(per * h).collect()
        } else {
            (0..batch.div_ceil(per))
                .map(|_| Default::default())
                .collect()
        };
        mean.par_chunks_mut(per * a)
            .zip(value.par_chunks_mut(per))
            .zip(obs.par_chunks(per * d))
            .zip(hidden_chunks)
            .for_each(|(((m, v), o), hc)| self.step(p, o, hc, v.len(), m, v));
    }

    /// Means and values of a shard's rows (the replay of the training path).
    pub fn evaluate(&self, p: &[f32], s: &ShardData) -> (Vec<f32>, Vec<f32>) {
        let a = self.log_std_range().len();
        let mut mean = vec![0.0f32; s.rows() * a];
        let mut value = vec![0.0f32; s.rows()];
        match self {
            HostNet::Mlp(n) => {
                n.forward(p, &s.obs, s.rows(), &mut mean, &mut value);
            }
            HostNet::Recurrent(n) => {
                n.forward(
                    p, &s.obs, &s.starts, &s.h0, s.steps, s.batch, &mut mean, &mut value,
                );
            }
        }
        (mean, value)
    }

    /// Forward, `loss` and backward of one shard: `loss` gets the shard's means and
    /// values and writes the loss's gradients w.r.t. them; what it returns comes back
    /// beside the parameters' gradient (log σ's left at zero: it is not a function of the
    /// rows, so its gradient is the caller's).
    pub fn backprop<R>(
        &self,
        p: &[f32],
        s: &ShardData,
        loss: impl FnOnce(&[f32], &[f32], &mut [f32], &mut [f32]) -> R,
    ) -> (Vec<f32>, R) {
        let a = self.act_dim();
        let rows = s.rows();
        let mut mean = vec![0.0f32; rows * a];
        let mut value = vec![0.0f32; rows];
        let mut grad = vec![0.0f32; p.len()];
        let mut d_mean = vec![0.0f32; rows * a];
        let mut d_value = vec![0.0f32; rows];
        let out = match self {
            HostNet::Mlp(n) => {
                let cache = n.forward(p, &s.obs, rows, &mut mean, &mut value);
                let out = loss(&mean, &value, &mut d_mean, &mut d_value);
                n.backward(p, &s.obs, &cache, &d_mean, &d_value, &mut grad);
                out
            }
            HostNet::Recurrent(n) => {
                let cache = n.forward(
                    p, &s.obs, &s.starts, &s.h0, s.steps, s.batch, &mut mean, &mut value,
                );
                let out = loss(&mean, &value, &mut d_mean, &mut d_value);
                n.backward(p, &s.obs, &s.starts, &cache, &d_mean, &d_value, &mut grad);
                out
            }
        };
        (grad, out)
    }

    /// Forward, loss and backward of one shard: its gradient (log σ's entropy term
    /// excluded) and loss sums.
    fn shard_gradient(
        &self,
        p: &[f32],
        s: &ShardData,
        scale: AdvantageScale,
        minibatch: usize,
        cfg: &PpoConfig,
    ) -> (Vec<f32>, LossSums) {
        let ls = self.log_std_range();
        let mut d_log_std = vec![0.0f64; ls.len()];
        let (mut grad, sums) = self.backprop(p, s, |mean, value, d_mean, d_value| {
            loss::shard_loss(
                &LossInput {
                    mean,
                    value,
                    log_std: &p[ls.clone()],
                    actions: &s.actions,
                    old_log_prob: &s.old_log_prob,
                    advantages: &s.advantages,
                    returns: &s.returns,
                },
                scale,
                minibatch,
                cfg,
                d_mean,
                d_value,
                &mut d_log_std,
            )
        });
        for (g, d) in grad[ls].iter_mut().zip(&d_log_std) {
            *g = *d as f32;
        }
        (grad, sums)
    }

    /// The gradient of the minibatch loss over all `shards` (in parallel where threads
    /// allow; summed in shard order).
    pub fn minibatch_gradient(
        &self,
        p: &[f32],
        shards: &[ShardData],
        cfg: &PpoConfig,
    ) -> MinibatchResult {
        let minibatch: usize = shards.iter().map(|s| s.rows()).sum();
        let scale = AdvantageScale::of(shards.iter().flat_map(|s| s.advantages.iter().copied()));
        let parts: Vec<(Vec<f32>, LossSums)> = shards
            .par_iter()
            .map(|s| self.shard_gradient(p, s, scale, minibatch, cfg))
            .collect();
        let mut parts = parts.into_iter();
        let (mut grad, mut sums) = parts
            .next()
            .unwrap_or_else(|| (vec![0.0; p.len()], LossSums::default()));
        for (g, s) in parts {
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
            sums.add(&s);
        }
        let ls = self.log_std_range();
        // The entropy bonus: d(−c2·S)/d log σ = −c2 for every dimension.
        for g in &mut grad[ls.clone()] {
            *g -= cfg.entropy_coef;
        }
        let terms = loss::totals(&sums, &p[ls], minibatch, cfg);
        MinibatchResult { grad, terms }
    }
}

/// The global L2 norm of `grad`; scales it down to `max` when above. Returns the norm
/// before clipping.
pub fn clip_global_norm(grad: &mut [f32], max: f32) -> f32 {
    let norm = grad
        .iter()
        .map(|g| (*g as f64) * (*g as f64))
        .sum::<f64>()
        .sqrt() as f32;
    if norm > max && norm.is_finite() {
        let factor = max / (norm + 1e-6);
        for g in grad.iter_mut() {
            *g *= factor;
        }
    }
    norm
}

/// Adam over the flat parameters, with burn's formula (so that training computes what
/// it computed on burn's optimiser): `p ← p − lr · m·c / (√v + ε·√(1 − β2^t))`,
/// `c = √(1 − β2^t) / (1 − β1^t)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    pub beta_1: f32,
    pub beta_2: f32,
    pub epsilon: f32,
    pub time: u32,
    pub moment_1: Vec<f32>,
    pub moment_2: Vec<f32>,
}

impl Adam {
    pub fn new(len: usize, epsilon: f32) -> Self {
        Self {
            beta_1: 0.9,
            beta_2: 0.999,
            epsilon,
            time: 0,
            moment_1: vec![0.0; len],
            moment_2: vec![0.0; len],
        }
    }

    const MAGIC: &'static [u8; 8] = b"OMNADAM1";

    /// Writes the whole state (exact: the moments as raw little-endian `f32`).
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        let n = self.moment_1.len();
        let mut out = Vec::with_capacity(32 + 8 * n);
        out.extend_from_slice(Self::MAGIC);
        out.extend_from_slice(&self.time.to_le_bytes());
        for x in [self.beta_1, self.beta_2, self.epsilon] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&(n as u64).to_le_bytes());
        for x in self.moment_1.iter().chain(&self.moment_2) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        std::fs::write(path, out)
    }

    /// Reads a state written by [`Adam::save`]; a truncated or foreign file is an error.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
        let bad = |what: &str| format!("not an omninav optimiser state: {what}");
        if bytes.len() < 32 || &bytes[..8] != Self::MAGIC {
            return Err(bad("wrong header"));
        }
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
        let f32_at = |i: usize| f32::from_bits(u32_at(i));
        let n = u64::from_le_bytes(bytes[24..32].try_into().expect("8 bytes")) as usize;
        if bytes.len() != 32 + 8 * n {
            return Err(bad(&format!("{} bytes for {n} parameters", bytes.len())));
        }
        let read = |from: usize| (0..n).map(|i| f32_at(from + 4 * i)).collect::<Vec<f32>>();
        Ok(Self {
            time: u32_at(8),
            beta_1: f32_at(12),
            beta_2: f32_at(16),
            epsilon: f32_at(20),
            moment_1: read(32),
            moment_2: read(32 + 4 * n),
        })
    }

    /// One step: parameters before `critic_start` move at `actor_lr`, the rest at
    /// `critic_lr`.
    pub fn step(
        &mut self,
        p: &mut [f32],
        grad: &[f32],
        critic_start: usize,
        actor_lr: f32,
        critic_lr: f32,
    ) {
        assert_eq!(
            p.len(),
            self.moment_1.len(),
            "Adam state of another network"
        );
        self.time += 1;
        let t = self.time as i32;
        let bc2 = (1.0 - self.beta_2.powi(t)).sqrt();
        let factor = bc2 / (1.0 - self.beta_1.powi(t));
        let eps = self.epsilon * bc2;
        let (b1, b2) = (self.beta_1, self.beta_2);
        let run = |p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], lr: f32| {
            for i in 0..p.len() {
                m[i] = m[i] * b1 + g[i] * (1.0 - b1);
                v[i] = v[i] * b2 + g[i] * g[i] * (1.0 - b2);
                p[i] -= lr * (m[i] * factor / (v[i].sqrt() + eps));
            }
        };
        let c = critic_start;
        let (pa, pc) = p.split_at_mut(c);
        let (ma, mc) = self.moment_1.split_at_mut(c);
        let (va, vc) = self.moment_2.split_at_mut(c);
        run(pa, &grad[..c], ma, va, actor_lr);
        run(pc, &grad[c..], mc, vc, critic_lr);
    }
}
