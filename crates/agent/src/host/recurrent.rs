//! One recurrent layer over whole sequences with per-step resets, its hand-written
//! backpropagation through time, and linear actor and critic heads on its output: the
//! part of PPO-GRU and PPO-LSTM that does not depend on the cell. A cell ([`Cell`]: the
//! GRU's in [`super::gru`], the LSTM's in [`super::lstm`]) supplies only one row's step
//! from its fused gate pre-activations, and that step's backward.
//!
//! The recurrent state the engine carries is `[h | c]` per row: `h` (`H` values, what the
//! heads and `W_hh` see) and the blocks the cell carries besides it (the LSTM's `c`; none
//! for the GRU). Before every step the state is multiplied by `1 − start`, zeroing it
//! exactly where an episode begins inside a sequence.
//!
//! The work is arranged so that the large products are few: one input projection for
//! every step at once, one fused `[B, H] × [H, G·H]` product per step forward and one
//! `[B, G·H] × [G·H, H]` per step backward, and the weight gradients as two big products
//! after the time loop.

use super::heads::Heads;
use super::layout::{Layout, Param, Part, Projection};
use super::linalg::{add_bias, add_column_sums, matmul, matmul_nt, matmul_nt_add, matmul_tn};
use super::small::{Packed, matmul_packed};

/// Sequences at least this long pack `W_hh` once for their per-step products.
const PACK_FROM_STEPS: usize = 8;

/// The sizes of a cell's buffers, in blocks of `H` values.
#[derive(Clone, Copy, Debug)]
pub struct CellShape {
    /// The prefix of its parameters' names (`"gru"`).
    pub name: &'static str,
    /// Gates fused in each projection.
    pub gates: usize,
    /// State blocks carried besides `h`.
    pub carry: usize,
    /// Blocks a step keeps for its backward besides the activated gates.
    pub saved: usize,
    /// Whether `h'` depends on `h` other than through `W_hh` (the GRU's `z ⊙ h`): the
    /// gradient through `W_hh` is then added to that direct part.
    pub direct_h: bool,
    /// Whether the gradient w.r.t. the input projection differs from that w.r.t. the
    /// hidden one (in the GRU `r` scales only `U_n h`); when not, one buffer serves both.
    pub input_grad: bool,
}

/// One row's step, in: the input projection `W_ih x + b_ih` and the hidden projection
/// `W_hh h + b_hh` (`G·H` each, gates in the cell's order), and the state it starts from
/// (after the reset mask): `h`, and `c` (`carry·H`).
pub struct StepIn<'a> {
    pub gi: &'a [f32],
    pub gh: &'a [f32],
    pub h: &'a [f32],
    pub c: &'a [f32],
}

/// One row's step, out: the activated gates (`G·H`), what else the backward needs
/// (`saved·H`), and the next state.
pub struct StepOut<'a> {
    pub gates: &'a mut [f32],
    pub saved: &'a mut [f32],
    pub h: &'a mut [f32],
    pub c: &'a mut [f32],
}

/// One row's step back, in: the gradients w.r.t. the step's outputs `h'` and `c'`, and
/// the step's [`StepIn`] state and [`StepOut`] gates and saved values.
pub struct BackIn<'a> {
    pub dh: &'a [f32],
    pub dc: &'a [f32],
    pub h: &'a [f32],
    pub c: &'a [f32],
    pub gates: &'a [f32],
    pub saved: &'a [f32],
}

/// One row's step back, out: the gradients w.r.t. the hidden projection (`G·H`), the
/// input projection (when [`CellShape::input_grad`]; otherwise empty), and the step's
/// incoming `h` other than through `W_hh` (when [`CellShape::direct_h`]) and `c`.
pub struct BackOut<'a> {
    pub dgh: &'a mut [f32],
    pub dgi: &'a mut [f32],
    pub dh: &'a mut [f32],
    pub dc: &'a mut [f32],
}

/// A recurrent cell's arithmetic on one row.
pub trait Cell: std::fmt::Debug + Sync {
    fn shape(&self) -> CellShape;
    fn forward(&self, input: StepIn, out: StepOut);
    fn backward(&self, input: BackIn, out: BackOut);
}

