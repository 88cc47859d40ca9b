//! The actor-critics: separate MLPs (PPO), one shared GRU with two heads (PPO-GRU), and
//! one shared LSTM with two heads (PPO-LSTM, issue 16's comparison, not in the paper).
//!
//! All give a Gaussian over actions with a state-independent log-σ, and a value.

use crate::config::{Activation, PolicyConfig};
use crate::host::{HostNet, Layout, gru::GruNet, lstm::LstmNet, mlp::MlpNet};
use burn::module::{Module, Param};
use burn::nn::gru::{Gru, GruConfig};
use burn::nn::{GateController, Linear, Lstm, LstmConfig};
use burn::tensor::activation::{relu, sigmoid, tanh};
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

/// A linear layer's weight `[in, out]` and bias into `p` at the given offsets.
fn read_linear(l: &Linear, p: &mut [f32], w: usize, b: usize) {
    let wv = to_vec(l.weight.val());
    p[w..w + wv.len()].copy_from_slice(&wv);
    if let Some(bias) = &l.bias {
        let bv = to_vec(bias.val());
        p[b..b + bv.len()].copy_from_slice(&bv);
    }
}

fn write_linear(mut l: Linear, p: &[f32], w: usize, b: usize) -> Linear {
    let [d_in, d_out] = l.weight.dims();
    l.weight = set_param(l.weight, &p[w..w + d_in * d_out]);
    l.bias = l.bias.map(|bias| set_param(bias, &p[b..b + d_out]));
    l
}

