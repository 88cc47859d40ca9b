//! One shared recurrent layer feeding an actor head and a critic head: PPO-GRU and
//! PPO-LSTM.

use super::{
    ActorCritic, orthogonal, read_linear, read_log_std, set_param, to_vec, write_linear_in,
    write_log_std,
};
use crate::config::PolicyConfig;
use crate::host::gru::{GruCell, GruGate};
use crate::host::layout::{self, Part, Projection, Tower};
use crate::host::lstm::{LstmCell, LstmGate};
use crate::host::recurrent::{Cell, RecurrentNet};
use crate::host::{HostNet, Layout};
use burn::module::{Module, Param};
use burn::nn::gru::{Gru, GruConfig};
use burn::nn::{GateController, Linear, Lstm, LstmConfig};
use burn::tensor::activation::{sigmoid, tanh};
use burn::tensor::{Device, Tensor};
use rand::Rng;

/// A recurrent cell as burn modules: the cell supplies [`RecurrentCell::step`], and the
/// masked loop over whole sequences ([`RecurrentCell::seq`]) is written once (the shape
/// of candle's and tch's `RNN` traits).
///
/// burn's `Gru` and `Lstm` take no per-step reset mask, hence a loop of our own: before
/// each step the state is multiplied by `1 − start`, which zeroes it exactly where an
/// episode begins inside a sequence. The cells use the modules' own parameters, so they
/// are tested against the modules' `forward`.
pub trait RecurrentCell {
    /// The width `H` of the cell's output `h`.
    fn hidden_size(&self) -> usize;

    /// Values of recurrent state per row: `h` first, then whatever else the cell carries.
    fn state_size(&self) -> usize;

    /// The state an episode starts from: zeros `[batch, S]`.
    fn zero_state(&self, batch: usize, device: &Device) -> Tensor<2> {
        Tensor::zeros([batch, self.state_size()], device)
    }

    /// One step: input `[B, D]` and state `[B, S]` → the next state.
    fn step(&self, x: Tensor<2>, state: Tensor<2>) -> Tensor<2>;

    /// The state after every step of `obs` `[B, T, D]`, zeroed before each step whose
    /// `starts` entry is 1: `[B, T, S]`.
    fn seq(&self, obs: Tensor<3>, starts: Tensor<2>, s0: Option<Tensor<2>>) -> Tensor<3> {
        let [b, steps, _] = obs.dims();
        let mut s = s0.unwrap_or_else(|| self.zero_state(b, &obs.device()));
        let keep = starts.neg().add_scalar(1.0);
        let mut outs = Vec::with_capacity(steps);
        for (k, x) in obs.iter_dim(1).enumerate() {
            let mask = keep.clone().narrow(1, k, 1);
            s = self.step(x.squeeze_dim(1), s * mask);
            outs.push(s.clone());
        }
        Tensor::stack::<3>(outs, 1)
    }

    /// `h` of states `[…, S]`: their first `H` values.
    fn output<const D: usize>(&self, states: Tensor<D>) -> Tensor<D> {
        let h = self.hidden_size();
        if self.state_size() == h {
            states
        } else {
            states.narrow(D - 1, 0, h)
        }
    }

    /// The engine's arithmetic of this cell.
    fn host_cell(&self) -> &'static dyn Cell;

    /// Gate `k` of the engine's fused blocks (in the order of the host cell's gate enum).
    fn gate(&self, k: usize) -> &GateController;

    fn gate_mut(&mut self, k: usize) -> &mut GateController;
}

/// burn's GRU, `reset_after` (PyTorch's formula).
impl RecurrentCell for Gru {
    fn hidden_size(&self) -> usize {
        self.d_hidden
    }

    fn state_size(&self) -> usize {
        self.d_hidden
    }

    /// `z = σ(W_z x + U_z h)`, `r = σ(W_r x + U_r h)`, `n = tanh(W_n x + r ⊙ (U_n h))`,
    /// `h' = (1 − z) ⊙ n + z ⊙ h` (biases included).
    fn step(&self, x: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let z = sigmoid(self.update_gate.gate_product(x.clone(), h.clone()));
        let r = sigmoid(self.reset_gate.gate_product(x.clone(), h.clone()));
        let n = tanh(
            self.new_gate.input_transform.forward(x)
                + r * self.new_gate.hidden_transform.forward(h.clone()),
        );
        let one_minus_z = z.clone().neg().add_scalar(1.0);
        n * one_minus_z + z * h
    }