/// A recurrent layer of `cell` feeding linear heads, on the parameters of
/// [`Layout::recurrent`].
#[derive(Clone, Debug)]
pub struct RecurrentNet {
    cell: &'static dyn Cell,
    obs_dim: usize,
    hidden: usize,
    w_ih: usize,
    b_ih: usize,
    w_hh: usize,
    b_hh: usize,
    heads: Heads,
    layout: Layout,
}

/// What the backward pass needs from the forward pass, all time-major (`row = t·B + b`).
pub struct RecurrentCache {
    steps: usize,
    batch: usize,
    /// `h` and `c` each step started from, after the reset mask: `[T·B, H]` and
    /// `[T·B, carry·H]`.
    h_in: Vec<f32>,
    c_in: Vec<f32>,
    /// `h` and `c` after each step.
    h_out: Vec<f32>,
    c_out: Vec<f32>,
    /// Activated gates of each step: `[T·B, G·H]`.
    gates: Vec<f32>,
    /// What the cell kept of each step: `[T·B, saved·H]`.
    saved: Vec<f32>,
}

impl RecurrentNet {
    pub fn new(cell: &'static dyn Cell, obs_dim: usize, act_dim: usize, hidden: usize) -> Self {
        let shape = cell.shape();
        let layout = Layout::recurrent(shape.name, shape.gates, obs_dim, hidden, act_dim);
        let at = |proj, part| layout.offset(Param::Cell(proj, part));
        Self {
            cell,
            obs_dim,
            hidden,
            w_ih: at(Projection::Input, Part::Weight),
            b_ih: at(Projection::Input, Part::Bias),
            w_hh: at(Projection::Hidden, Part::Weight),
            b_hh: at(Projection::Hidden, Part::Bias),
            heads: Heads::new(&layout, hidden, act_dim),
            layout,
        }
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Values of recurrent state per row: `h` and the carried blocks.
    pub fn state_size(&self) -> usize {
        (1 + self.cell.shape().carry) * self.hidden
    }

    /// Sequences of `steps` × `batch` rows, time-major: `x` `[T·B, D]`, `starts` `[T·B]`
    /// (1 where the state is zeroed before the step), `s0` `[B, S]` (`h | c` per row).
    /// Fills means `[T·B, A]` and values `[T·B]`.
    #[allow(clippy::too_many_arguments)]
    pub fn forward(
        &self,
        p: &[f32],
        x: &[f32],
        starts: &[f32],
        s0: &[f32],
        steps: usize,
        batch: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) -> RecurrentCache {
        let (d, h) = (self.obs_dim, self.hidden);
        let shape = self.cell.shape();
        let (gw, cw, sw) = (shape.gates * h, shape.carry * h, shape.saved * h);
        let rows = steps * batch;
        let mut gi = vec![0.0f32; rows * gw];
        matmul(&mut gi, x, &p[self.w_ih..self.w_ih + d * gw], rows, d, gw);
        add_bias(&mut gi, &p[self.b_ih..self.b_ih + gw]);
        let mut cache = RecurrentCache {
            steps,
            batch,
            h_in: vec![0.0; rows * h],
            c_in: vec![0.0; rows * cw],
            h_out: vec![0.0; rows * h],
            c_out: vec![0.0; rows * cw],
            gates: vec![0.0; rows * gw],
            saved: vec![0.0; rows * sw],
        };
        let w_hh = &p[self.w_hh..self.w_hh + h * gw];
        let b_hh = &p[self.b_hh..self.b_hh + gw];
        let mut gh = vec![0.0f32; batch * gw];
        // Packing pays off over a sequence; a single step (a rollout) uses gemm directly.
        let packed = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, h, gw, false));
        for t in 0..steps {
            let r0 = t * batch;
            for b in 0..batch {
                let keep = 1.0 - starts[r0 + b];
                let r = r0 + b;
                let (prev_h, prev_c): (&[f32], &[f32]) = if t == 0 {
                    s0[b * (h + cw)..(b + 1) * (h + cw)].split_at(h)
                } else {
                    let q = r - batch;
                    (
                        &cache.h_out[q * h..(q + 1) * h],
                        &cache.c_out[q * cw..(q + 1) * cw],
                    )
                };
                for (o, v) in cache.h_in[r * h..(r + 1) * h].iter_mut().zip(prev_h) {
                    *o = v * keep;
                }
                for (o, v) in cache.c_in[r * cw..(r + 1) * cw].iter_mut().zip(prev_c) {
                    *o = v * keep;
                }
            }
            let h_in = &cache.h_in[r0 * h..(r0 + batch) * h];
            match &packed {
                Some(w) => matmul_packed(&mut gh, h_in, batch, w, false),
                None => matmul(&mut gh, h_in, w_hh, batch, h, gw),
            }
            add_bias(&mut gh, b_hh);
            for b in 0..batch {
                let r = r0 + b;
                self.cell.forward(
                    StepIn {
                        gi: &gi[r * gw..(r + 1) * gw],
                        gh: &gh[b * gw..(b + 1) * gw],
                        h: &cache.h_in[r * h..(r + 1) * h],
                        c: &cache.c_in[r * cw..(r + 1) * cw],
                    },
                    StepOut {
                        gates: &mut cache.gates[r * gw..(r + 1) * gw],
                        saved: &mut cache.saved[r * sw..(r + 1) * sw],
                        h: &mut cache.h_out[r * h..(r + 1) * h],
                        c: &mut cache.c_out[r * cw..(r + 1) * cw],
                    },
                );
            }
        }
        self.heads.forward(p, &cache.h_out, rows, mean, value);
        cache
    }

    /// One step for a batch (a rollout): `state` `[B, S]` is replaced by the next state
    /// (no reset applied: the caller zeroes a finished episode's state).
    pub fn step(
        &self,
        p: &[f32],
        x: &[f32],
        state: &mut [f32],
        batch: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) {
        let starts = vec![0.0f32; batch];
        let cache = self.forward(p, x, &starts, state, 1, batch, mean, value);
        let h = self.hidden;
        let cw = self.state_size() - h;
        for b in 0..batch {
            let (hs, cs) = state[b * (h + cw)..(b + 1) * (h + cw)].split_at_mut(h);
            hs.copy_from_slice(&cache.h_out[b * h..(b + 1) * h]);
            cs.copy_from_slice(&cache.c_out[b * cw..(b + 1) * cw]);
        }
    }

    /// The state `[T·B, state_size]` (`h | c`) each step of a forward pass started from,
    /// after the reset mask: where a later window of the same sequences starts.
    #[allow(clippy::too_many_arguments)]
    pub fn states(
        &self,
        p: &[f32],
        x: &[f32],
        starts: &[f32],
        s0: &[f32],
        steps: usize,
        batch: usize,
        act_dim: usize,
    ) -> Vec<f32> {
        let rows = steps * batch;
        let (mut mean, mut value) = (vec![0.0f32; rows * act_dim], vec![0.0f32; rows]);
        let cache = self.forward(p, x, starts, s0, steps, batch, &mut mean, &mut value);
        let (h, cw) = (self.hidden, self.state_size() - self.hidden);
        let mut out = Vec::with_capacity(rows * (h + cw));
        for r in 0..rows {
            out.extend_from_slice(&cache.h_in[r * h..(r + 1) * h]);
            out.extend_from_slice(&cache.c_in[r * cw..(r + 1) * cw]);
        }
        out
    }

    /// Backpropagation through time. Given the gradients w.r.t. the means `[T·B, A]` and
    /// values `[T·B]`, writes the gradients of every parameter but log σ into `grad`
    /// (weights overwritten, biases accumulated into).
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        p: &[f32],
        x: &[f32],
        starts: &[f32],
        cache: &RecurrentCache,
        d_mean: &[f32],
        d_value: &[f32],
        grad: &mut [f32],
    ) {
        let (d, h) = (self.obs_dim, self.hidden);
        let shape = self.cell.shape();
        let (gw, cw, sw) = (shape.gates * h, shape.carry * h, shape.saved * h);
        let (steps, batch) = (cache.steps, cache.batch);
        let rows = steps * batch;
        // Gradient w.r.t. each step's output from the heads: [T·B, H].
        let d_out = self
            .heads
            .backward(p, &cache.h_out, d_mean, d_value, rows, grad);

        let w_hh = &p[self.w_hh..self.w_hh + h * gw];
        let packed_t = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, gw, h, true));
        let mut dgh = vec![0.0f32; rows * gw];
        let mut dgi = vec![0.0f32; if shape.input_grad { rows * gw } else { 0 }];
        let gi_w = if shape.input_grad { gw } else { 0 };
        // Carried gradients w.r.t. the state entering step t+1 (before its mask).
        let mut carry_h = vec![0.0f32; batch * h];
        let mut carry_c = vec![0.0f32; batch * cw];
        let mut dh = vec![0.0f32; batch * h];
        let mut dh_in = vec![0.0f32; batch * h];
        let mut dc_in = vec![0.0f32; batch * cw];
        for t in (0..steps).rev() {
            let r0 = t * batch;
            for (o, (u, c)) in dh
                .iter_mut()
                .zip(d_out[r0 * h..(r0 + batch) * h].iter().zip(&carry_h))
            {
                *o = u + c;
            }
            for b in 0..batch {
                let r = r0 + b;
                self.cell.backward(
                    BackIn {
                        dh: &dh[b * h..(b + 1) * h],
                        dc: &carry_c[b * cw..(b + 1) * cw],
                        h: &cache.h_in[r * h..(r + 1) * h],
                        c: &cache.c_in[r * cw..(r + 1) * cw],
                        gates: &cache.gates[r * gw..(r + 1) * gw],
                        saved: &cache.saved[r * sw..(r + 1) * sw],
                    },
                    BackOut {
                        dgh: &mut dgh[r * gw..(r + 1) * gw],
                        dgi: &mut dgi[r * gi_w..(r + 1) * gi_w],
                        dh: &mut dh_in[b * h..(b + 1) * h],
                        dc: &mut dc_in[b * cw..(b + 1) * cw],
                    },
                );
            }
            if t == 0 {
                break; // the gradient w.r.t. the initial state is not needed
            }
            let dg = &dgh[r0 * gw..(r0 + batch) * gw];
            match (&packed_t, shape.direct_h) {
                (Some(wt), add) => matmul_packed(&mut dh_in, dg, batch, wt, add),
                (None, true) => matmul_nt_add(&mut dh_in, dg, w_hh, batch, gw, h),
                (None, false) => matmul_nt(&mut dh_in, dg, w_hh, batch, gw, h),
            }
            for b in 0..batch {
                let keep = 1.0 - starts[r0 + b];
                let (hs, cs) = (b * h..(b + 1) * h, b * cw..(b + 1) * cw);
                for (c, v) in carry_h[hs.clone()].iter_mut().zip(&dh_in[hs]) {
                    *c = v * keep;
                }
                for (c, v) in carry_c[cs.clone()].iter_mut().zip(&dc_in[cs]) {
                    *c = v * keep;
                }
            }
        }
        matmul_tn(
            &mut grad[self.w_hh..self.w_hh + h * gw],
            &cache.h_in,
            &dgh,
            h,
            rows,
            gw,
        );
        add_column_sums(&mut grad[self.b_hh..self.b_hh + gw], &dgh, gw);
        let dgi = if shape.input_grad { &dgi } else { &dgh };
        matmul_tn(
            &mut grad[self.w_ih..self.w_ih + d * gw],
            x,
            dgi,
            d,
            rows,
            gw,
        );
        add_column_sums(&mut grad[self.b_ih..self.b_ih + gw], dgi, gw);
    }
}

/// `x` cut into its `N` gate blocks, in the cell's gate order.
pub(super) fn blocks<const N: usize>(x: &[f32]) -> [&[f32]; N] {
    let n = x.len() / N;
    std::array::from_fn(|k| &x[k * n..(k + 1) * n])
}

/// [`blocks`], mutable.
pub(super) fn blocks_mut<const N: usize>(x: &mut [f32]) -> [&mut [f32]; N] {
    let n = x.len() / N;
    let mut rest = x;
    std::array::from_fn(|_| {
        let (first, tail) = std::mem::take(&mut rest).split_at_mut(n);
        rest = tail;
        first
    })
}
