//! One LSTM layer over whole sequences with per-step resets, and its hand-written
//! backpropagation through time; linear actor and critic heads on its output (issue 16's
//! PPO-LSTM, the GRU's twin).
//!
//! The cell is PyTorch's and burn's `Lstm`: `i = σ(W_i x + b_ii + U_i h + b_hi)`, and so
//! `f`, `o` (σ) and `g` (tanh) with their own weights; `c' = f ⊙ c + i ⊙ g`,
//! `h' = o ⊙ tanh(c')`, where `h` and `c` are the previous state times `1 − start`.
//!
//! The recurrent state the engine carries is `[h | c]`, `2H` values a row, so the
//! rollout, the minibatches' initial states and the controller treat it as they treat
//! the GRU's `h`. The work is arranged as the GRU's: one input projection for every step,
//! one fused `[B, H] × [H, 4H]` product per step forward and one `[B, 4H] × [4H, H]` per
//! step backward, the weight gradients as two big products after the time loop.

use super::heads::Heads;
use super::linalg::{add_bias, add_column_sums, matmul, sigmoid, tanh};
use super::small::{Packed, matmul_packed};
use super::{Layout, Segment};
use multiversion::multiversion;

/// Sequences at least this long pack `W_hh` once for their per-step products.
const PACK_FROM_STEPS: usize = 8;

#[derive(Clone, Debug)]
pub struct LstmNet {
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
pub struct LstmCache {
    steps: usize,
    batch: usize,
    /// `h` and `c` each step started from, after the reset mask: `[T·B, H]` each.
    h_in: Vec<f32>,
    c_in: Vec<f32>,
    /// `h` and `c` after each step: `[T·B, H]` each.
    h_out: Vec<f32>,
    c_out: Vec<f32>,
    /// `tanh(c')` of each step: `[T·B, H]`.
    tanh_c: Vec<f32>,
    /// Activated gates `i | f | g | o` of each step: `[T·B, 4H]`.
    gates: Vec<f32>,
}

/// One step's gate arithmetic for one row: from the summed input and hidden projections
/// `a` (`4H`) and the previous cell state to the gates and the next state.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn cell_row(
    gi: &[f32],
    gh: &[f32],
    c: &[f32],
    gates: &mut [f32],
    c_next: &mut [f32],
    tanh_c: &mut [f32],
    h_next: &mut [f32],
) {
    let n_h = c.len();
    for j in 0..n_h {
        let i = sigmoid(gi[j] + gh[j]);
        let f = sigmoid(gi[n_h + j] + gh[n_h + j]);
        let g = tanh(gi[2 * n_h + j] + gh[2 * n_h + j]);
        let o = sigmoid(gi[3 * n_h + j] + gh[3 * n_h + j]);
        gates[j] = i;
        gates[n_h + j] = f;
        gates[2 * n_h + j] = g;
        gates[3 * n_h + j] = o;
        let cn = f * c[j] + i * g;
        let tc = tanh(cn);
        c_next[j] = cn;
        tanh_c[j] = tc;
        h_next[j] = o * tc;
    }
}

/// One step back through the cell for one row. In: `dh` and `dc` (w.r.t. the step's
/// outputs `h'` and `c'`). Out: `da` (w.r.t. the gates' pre-activations, `i | f | g | o`,
/// the same for the input and the hidden projection) and `dc_prev` (w.r.t. the step's
/// incoming `c`, the path that skips the gates).
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn cell_row_backward(
    dh: &[f32],
    dc: &[f32],
    c: &[f32],
    gates: &[f32],
    tanh_c: &[f32],
    da: &mut [f32],
    dc_prev: &mut [f32],
) {
    let n_h = c.len();
    for j in 0..n_h {
        let (i, f, g, o) = (
            gates[j],
            gates[n_h + j],
            gates[2 * n_h + j],
            gates[3 * n_h + j],
        );
        let tc = tanh_c[j];
        let dct = dc[j] + dh[j] * o * (1.0 - tc * tc);
        da[j] = dct * g * i * (1.0 - i);
        da[n_h + j] = dct * c[j] * f * (1.0 - f);
        da[2 * n_h + j] = dct * i * (1.0 - g * g);
        da[3 * n_h + j] = dh[j] * tc * o * (1.0 - o);
        dc_prev[j] = dct * f;
    }
}