    fn host_cell(&self) -> &'static dyn Cell {
        &GruCell
    }

    fn gate(&self, k: usize) -> &GateController {
        match GruGate::ALL[k] {
            GruGate::Reset => &self.reset_gate,
            GruGate::Update => &self.update_gate,
            GruGate::New => &self.new_gate,
        }
    }

    fn gate_mut(&mut self, k: usize) -> &mut GateController {
        match GruGate::ALL[k] {
            GruGate::Reset => &mut self.reset_gate,
            GruGate::Update => &mut self.update_gate,
            GruGate::New => &mut self.new_gate,
        }
    }
}

const FORGET_GATE: &str = "built with a forget gate (input_forget = false)";

/// burn's LSTM; its state is `[h | c]`.
impl RecurrentCell for Lstm {
    fn hidden_size(&self) -> usize {
        self.d_hidden
    }

    fn state_size(&self) -> usize {
        2 * self.d_hidden
    }

    fn step(&self, x: Tensor<2>, state: Tensor<2>) -> Tensor<2> {
        let n = self.d_hidden;
        let h = state.clone().narrow(1, 0, n);
        let c = state.narrow(1, n, n);
        let forget = self.forget_gate.as_ref().expect(FORGET_GATE);
        let i = sigmoid(self.input_gate.gate_product(x.clone(), h.clone()));
        let f = sigmoid(forget.gate_product(x.clone(), h.clone()));
        let g = tanh(self.cell_gate.gate_product(x.clone(), h.clone()));
        let o = sigmoid(self.output_gate.gate_product(x, h));
        let c = f * c + i * g;
        let h = o * tanh(c.clone());
        Tensor::cat(vec![h, c], 1)
    }

    fn host_cell(&self) -> &'static dyn Cell {
        &LstmCell
    }

    fn gate(&self, k: usize) -> &GateController {
        match LstmGate::ALL[k] {
            LstmGate::Input => &self.input_gate,
            LstmGate::Forget => self.forget_gate.as_ref().expect(FORGET_GATE),
            LstmGate::Cell => &self.cell_gate,
            LstmGate::Output => &self.output_gate,
        }
    }

    fn gate_mut(&mut self, k: usize) -> &mut GateController {
        match LstmGate::ALL[k] {
            LstmGate::Input => &mut self.input_gate,
            LstmGate::Forget => self.forget_gate.as_mut().expect(FORGET_GATE),
            LstmGate::Cell => &mut self.cell_gate,
            LstmGate::Output => &mut self.output_gate,
        }
    }
}

/// The cell's gates into the engine's fused blocks (`W_ih` `[D, G·H]`, `b_ih`, `W_hh`
/// `[H, G·H]`, `b_hh`): gate `k` fills columns `k·H..(k+1)·H`.
fn read_fused(cell: &impl RecurrentCell, lay: &Layout, p: &mut [f32]) {
    let (g, h) = (cell.host_cell().shape().gates, cell.hidden_size());
    for proj in [Projection::Input, Projection::Hidden] {
        let w = lay.offset(layout::Param::Cell(proj, Part::Weight));
        let b = lay.offset(layout::Param::Cell(proj, Part::Bias));
        for k in 0..g {
            let l = transform(cell.gate(k), proj);
            let wv = to_vec(l.weight.val());
            for r in 0..wv.len() / h {
                let dst = w + r * g * h + k * h;
                p[dst..dst + h].copy_from_slice(&wv[r * h..(r + 1) * h]);
            }
            if let Some(bias) = &l.bias {
                p[b + k * h..b + (k + 1) * h].copy_from_slice(&to_vec(bias.val()));
            }
        }
    }
}

