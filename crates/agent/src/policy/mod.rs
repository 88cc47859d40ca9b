//! The actor-critics: separate MLPs (PPO), one shared GRU with two heads (PPO-GRU), and
//! one shared LSTM with two heads (PPO-LSTM, issue 16's comparison, not in the paper).
//!
//! All give a Gaussian over actions with a state-independent log-σ, and a value. The MLPs
//! are in `mlp.rs`; the two recurrent ones (`recurrent.rs`) are one recurrent layer
//! feeding the same heads ([`CellAndHeads`]), whose cells ([`RecurrentCell`], implemented
//! on burn's own `Gru` and `Lstm`) supply one step, the masked time loop over it written
//! once. Each converts to and from the engine's flat parameters where
//! [`crate::host::layout`] places them.

mod mlp;
mod recurrent;

pub use mlp::{MlpActorCritic, MlpCritic};
pub use recurrent::{CellAndHeads, GruActorCritic, LstmActorCritic, RecurrentCell};

use crate::config::PolicyConfig;
use crate::host::layout::{self, Part};
use crate::host::{HostNet, Layout};
use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// What PPO needs from a policy network.
pub trait ActorCritic: Module + 'static {
    /// Size of the recurrent state, `None` for a feed-forward policy.
    fn hidden_size(&self) -> Option<usize>;

    /// One time step: observations `[B, D]` and, for a recurrent policy, the hidden
    /// state `[B, H]` → action means `[B, A]`, values `[B]`, next hidden state.
    fn step(
        &self,
        obs: Tensor<2>,
        hidden: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>);

    /// Whole sequences: observations `[B, T, D]`, episode starts `[B, T]` (1 where the
    /// hidden state must be zeroed before the step), initial hidden `[B, H]` → means
    /// `[B, T, A]`, values `[B, T]`. Equal to calling [`ActorCritic::step`] in a loop.
    fn sequence(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>);

    /// log σ per action dimension.
    fn log_std(&self) -> Tensor<1>;

    /// The architecture as the training engine runs it ([`crate::host`]).
    fn host_net(&self) -> HostNet;

    /// Every parameter, flat, in [`Self::host_net`]'s layout.
    fn host_params(&self) -> Vec<f32>;

    /// The same module with its parameters replaced by `params` (in the layout of
    /// [`Self::host_net`]); parameter ids are kept.
    fn with_host_params(self, params: &[f32]) -> Self;
}

fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("f32 parameters")
}

/// Replaces a parameter's value by `data` of the same shape, on the same device.
fn set_param<const D: usize>(param: Param<Tensor<D>>, data: &[f32]) -> Param<Tensor<D>> {
    param.map(|t| {
        let shape = t.dims();
        let tracked = t.is_require_grad();
        Tensor::from_data(TensorData::new(data.to_vec(), shape), &t.device())
            .set_require_grad(tracked)
    })
}

/// A linear layer's weight `[in, out]` and bias into `p`, where `at` places them.
fn read_linear(l: &Linear, lay: &Layout, at: impl Fn(Part) -> layout::Param, p: &mut [f32]) {
    let w = lay.range(at(Part::Weight));
    p[w].copy_from_slice(&to_vec(l.weight.val()));
    if let Some(bias) = &l.bias {
        p[lay.range(at(Part::Bias))].copy_from_slice(&to_vec(bias.val()));
    }
}

/// The inverse of [`read_linear`].
fn write_linear(
    mut l: Linear,
    lay: &Layout,
    at: impl Fn(Part) -> layout::Param,
    p: &[f32],
) -> Linear {
    l.weight = set_param(l.weight, &p[lay.range(at(Part::Weight))]);
    l.bias = l.bias.map(|b| set_param(b, &p[lay.range(at(Part::Bias))]));
    l
}