fn offset(layout: &Layout, name: &str) -> usize {
    layout
        .segment(name)
        .unwrap_or_else(|| panic!("layout has no `{name}`"))
        .offset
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

/// A recurrent layer's gates into the engine's fused blocks `<prefix>.w_ih` `[D, k·H]`,
/// `.b_ih`, `.w_hh` `[H, k·H]` and `.b_hh`: gate `k` fills columns `k·H..(k+1)·H`.
fn read_fused(gates: &[&GateController], lay: &Layout, prefix: &str, h: usize, p: &mut [f32]) {
    let n = gates.len() * h;
    for (input, w, b) in [(true, "w_ih", "b_ih"), (false, "w_hh", "b_hh")] {
        let w = offset(lay, &format!("{prefix}.{w}"));
        let b = offset(lay, &format!("{prefix}.{b}"));
        for (k, gate) in gates.iter().enumerate() {
            let l = if input {
                &gate.input_transform
            } else {
                &gate.hidden_transform
            };
            let wv = to_vec(l.weight.val());
            for r in 0..wv.len() / h {
                let dst = w + r * n + k * h;
                p[dst..dst + h].copy_from_slice(&wv[r * h..(r + 1) * h]);
            }
            if let Some(bias) = &l.bias {
                p[b + k * h..b + (k + 1) * h].copy_from_slice(&to_vec(bias.val()));
            }
        }
    }
}

/// The inverse of [`read_fused`]: the gates' weights and biases from the fused blocks.
fn write_fused<const N: usize>(
    gates: [&mut GateController; N],
    lay: &Layout,
    prefix: &str,
    h: usize,
    p: &[f32],
) {
    let n = N * h;
    for (k, gate) in gates.into_iter().enumerate() {
        for (input, w, b) in [(true, "w_ih", "b_ih"), (false, "w_hh", "b_hh")] {
            let w = offset(lay, &format!("{prefix}.{w}"));
            let b = offset(lay, &format!("{prefix}.{b}"));
            let l = if input {
                &mut gate.input_transform
            } else {
                &mut gate.hidden_transform
            };
            let rows = l.weight.dims()[0];
            let mut wv = vec![0.0f32; rows * h];
            for r in 0..rows {
                let src = w + r * n + k * h;
                wv[r * h..(r + 1) * h].copy_from_slice(&p[src..src + h]);
            }
            // Linear has no placeholder value to swap in; a clone shares the tensors.
            let mut nl = l.clone();
            nl.weight = set_param(nl.weight, &wv);
            nl.bias = nl
                .bias
                .map(|bias| set_param(bias, &p[b + k * h..b + (k + 1) * h]));
            *l = nl;
        }
    }
}

/// The actor and critic heads and log σ of a shared-trunk policy into `p`.
fn read_heads(
    actor: &Linear,
    critic: &Linear,
    log_std: &Param<Tensor<1>>,
    lay: &Layout,
    p: &mut [f32],
) {
    let at = |name: &str| offset(lay, name);
    read_linear(actor, p, at("actor_head.weight"), at("actor_head.bias"));
    read_linear(critic, p, at("critic_head.weight"), at("critic_head.bias"));
    let s = at("log_std");
    let ls = to_vec(log_std.val());
    p[s..s + ls.len()].copy_from_slice(&ls);
}

/// The inverse of [`read_heads`].
fn write_heads(
    actor: Linear,
    critic: Linear,
    log_std: Param<Tensor<1>>,
    lay: &Layout,
    p: &[f32],
) -> (Linear, Linear, Param<Tensor<1>>) {
    let at = |name: &str| offset(lay, name);
    let actor = write_linear(actor, p, at("actor_head.weight"), at("actor_head.bias"));
    let critic = write_linear(critic, p, at("critic_head.weight"), at("critic_head.bias"));
    let s = at("log_std");
    let a = log_std.dims()[0];
    (actor, critic, set_param(log_std, &p[s..s + a]))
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

    fn host_net(&self) -> HostNet {
        let [obs_dim, _] = self
            .actor_body
            .first()
            .unwrap_or(&self.actor_head)
            .weight
            .dims();
        let act_dim = self.actor_head.weight.dims()[1];
        let hidden: Vec<usize> = self.actor_body.iter().map(|l| l.weight.dims()[1]).collect();
        HostNet::Mlp(MlpNet::new(obs_dim, act_dim, &hidden, self.relu))
    }

    fn host_params(&self) -> Vec<f32> {
        let net = self.host_net();
        let lay = net.layout();
        let mut p = vec![0.0f32; lay.len()];
        for (prefix, body, head) in [
            ("actor", &self.actor_body, &self.actor_head),
            ("critic", &self.critic.body, &self.critic.head),
        ] {
            for (i, l) in body.iter().enumerate() {
                let w = offset(lay, &format!("{prefix}.{i}.weight"));
                let b = offset(lay, &format!("{prefix}.{i}.bias"));
                read_linear(l, &mut p, w, b);
            }
            let w = offset(lay, &format!("{prefix}.head.weight"));
            let b = offset(lay, &format!("{prefix}.head.bias"));
            read_linear(head, &mut p, w, b);
        }
        let s = offset(lay, "log_std");
        let ls = to_vec(self.log_std.val());
        p[s..s + ls.len()].copy_from_slice(&ls);
        p
    }

    fn with_host_params(mut self, p: &[f32]) -> Self {
        let net = self.host_net();
        let lay = net.layout();
        let at = |name: String| offset(lay, &name);
        let tower = |prefix: &str, body: Vec<Linear>, head: Linear| {
            let body = body
                .into_iter()
                .enumerate()
                .map(|(i, l)| {
                    let (w, b) = (format!("{prefix}.{i}.weight"), format!("{prefix}.{i}.bias"));
                    write_linear(l, p, at(w), at(b))
                })
                .collect();
            let (w, b) = (
                format!("{prefix}.head.weight"),
                format!("{prefix}.head.bias"),
            );
            (body, write_linear(head, p, at(w), at(b)))
        };
        (self.actor_body, self.actor_head) = tower("actor", self.actor_body, self.actor_head);
        (self.critic.body, self.critic.head) = tower("critic", self.critic.body, self.critic.head);
        let s = at("log_std".into());
        let a = self.log_std.dims()[0];
        self.log_std = set_param(self.log_std, &p[s..s + a]);
        self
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

    fn host_net(&self) -> HostNet {
        let [obs_dim, _] = self.gru.update_gate.input_transform.weight.dims();
        let act_dim = self.actor_head.weight.dims()[1];
        HostNet::Gru(GruNet::new(obs_dim, act_dim, self.hidden))
    }

    fn host_params(&self) -> Vec<f32> {
        let net = self.host_net();
        let lay = net.layout();
        let h = self.hidden;
        let mut p = vec![0.0f32; lay.len()];
        let g = &self.gru;
        read_fused(
            &[&g.reset_gate, &g.update_gate, &g.new_gate],
            lay,
            "gru",
            h,
            &mut p,
        );
        read_heads(
            &self.actor_head,
            &self.critic_head,
            &self.log_std,
            lay,
            &mut p,
        );
        p
    }

    fn with_host_params(mut self, p: &[f32]) -> Self {
        let net = self.host_net();
        let lay = net.layout();
        let h = self.hidden;
        let g = &mut self.gru;
        write_fused(
            [&mut g.reset_gate, &mut g.update_gate, &mut g.new_gate],
            lay,
            "gru",
            h,
            p,
        );
        (self.actor_head, self.critic_head, self.log_std) =
            write_heads(self.actor_head, self.critic_head, self.log_std, lay, p);
        self
    }
}

/// One shared LSTM layer feeding an actor head and a critic head (PPO-LSTM): the GRU
/// policy's architecture with the other cell.
///
/// Its recurrent state is `[h | c]` (`2H` values a row), so the trainer and the
/// controller carry it as they carry the GRU's `h`. As for the GRU the time loop is
/// ours (burn's `Lstm` has no per-step reset mask): both halves are multiplied by
/// `1 − start` before each step. The cell uses the `Lstm` module's own parameters and is
/// tested against `Lstm::forward`.
#[derive(Module, Debug)]
pub struct LstmActorCritic {
    lstm: Lstm,
    actor_head: Linear,
    critic_head: Linear,
    log_std: Param<Tensor<1>>,
    hidden: usize,
}

impl LstmActorCritic {
    /// A fresh network; all initial weights come from `rng`.
    pub fn new(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Self {
        let h = cfg.lstm_hidden;
        let mut lstm = LstmConfig::new(obs_dim, h, true).init(device);
        // As for the GRU: orthogonal weights (gain 1) and zero biases for every gate,
        // CleanRL's initialisation of its recurrent cell (no forget-gate bias of 1: the
        // GRU gets no such adjustment either).
        for gate in Self::gates_of(&mut lstm) {
            gate.input_transform = orthogonal(obs_dim, h, 1.0, rng, device);
            gate.hidden_transform = orthogonal(h, h, 1.0, rng, device);
        }
        Self {
            lstm,
            actor_head: orthogonal(h, act_dim, cfg.policy_head_gain, rng, device),
            critic_head: orthogonal(h, 1, cfg.value_head_gain, rng, device),
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            hidden: h,
        }
    }

    /// The gates in the engine's order `i | f | g | o` (PyTorch's).
    fn gates_of(lstm: &mut Lstm) -> [&mut GateController; 4] {
        let Lstm {
            input_gate,
            forget_gate,
            output_gate,
            cell_gate,
            ..
        } = lstm;
        let forget = forget_gate
            .as_mut()
            .expect("built with a forget gate (input_forget = false)");
        [input_gate, forget, cell_gate, output_gate]
    }

    fn forget_gate(&self) -> &GateController {
        self.lstm
            .forget_gate
            .as_ref()
            .expect("built with a forget gate (input_forget = false)")
    }

    /// One step of the cell on the state `[B, 2H]` (`h | c`): the next state.
    fn cell(&self, x: Tensor<2>, state: Tensor<2>) -> Tensor<2> {
        let n = self.hidden;
        let h = state.clone().narrow(1, 0, n);
        let c = state.narrow(1, n, n);
        let l = &self.lstm;
        let i = sigmoid(l.input_gate.gate_product(x.clone(), h.clone()));
        let f = sigmoid(self.forget_gate().gate_product(x.clone(), h.clone()));
        let g = tanh(l.cell_gate.gate_product(x.clone(), h.clone()));
        let o = sigmoid(l.output_gate.gate_product(x, h));
        let c = f * c + i * g;
        let h = o * tanh(c.clone());
        Tensor::cat(vec![h, c], 1)
    }

    /// The state `[h | c]` after every step of `obs` `[B, T, D]`, zeroed before each step
    /// whose `starts` entry is 1: `[B, T, 2H]`.
    pub fn states(&self, obs: Tensor<3>, starts: Tensor<2>, s0: Option<Tensor<2>>) -> Tensor<3> {
        let [b, _, _] = obs.dims();
        let device = obs.device();
        let mut s = s0.unwrap_or_else(|| Tensor::zeros([b, 2 * self.hidden], &device));
        let keep = starts.neg().add_scalar(1.0);
        let mut outs = Vec::with_capacity(obs.dims()[1]);
        for (k, x) in obs.iter_dim(1).enumerate() {
            let mask = keep.clone().narrow(1, k, 1);
            s = self.cell(x.squeeze_dim(1), s * mask);
            outs.push(s.clone());
        }
        Tensor::stack::<3>(outs, 1)
    }

    /// The underlying burn module, for tests against its own forward.
    pub fn lstm(&self) -> &Lstm {
        &self.lstm
    }
}

impl ActorCritic for LstmActorCritic {
    fn hidden_size(&self) -> Option<usize> {
        Some(2 * self.hidden)
    }

    fn step(
        &self,
        obs: Tensor<2>,
        hidden: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>) {
        let [b, _] = obs.dims();
        let s = hidden.unwrap_or_else(|| Tensor::zeros([b, 2 * self.hidden], &obs.device()));
        let s = self.cell(obs, s);
        let h = s.clone().narrow(1, 0, self.hidden);
        let mean = self.actor_head.forward(h.clone());
        let value = self.critic_head.forward(h).squeeze_dim(1);
        (mean, value, Some(s))
    }

    fn sequence(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let hs = self.states(obs, starts, h0).narrow(2, 0, self.hidden);
        let mean = self.actor_head.forward(hs.clone());
        let value = self.critic_head.forward(hs).squeeze_dim(2);
        (mean, value)
    }

    fn log_std(&self) -> Tensor<1> {
        self.log_std.val()
    }

    fn host_net(&self) -> HostNet {
        let [obs_dim, _] = self.lstm.input_gate.input_transform.weight.dims();
        let act_dim = self.actor_head.weight.dims()[1];
        HostNet::Lstm(LstmNet::new(obs_dim, act_dim, self.hidden))
    }

    fn host_params(&self) -> Vec<f32> {
        let net = self.host_net();
        let lay = net.layout();
        let mut p = vec![0.0f32; lay.len()];
        let l = &self.lstm;
        let gates = [
            &l.input_gate,
            self.forget_gate(),
            &l.cell_gate,
            &l.output_gate,
        ];
        read_fused(&gates, lay, "lstm", self.hidden, &mut p);
        read_heads(
            &self.actor_head,
            &self.critic_head,
            &self.log_std,
            lay,
            &mut p,
        );
        p
    }

    fn with_host_params(mut self, p: &[f32]) -> Self {
        let net = self.host_net();
        let lay = net.layout();
        write_fused(Self::gates_of(&mut self.lstm), lay, "lstm", self.hidden, p);
        (self.actor_head, self.critic_head, self.log_std) =
            write_heads(self.actor_head, self.critic_head, self.log_std, lay, p);
        self
    }
}

/// A policy type that the trainer can build from config.
pub trait BuildPolicy: ActorCritic + Sized {
    /// A fresh network whose initial weights depend only on `seed`.
    fn build(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
        device: &Device,
    ) -> Self;
}

impl BuildPolicy for MlpActorCritic {
    fn build(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
        device: &Device,
    ) -> Self {
        MlpActorCritic::new(
            cfg,
            obs_dim,
            act_dim,
            &mut ChaCha8Rng::seed_from_u64(seed),
            device,
        )
    }
}

impl BuildPolicy for GruActorCritic {
    fn build(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
        device: &Device,
    ) -> Self {
        GruActorCritic::new(
            cfg,
            obs_dim,
            act_dim,
            &mut ChaCha8Rng::seed_from_u64(seed),
            device,
        )
    }
}

impl BuildPolicy for LstmActorCritic {
    fn build(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
        device: &Device,
    ) -> Self {
        LstmActorCritic::new(
            cfg,
            obs_dim,
            act_dim,
            &mut ChaCha8Rng::seed_from_u64(seed),
            device,
        )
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