/// The inverse of [`read_fused`].
fn write_fused(cell: &mut impl RecurrentCell, lay: &Layout, p: &[f32]) {
    let (g, h) = (cell.host_cell().shape().gates, cell.hidden_size());
    for k in 0..g {
        for proj in [Projection::Input, Projection::Hidden] {
            let w = lay.offset(layout::Param::Cell(proj, Part::Weight));
            let b = lay.offset(layout::Param::Cell(proj, Part::Bias));
            let gate = cell.gate_mut(k);
            let l = match proj {
                Projection::Input => &mut gate.input_transform,
                Projection::Hidden => &mut gate.hidden_transform,
            };
            let rows = l.weight.dims()[0];
            let mut wv = vec![0.0f32; rows * h];
            for r in 0..rows {
                let src = w + r * g * h + k * h;
                wv[r * h..(r + 1) * h].copy_from_slice(&p[src..src + h]);
            }
            let mut nl = l.clone();
            nl.weight = set_param(nl.weight, &wv);
            nl.bias = nl
                .bias
                .map(|bias| set_param(bias, &p[b + k * h..b + (k + 1) * h]));
            *l = nl;
        }
    }
}

fn transform(gate: &GateController, proj: Projection) -> &Linear {
    match proj {
        Projection::Input => &gate.input_transform,
        Projection::Hidden => &gate.hidden_transform,
    }
}

/// A recurrent layer feeding an actor head and a critic head, and log σ: what
/// [`GruActorCritic`] and [`LstmActorCritic`] are, and through which they are one
/// [`ActorCritic`]. They stay two structs because checkpoints name the cell's field
/// (`gru.…`, `lstm.…`).
pub trait CellAndHeads: Module + 'static {
    type Cell: RecurrentCell;

    /// The cell, the actor head, the critic head and log σ.
    fn parts(&self) -> (&Self::Cell, &Linear, &Linear, &Param<Tensor<1>>);

    fn parts_mut(
        &mut self,
    ) -> (
        &mut Self::Cell,
        &mut Linear,
        &mut Linear,
        &mut Param<Tensor<1>>,
    );
}

impl<T: CellAndHeads> ActorCritic for T {
    fn hidden_size(&self) -> Option<usize> {
        Some(self.parts().0.state_size())
    }

    fn step(
        &self,
        obs: Tensor<2>,
        hidden: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>) {
        let (cell, actor, critic, _) = self.parts();
        let [b, _] = obs.dims();
        let s = hidden.unwrap_or_else(|| cell.zero_state(b, &obs.device()));
        let s = cell.step(obs, s);
        let h = cell.output(s.clone());
        let mean = actor.forward(h.clone());
        let value = critic.forward(h).squeeze_dim(1);
        (mean, value, Some(s))
    }

    fn sequence(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let (cell, actor, critic, _) = self.parts();
        let hs = cell.output(cell.seq(obs, starts, h0));
        let mean = actor.forward(hs.clone());
        let value = critic.forward(hs).squeeze_dim(2);
        (mean, value)
    }

    fn log_std(&self) -> Tensor<1> {
        self.parts().3.val()
    }

    fn host_net(&self) -> HostNet {
        let (cell, actor, _, _) = self.parts();
        let [obs_dim, _] = cell.gate(0).input_transform.weight.dims();
        let act_dim = actor.weight.dims()[1];
        let net = RecurrentNet::new(cell.host_cell(), obs_dim, act_dim, cell.hidden_size());
        HostNet::Recurrent(net)
    }

    fn host_params(&self) -> Vec<f32> {
        let net = self.host_net();
        let lay = net.layout();
        let mut p = vec![0.0f32; lay.len()];
        let (cell, actor, critic, log_std) = self.parts();
        read_fused(cell, lay, &mut p);
        read_linear(
            actor,
            lay,
            |part| layout::Param::Head(Tower::Actor, part),
            &mut p,
        );
        read_linear(
            critic,
            lay,
            |part| layout::Param::Head(Tower::Critic, part),
            &mut p,
        );
        read_log_std(log_std, lay, &mut p);
        p
    }

    fn with_host_params(mut self, p: &[f32]) -> Self {
        let net = self.host_net();
        let lay = net.layout();
        let (cell, actor, critic, log_std) = self.parts_mut();
        write_fused(cell, lay, p);
        write_linear_in(
            actor,
            lay,
            |part| layout::Param::Head(Tower::Actor, part),
            p,
        );
        write_linear_in(
            critic,
            lay,
            |part| layout::Param::Head(Tower::Critic, part),
            p,
        );
        *log_std = write_log_std(log_std.clone(), lay, p);
        self
    }
}