/// [`write_linear`] in place: a clone shares the tensors, and `Linear` has no
/// placeholder value to swap in.
fn write_linear_in(l: &mut Linear, lay: &Layout, at: impl Fn(Part) -> layout::Param, p: &[f32]) {
    *l = write_linear(l.clone(), lay, at, p);
}

fn read_log_std(log_std: &Param<Tensor<1>>, lay: &Layout, p: &mut [f32]) {
    p[lay.range(layout::Param::LogStd)].copy_from_slice(&to_vec(log_std.val()));
}

fn write_log_std(log_std: Param<Tensor<1>>, lay: &Layout, p: &[f32]) -> Param<Tensor<1>> {
    set_param(log_std, &p[lay.range(layout::Param::LogStd)])
}

/// A `rows × cols` matrix with orthonormal rows or columns (whichever are fewer),
/// times `gain`: Gram–Schmidt on a Gaussian matrix, in f64.
///
/// Drawn from our own seeded RNG rather than burn's, whose seed is global to the
/// backend: two trainers initialising on different threads would race for it.
pub fn orthogonal_matrix(rows: usize, cols: usize, gain: f64, rng: &mut impl Rng) -> Vec<f32> {
    let (n, m) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    // m orthonormal vectors of length n.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(m);
    while q.len() < m {
        let mut v: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
        for u in &q {
            let d: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|a| *a /= norm);
            q.push(v);
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let x = if rows >= cols { q[c][r] } else { q[r][c] };
            out[r * cols + c] = (gain * x) as f32;
        }
    }
    out
}

/// A linear layer with orthogonal weights (stored `[in, out]`, burn's layout) and zero
/// bias.
fn orthogonal(d_in: usize, d_out: usize, gain: f64, rng: &mut impl Rng, device: &Device) -> Linear {
    let w = orthogonal_matrix(d_in, d_out, gain, rng);
    Linear {
        weight: Param::from_tensor(Tensor::from_data(TensorData::new(w, [d_in, d_out]), device)),
        bias: Some(Param::from_tensor(Tensor::zeros([d_out], device))),
    }
}

/// A policy type that the trainer can build from config.
pub trait BuildPolicy: ActorCritic + Sized {
    /// A fresh network whose initial weights are drawn from `rng`.
    fn init(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut ChaCha8Rng,
        device: &Device,
    ) -> Self;

    /// A fresh network whose initial weights depend only on `seed`.
    fn build(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
        device: &Device,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        Self::init(cfg, obs_dim, act_dim, &mut rng, device)
    }
}

impl BuildPolicy for MlpActorCritic {
    fn init(c: &PolicyConfig, d: usize, a: usize, rng: &mut ChaCha8Rng, dev: &Device) -> Self {
        Self::new(c, d, a, rng, dev)
    }
}

impl BuildPolicy for GruActorCritic {
    fn init(c: &PolicyConfig, d: usize, a: usize, rng: &mut ChaCha8Rng, dev: &Device) -> Self {
        Self::new(c, d, a, rng, dev)
    }
}

impl BuildPolicy for LstmActorCritic {
    fn init(c: &PolicyConfig, d: usize, a: usize, rng: &mut ChaCha8Rng, dev: &Device) -> Self {
        Self::new(c, d, a, rng, dev)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn orthogonal_matrices_are_orthogonal_with_the_gain() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for (r, c) in [(5, 3), (3, 5), (8, 8)] {
            let w = orthogonal_matrix(r, c, 2.0, &mut rng);
            let k = r.min(c);
            // Gram matrix of the shorter side: 4·I.
            for i in 0..k {
                for j in 0..k {
                    let dot: f32 = if r >= c {
                        (0..r).map(|x| w[x * c + i] * w[x * c + j]).sum()
                    } else {
                        (0..c).map(|x| w[i * c + x] * w[j * c + x]).sum()
                    };
                    let want = if i == j { 4.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-4, "{r}x{c} [{i},{j}] = {dot}");
                }
            }
        }
    }
}
