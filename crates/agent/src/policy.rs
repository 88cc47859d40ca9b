//! The actor-critics: separate MLPs (PPO) and one shared GRU with two heads (PPO-GRU).
//!
//! Both give a Gaussian over actions with a state-independent log-σ, and a value.

use crate::config::{Activation, PolicyConfig};
use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::nn::gru::{Gru, GruConfig};
use burn::tensor::activation::{relu, sigmoid, tanh};
use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;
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

    /// Parameters trained with the critic's learning rate.
    fn critic_param_ids(&self) -> Vec<ParamId>;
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

fn param_ids<M: Module>(m: &M) -> Vec<ParamId> {
    struct Collect(Vec<ParamId>);
    impl burn::module::ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push(param.id);
        }
    }
    let mut c = Collect(Vec::new());
    m.visit(&mut c);
    c.0
}

/// Separate actor and critic MLPs (the paper's PPO baseline: 3 × 512).
#[derive(Module, Debug)]
pub struct MlpActorCritic {
    actor_body: Vec<Linear>,
    actor_head: Linear,
    critic: MlpCritic,
    log_std: Param<Tensor<1>>,
    relu: bool,
}

#[derive(Module, Debug)]
pub struct MlpCritic {
    body: Vec<Linear>,
    head: Linear,
}

fn stack(
    sizes: &[usize],
    d_in: usize,
    gain: f64,
    rng: &mut impl Rng,
    device: &Device,
) -> Vec<Linear> {
    let mut layers = Vec::with_capacity(sizes.len());
    let mut d = d_in;
    for &h in sizes {
        layers.push(orthogonal(d, h, gain, rng, device));
        d = h;
    }
    layers
}

impl MlpActorCritic {
    /// A fresh network; all initial weights come from `rng`.
    pub fn new(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Self {
        let last = *cfg.mlp_hidden.last().unwrap_or(&obs_dim);
        Self {
            actor_body: stack(&cfg.mlp_hidden, obs_dim, cfg.body_gain, rng, device),
            actor_head: orthogonal(last, act_dim, cfg.policy_head_gain, rng, device),
            critic: MlpCritic {
                body: stack(&cfg.mlp_hidden, obs_dim, cfg.body_gain, rng, device),
                head: orthogonal(last, 1, cfg.value_head_gain, rng, device),
            },
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            relu: cfg.activation == Activation::Relu,
        }
    }

    fn body<const D: usize>(&self, layers: &[Linear], mut x: Tensor<D>) -> Tensor<D> {
        for l in layers {
            x = l.forward(x);
            x = if self.relu { relu(x) } else { tanh(x) };
        }
        x
    }
}

impl ActorCritic for MlpActorCritic {
    fn hidden_size(&self) -> Option<usize> {
        None
    }

    fn step(
        &self,
        obs: Tensor<2>,
        _h: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>) {
        let mean = self
            .actor_head
            .forward(self.body(&self.actor_body, obs.clone()));
        let value = self.critic.head.forward(self.body(&self.critic.body, obs));
        (mean, value.squeeze_dim(1), None)
    }

    fn sequence(
        &self,
        obs: Tensor<3>,
        _starts: Tensor<2>,
        _h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let mean = self
            .actor_head
            .forward(self.body(&self.actor_body, obs.clone()));
        let value = self.critic.head.forward(self.body(&self.critic.body, obs));
        (mean, value.squeeze_dim(2))
    }

    fn log_std(&self) -> Tensor<1> {
        self.log_std.val()
    }