/// Orthogonal weights (gain 1) and zero biases for every gate, as CleanRL initialises its
/// recurrent cell; `gates` in the order the weights are drawn, which fixes every initial
/// weight of a seed (so it is kept as it was, whatever the layout's gate order).
fn init_gates<'a>(
    gates: impl IntoIterator<Item = &'a mut GateController>,
    obs_dim: usize,
    h: usize,
    rng: &mut impl Rng,
    device: &Device,
) {
    for gate in gates {
        gate.input_transform = orthogonal(obs_dim, h, 1.0, rng, device);
        gate.hidden_transform = orthogonal(h, h, 1.0, rng, device);
    }
}

/// One shared GRU layer feeding an actor head and a critic head (the paper's PPO-GRU).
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
        let g = &mut gru;
        init_gates(
            [&mut g.update_gate, &mut g.reset_gate, &mut g.new_gate],
            obs_dim,
            h,
            rng,
            device,
        );
        Self {
            gru,
            actor_head: orthogonal(h, act_dim, cfg.policy_head_gain, rng, device),
            critic_head: orthogonal(h, 1, cfg.value_head_gain, rng, device),
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            hidden: h,
        }
    }

    /// The underlying burn module, for tests against its own forward.
    pub fn gru(&self) -> &Gru {
        &self.gru
    }
}

impl CellAndHeads for GruActorCritic {
    type Cell = Gru;

    fn parts(&self) -> (&Gru, &Linear, &Linear, &Param<Tensor<1>>) {
        (
            &self.gru,
            &self.actor_head,
            &self.critic_head,
            &self.log_std,
        )
    }

    fn parts_mut(&mut self) -> (&mut Gru, &mut Linear, &mut Linear, &mut Param<Tensor<1>>) {
        let Self {
            gru,
            actor_head,
            critic_head,
            log_std,
            ..
        } = self;
        (gru, actor_head, critic_head, log_std)
    }
}

/// One shared LSTM layer feeding an actor head and a critic head (PPO-LSTM): the GRU
/// policy's architecture with the other cell. Its recurrent state is `[h | c]` (`2H`
/// values a row), so the trainer and the controller carry it as they carry the GRU's `h`.
#[derive(Module, Debug)]
pub struct LstmActorCritic {
    lstm: Lstm,
    actor_head: Linear,
    critic_head: Linear,
    log_std: Param<Tensor<1>>,
    hidden: usize,
}

impl LstmActorCritic {
    /// A fresh network; all initial weights come from `rng`. No forget-gate bias of 1:
    /// the GRU gets no such adjustment either.
    pub fn new(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Self {
        let h = cfg.lstm_hidden;
        let mut lstm = LstmConfig::new(obs_dim, h, true).init(device);
        let Lstm {
            input_gate,
            forget_gate,
            output_gate,
            cell_gate,
            ..
        } = &mut lstm;
        let forget = forget_gate.as_mut().expect(FORGET_GATE);
        init_gates(
            [input_gate, forget, cell_gate, output_gate],
            obs_dim,
            h,
            rng,
            device,
        );
        Self {
            lstm,
            actor_head: orthogonal(h, act_dim, cfg.policy_head_gain, rng, device),
            critic_head: orthogonal(h, 1, cfg.value_head_gain, rng, device),
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            hidden: h,
        }
    }

    /// The underlying burn module, for tests against its own forward.
    pub fn lstm(&self) -> &Lstm {
        &self.lstm
    }
}

impl CellAndHeads for LstmActorCritic {
    type Cell = Lstm;

    fn parts(&self) -> (&Lstm, &Linear, &Linear, &Param<Tensor<1>>) {
        (
            &self.lstm,
            &self.actor_head,
            &self.critic_head,
            &self.log_std,
        )
    }

    fn parts_mut(&mut self) -> (&mut Lstm, &mut Linear, &mut Linear, &mut Param<Tensor<1>>) {
        let Self {
            lstm,
            actor_head,
            critic_head,
            log_std,
            ..
        } = self;
        (lstm, actor_head, critic_head, log_std)
    }
}