impl LstmNet {
    /// Layout: LSTM (`W_ih`, `b_ih`, `W_hh`, `b_hh`, gates `i | f | g | o`), actor head,
    /// log σ, then (critic group) the critic head.
    pub fn new(obs_dim: usize, act_dim: usize, hidden: usize) -> Self {
        let mut s: Vec<Segment> = Vec::new();
        let h4 = 4 * hidden;
        let w_ih = Layout::push(&mut s, "lstm.w_ih".into(), vec![obs_dim, h4]);
        let b_ih = Layout::push(&mut s, "lstm.b_ih".into(), vec![h4]);
        let w_hh = Layout::push(&mut s, "lstm.w_hh".into(), vec![hidden, h4]);
        let b_hh = Layout::push(&mut s, "lstm.b_hh".into(), vec![h4]);
        let (heads, critic_start) = Heads::push(&mut s, hidden, act_dim);
        Self {
            obs_dim,
            hidden,
            w_ih,
            b_ih,
            w_hh,
            b_hh,
            heads,
            layout: Layout {
                segments: s,
                critic_start,
            },
        }
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The LSTM's width `H` (its recurrent state is `2H`: `h` and `c`).
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Size of the recurrent state the engine carries: `[h | c]`.
    pub fn state_size(&self) -> usize {
        2 * self.hidden
    }

    /// Sequences of `steps` × `batch` rows, time-major: `x` `[T·B, D]`, `starts` `[T·B]`
    /// (1 where the state is zeroed before the step), `s0` `[B, 2H]` (`h | c` per row).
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
    ) -> LstmCache {
        let (d, h) = (self.obs_dim, self.hidden);
        let h4 = 4 * h;
        let rows = steps * batch;
        let mut gi = vec![0.0f32; rows * h4];
        let w_ih = &p[self.w_ih..self.w_ih + d * h4];
        matmul(&mut gi, x, w_ih, rows, d, h4, false, false, false);
        add_bias(&mut gi, &p[self.b_ih..self.b_ih + h4]);
        let mut cache = LstmCache {
            steps,
            batch,
            h_in: vec![0.0; rows * h],
            c_in: vec![0.0; rows * h],
            h_out: vec![0.0; rows * h],
            c_out: vec![0.0; rows * h],
            tanh_c: vec![0.0; rows * h],
            gates: vec![0.0; rows * h4],
        };
        let w_hh = &p[self.w_hh..self.w_hh + h * h4];
        let b_hh = &p[self.b_hh..self.b_hh + h4];
        let mut gh = vec![0.0f32; batch * h4];
        // Packing pays off over a sequence; a single step (a rollout) uses gemm directly.
        let packed = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, h, h4, false));
        for t in 0..steps {
            let r0 = t * batch;
            for b in 0..batch {
                let keep = 1.0 - starts[r0 + b];
                let (prev_h, prev_c): (&[f32], &[f32]) = if t == 0 {
                    let row = &s0[b * 2 * h..(b + 1) * 2 * h];
                    row.split_at(h)
                } else {
                    let r = r0 - batch + b;
                    (
                        &cache.h_out[r * h..(r + 1) * h],
                        &cache.c_out[r * h..(r + 1) * h],
                    )
                };
                let r = r0 + b;
                for (o, v) in cache.h_in[r * h..(r + 1) * h].iter_mut().zip(prev_h) {
                    *o = v * keep;
                }
                for (o, v) in cache.c_in[r * h..(r + 1) * h].iter_mut().zip(prev_c) {
                    *o = v * keep;
                }
            }
            let h_in = &cache.h_in[r0 * h..(r0 + batch) * h];
            match &packed {
                Some(w) => matmul_packed(&mut gh, h_in, batch, w, false),
                None => matmul(&mut gh, h_in, w_hh, batch, h, h4, false, false, false),
            }
            add_bias(&mut gh, b_hh);
            for b in 0..batch {
                let r = r0 + b;
                cell_row(
                    &gi[r * h4..(r + 1) * h4],
                    &gh[b * h4..(b + 1) * h4],
                    &cache.c_in[r * h..(r + 1) * h],
                    &mut cache.gates[r * h4..(r + 1) * h4],
                    &mut cache.c_out[r * h..(r + 1) * h],
                    &mut cache.tanh_c[r * h..(r + 1) * h],
                    &mut cache.h_out[r * h..(r + 1) * h],
                );
            }
        }
        self.heads.forward(p, &cache.h_out, rows, mean, value);
        cache
    }

    /// One step for a batch (a rollout): `state` `[B, 2H]` is replaced by the next state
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
        let h = self.hidden;
        let starts = vec![0.0f32; batch];
        let cache = self.forward(p, x, &starts, state, 1, batch, mean, value);
        for b in 0..batch {
            let (hs, cs) = state[b * 2 * h..(b + 1) * 2 * h].split_at_mut(h);
            hs.copy_from_slice(&cache.h_out[b * h..(b + 1) * h]);
            cs.copy_from_slice(&cache.c_out[b * h..(b + 1) * h]);
        }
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
        cache: &LstmCache,
        d_mean: &[f32],
        d_value: &[f32],
        grad: &mut [f32],
    ) {
        let (d, h) = (self.obs_dim, self.hidden);
        let h4 = 4 * h;
        let (steps, batch) = (cache.steps, cache.batch);
        let rows = steps * batch;
        // Gradient w.r.t. each step's output from the heads: [T·B, H].
        let d_out = self
            .heads
            .backward(p, &cache.h_out, d_mean, d_value, rows, grad);

        let w_hh = &p[self.w_hh..self.w_hh + h * h4];
        let packed_t = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, h4, h, true));
        let mut da = vec![0.0f32; rows * h4];
        // Carried gradients w.r.t. the state entering step t+1 (before its mask), [B, H].
        let mut carry_h = vec![0.0f32; batch * h];
        let mut carry_c = vec![0.0f32; batch * h];
        let mut dh = vec![0.0f32; batch * h];
        let mut dh_in = vec![0.0f32; batch * h];
        let mut dc_in = vec![0.0f32; batch * h];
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
                cell_row_backward(
                    &dh[b * h..(b + 1) * h],
                    &carry_c[b * h..(b + 1) * h],
                    &cache.c_in[r * h..(r + 1) * h],
                    &cache.gates[r * h4..(r + 1) * h4],
                    &cache.tanh_c[r * h..(r + 1) * h],
                    &mut da[r * h4..(r + 1) * h4],
                    &mut dc_in[b * h..(b + 1) * h],
                );
            }
            if t == 0 {
                break; // the gradient w.r.t. the initial state is not needed
            }
            let dg = &da[r0 * h4..(r0 + batch) * h4];
            match &packed_t {
                Some(wt) => matmul_packed(&mut dh_in, dg, batch, wt, false),
                None => matmul(&mut dh_in, dg, w_hh, batch, h4, h, false, true, false),
            }
            for b in 0..batch {
                let keep = 1.0 - starts[r0 + b];
                let span = b * h..(b + 1) * h;
                for (c, v) in carry_h[span.clone()].iter_mut().zip(&dh_in[span.clone()]) {
                    *c = v * keep;
                }
                for (c, v) in carry_c[span.clone()].iter_mut().zip(&dc_in[span]) {
                    *c = v * keep;
                }
            }
        }
        matmul(
            &mut grad[self.w_hh..self.w_hh + h * h4],
            &cache.h_in,
            &da,
            h,
            rows,
            h4,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.b_hh..self.b_hh + h4], &da, h4);
        matmul(
            &mut grad[self.w_ih..self.w_ih + d * h4],
            x,
            &da,
            d,
            rows,
            h4,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.b_ih..self.b_ih + h4], &da, h4);
    }
}