    fn critic_param_ids(&self) -> Vec<ParamId> {
        param_ids(&self.critic)
    }
}

/// One shared GRU layer feeding an actor head and a critic head (the paper's PPO-GRU).
///
/// burn's `Gru` has no per-step reset mask, so the time loop is ours: before each step
/// the hidden state is multiplied by `1 − start`, which zeroes it exactly where an
/// episode begins inside a sequence. The cell uses the `Gru` module's own parameters
/// with its `reset_after` formula (PyTorch's), and is tested against `Gru::forward`.
#[derive(Module, Debug)]
pub struct GruActorCritic {
    gru: Gru,
    actor_head: Linear,
    critic_head: Linear,
    log_std: Param<Tensor<1>>,
    hidden: usize,
}

impl GruActorCritic {
    /// A fresh network; all initial weights come from `rng`.
    pub fn new(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Self {
        let h = cfg.gru_hidden;
        let mut gru = GruConfig::new(obs_dim, h, true)
            .with_reset_after(true)
            .init(device);
        // Orthogonal weights (gain 1) and zero biases for every gate, as CleanRL does
        // for its recurrent cell; the gates' layers are rebuilt from our RNG.
        for gate in [&mut gru.update_gate, &mut gru.reset_gate, &mut gru.new_gate] {
            gate.input_transform = orthogonal(obs_dim, h, 1.0, rng, device);
            gate.hidden_transform = orthogonal(h, h, 1.0, rng, device);
        }
        Self {
            gru,
            actor_head: orthogonal(h, act_dim, cfg.policy_head_gain, rng, device),
            critic_head: orthogonal(h, 1, cfg.value_head_gain, rng, device),
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            hidden: h,
        }
    }

    /// The GRU cell: `z = σ(W_z x + U_z h)`, `r = σ(W_r x + U_r h)`,
    /// `n = tanh(W_n x + r ⊙ (U_n h))`, `h' = (1 − z) ⊙ n + z ⊙ h` (biases included).
    fn cell(&self, x: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let g = &self.gru;
        let z = sigmoid(g.update_gate.gate_product(x.clone(), h.clone()));
        let r = sigmoid(g.reset_gate.gate_product(x.clone(), h.clone()));
        let n = tanh(
            g.new_gate.input_transform.forward(x)
                + r * g.new_gate.hidden_transform.forward(h.clone()),
        );
        let one_minus_z = z.clone().neg().add_scalar(1.0);
        n * one_minus_z + z * h
    }

    /// The hidden state after every step of `obs` `[B, T, D]`, zeroed before each step
    /// whose `starts` entry is 1: `[B, T, H]`.
    pub fn hidden_states(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        h0: Option<Tensor<2>>,
    ) -> Tensor<3> {
        let [b, _, _] = obs.dims();
        let device = obs.device();
        let mut h = h0.unwrap_or_else(|| Tensor::zeros([b, self.hidden], &device));
        let keep = starts.neg().add_scalar(1.0);
        let mut outs = Vec::with_capacity(obs.dims()[1]);
        for (k, x) in obs.iter_dim(1).enumerate() {
            let mask = keep.clone().narrow(1, k, 1);
            h = self.cell(x.squeeze_dim(1), h * mask);
            outs.push(h.clone());
        }
        Tensor::stack::<3>(outs, 1)
    }

    /// The underlying burn module, for tests against its own forward.
    pub fn gru(&self) -> &Gru {
        &self.gru
    }
}

impl ActorCritic for GruActorCritic {
    fn hidden_size(&self) -> Option<usize> {
        Some(self.hidden)
    }

    fn step(
        &self,
        obs: Tensor<2>,
        hidden: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>) {
        let [b, _] = obs.dims();
        let h = hidden.unwrap_or_else(|| Tensor::zeros([b, self.hidden], &obs.device()));
        let h = self.cell(obs, h);
        let mean = self.actor_head.forward(h.clone());
        let value = self.critic_head.forward(h.clone()).squeeze_dim(1);
        (mean, value, Some(h))
    }

    fn sequence(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let hs = self.hidden_states(obs, starts, h0);
        let mean = self.actor_head.forward(hs.clone());
        let value = self.critic_head.forward(hs).squeeze_dim(2);
        (mean, value)
    }

    fn log_std(&self) -> Tensor<1> {
        self.log_std.val()
    }

    fn critic_param_ids(&self) -> Vec<ParamId> {
        param_ids(&self.critic_head)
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
