//! One GRU layer over whole sequences with per-step resets, and its hand-written
//! backpropagation through time; linear actor and critic heads on its output.
//!
//! The cell is PyTorch's (`reset_after`), as burn's `Gru` with `reset_after = true`:
//! `r = σ(W_r x + b_ir + U_r h + b_hr)`, `z = σ(W_z x + b_iz + U_z h + b_hz)`,
//! `n = tanh(W_n x + b_in + r ⊙ (U_n h + b_hn))`, `h' = (1 − z) ⊙ n + z ⊙ h`, where `h` is
//! the previous state times `1 − start`.
//!
//! The work is arranged so that the large products are few: one input projection for
//! every step at once, one fused `[B, H] × [H, 3H]` product per step forward and one
//! `[B, 3H] × [3H, H]` per step backward, and the weight gradients as two big products
//! after the time loop.

use super::heads::Heads;
use super::linalg::{add_bias, add_column_sums, matmul, sigmoid, tanh};
use super::small::{Packed, matmul_packed};
use super::{Layout, Segment};
use multiversion::multiversion;

/// Sequences at least this long pack `W_hh` once for their per-step products.
const PACK_FROM_STEPS: usize = 8;

#[derive(Clone, Debug)]
pub struct GruNet {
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
pub struct GruCache {
    steps: usize,
    batch: usize,
    /// The state each step started from, after the reset mask: `[T·B, H]`.
    h_in: Vec<f32>,
    /// The state after each step: `[T·B, H]`.
    h_out: Vec<f32>,
    /// Gates `r | z | n` of each step: `[T·B, 3H]`.
    gates: Vec<f32>,
    /// `U_n h + b_hn` of each step: `[T·B, H]`.
    hn: Vec<f32>,
}

/// One step's gate arithmetic for one row: from the input and hidden projections to the
/// gates and the next state.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn cell_row(
    gi: &[f32],
    gh: &[f32],
    h: &[f32],
    gates: &mut [f32],
    hn: &mut [f32],
    h_next: &mut [f32],
) {
    let n_h = h.len();
    let (gi_r, rest) = gi.split_at(n_h);
    let (gi_z, gi_n) = rest.split_at(n_h);
    let (gh_r, rest) = gh.split_at(n_h);
    let (gh_z, gh_n) = rest.split_at(n_h);
    let (g_r, rest) = gates.split_at_mut(n_h);
    let (g_z, g_n) = rest.split_at_mut(n_h);
    for j in 0..n_h {
        let r = sigmoid(gi_r[j] + gh_r[j]);
        let z = sigmoid(gi_z[j] + gh_z[j]);
        let n = tanh(gi_n[j] + r * gh_n[j]);
        g_r[j] = r;
        g_z[j] = z;
        g_n[j] = n;
        hn[j] = gh_n[j];
        h_next[j] = (1.0 - z) * n + z * h[j];
    }
}

/// One step back through the cell for one row. In: `dh` (w.r.t. the step's output).
/// Out: `dgh` (w.r.t. `U h + b_h`, `r | z | n`), `dgi_n` (w.r.t. `W_n x + b_in`; the `r`
/// and `z` parts equal `dgh`'s) and `dh_direct = dh ⊙ z` (the path to `h` that skips `U`).
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn cell_row_backward(
    dh: &[f32],
    h: &[f32],
    gates: &[f32],
    hn: &[f32],
    dgh: &mut [f32],
    dgi_n: &mut [f32],
    dh_direct: &mut [f32],
) {
    let n_h = h.len();
    let (g_r, rest) = gates.split_at(n_h);
    let (g_z, g_n) = rest.split_at(n_h);
    let (d_r, rest) = dgh.split_at_mut(n_h);
    let (d_z, d_n) = rest.split_at_mut(n_h);
    for j in 0..n_h {
        let (r, z, n) = (g_r[j], g_z[j], g_n[j]);
        let g = dh[j];
        let dan = g * (1.0 - z) * (1.0 - n * n);
        let daz = g * (h[j] - n) * z * (1.0 - z);
        let dar = dan * hn[j] * r * (1.0 - r);
        d_r[j] = dar;
        d_z[j] = daz;
        d_n[j] = dan * r;
        dgi_n[j] = dan;
        dh_direct[j] = g * z;
    }
}

impl GruNet {
    /// Layout: GRU (`W_ih`, `b_ih`, `W_hh`, `b_hh`, gates `r | z | n`), actor head, log σ,
    /// then (critic group) the critic head.
    pub fn new(obs_dim: usize, act_dim: usize, hidden: usize) -> Self {
        let mut s: Vec<Segment> = Vec::new();
        let h3 = 3 * hidden;
        let w_ih = Layout::push(&mut s, "gru.w_ih".into(), vec![obs_dim, h3]);
        let b_ih = Layout::push(&mut s, "gru.b_ih".into(), vec![h3]);
        let w_hh = Layout::push(&mut s, "gru.w_hh".into(), vec![hidden, h3]);
        let b_hh = Layout::push(&mut s, "gru.b_hh".into(), vec![h3]);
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

    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Sequences of `steps` × `batch` rows, time-major: `x` `[T·B, D]`, `starts` `[T·B]`
    /// (1 where the state is zeroed before the step), `h0` `[B, H]`. Fills means
    /// `[T·B, A]` and values `[T·B]`.
    #[allow(clippy::too_many_arguments)]
    pub fn forward(
        &self,
        p: &[f32],
        x: &[f32],
        starts: &[f32],
        h0: &[f32],
        steps: usize,
        batch: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) -> GruCache {
        let (d, h) = (self.obs_dim, self.hidden);
        let h3 = 3 * h;
        let rows = steps * batch;
        let mut gi = vec![0.0f32; rows * h3];
        matmul(
            &mut gi,
            x,
            &p[self.w_ih..self.w_ih + d * h3],
            rows,
            d,
            h3,
            false,
            false,
            false,
        );
        add_bias(&mut gi, &p[self.b_ih..self.b_ih + h3]);
        let mut cache = GruCache {
            steps,
            batch,
            h_in: vec![0.0; rows * h],
            h_out: vec![0.0; rows * h],
            gates: vec![0.0; rows * h3],
            hn: vec![0.0; rows * h],
        };
        let w_hh = &p[self.w_hh..self.w_hh + h * h3];
        let b_hh = &p[self.b_hh..self.b_hh + h3];
        let mut gh = vec![0.0f32; batch * h3];
        // Packing pays off over a sequence; a single step (a rollout) uses gemm directly.
        let packed = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, h, h3, false));
        for t in 0..steps {
            let r0 = t * batch;
            {
                let prev: &[f32] = if t == 0 {
                    h0
                } else {
                    &cache.h_out[(r0 - batch) * h..r0 * h]
                };
                let h_in = &mut cache.h_in[r0 * h..(r0 + batch) * h];
                for b in 0..batch {
                    let keep = 1.0 - starts[r0 + b];
                    for (o, v) in h_in[b * h..(b + 1) * h]
                        .iter_mut()
                        .zip(&prev[b * h..(b + 1) * h])
                    {
                        *o = v * keep;
                    }
                }
            }
            let h_in = &cache.h_in[r0 * h..(r0 + batch) * h];
            match &packed {
                Some(w) => matmul_packed(&mut gh, h_in, batch, w, false),
                None => matmul(&mut gh, h_in, w_hh, batch, h, h3, false, false, false),
            }
            add_bias(&mut gh, b_hh);
            for b in 0..batch {
                let r = r0 + b;
                cell_row(
                    &gi[r * h3..(r + 1) * h3],
                    &gh[b * h3..(b + 1) * h3],
                    &h_in[b * h..(b + 1) * h],
                    &mut cache.gates[r * h3..(r + 1) * h3],
                    &mut cache.hn[r * h..(r + 1) * h],
                    &mut cache.h_out[r * h..(r + 1) * h],
                );
            }
        }
        self.heads.forward(p, &cache.h_out, rows, mean, value);
        cache
    }

    /// The last step's state of a forward pass: `[B, H]`.
    pub fn final_state<'a>(&self, cache: &'a GruCache) -> &'a [f32] {
        let h = self.hidden;
        let rows = cache.steps * cache.batch;
        &cache.h_out[(rows - cache.batch) * h..rows * h]
    }

    /// One step for a batch (a rollout): `h` `[B, H]` is replaced by the next state (no
    /// reset applied: the caller zeroes a finished episode's state).
    pub fn step(
        &self,
        p: &[f32],
        x: &[f32],
        h: &mut [f32],
        batch: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) {
        let starts = vec![0.0f32; batch];
        let cache = self.forward(p, x, &starts, h, 1, batch, mean, value);
        h.copy_from_slice(&cache.h_out);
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
        cache: &GruCache,
        d_mean: &[f32],
        d_value: &[f32],
        grad: &mut [f32],
    ) {
        let (d, h) = (self.obs_dim, self.hidden);
        let h3 = 3 * h;
        let (steps, batch) = (cache.steps, cache.batch);
        let rows = steps * batch;
        // Gradient w.r.t. each step's output from the heads: [T·B, H].
        let d_out = self
            .heads
            .backward(p, &cache.h_out, d_mean, d_value, rows, grad);

        let w_hh = &p[self.w_hh..self.w_hh + h * h3];
        let packed_t = (steps >= PACK_FROM_STEPS).then(|| Packed::new(w_hh, h3, h, true));
        let mut dgh = vec![0.0f32; rows * h3];
        let mut dgi = vec![0.0f32; rows * h3];
        // Carried gradient w.r.t. the state entering step t+1 (before its mask), [B, H].
        let mut carry = vec![0.0f32; batch * h];
        let mut dh = vec![0.0f32; batch * h];
        let mut dh_in = vec![0.0f32; batch * h];
        for t in (0..steps).rev() {
            let r0 = t * batch;
            for (o, (u, c)) in dh
                .iter_mut()
                .zip(d_out[r0 * h..(r0 + batch) * h].iter().zip(&carry))
            {
                *o = u + c;
            }
            for b in 0..batch {
                let r = r0 + b;
                let (dgi_rz, dgi_n) = dgi[r * h3..(r + 1) * h3].split_at_mut(2 * h);
                cell_row_backward(
                    &dh[b * h..(b + 1) * h],
                    &cache.h_in[r * h..(r + 1) * h],
                    &cache.gates[r * h3..(r + 1) * h3],
                    &cache.hn[r * h..(r + 1) * h],
                    &mut dgh[r * h3..(r + 1) * h3],
                    dgi_n,
                    &mut dh_in[b * h..(b + 1) * h],
                );
                dgi_rz.copy_from_slice(&dgh[r * h3..r * h3 + 2 * h]);
            }
            if t == 0 {
                break; // the gradient w.r.t. h0 is not needed
            }
            let dg = &dgh[r0 * h3..(r0 + batch) * h3];
            match &packed_t {
                Some(wt) => matmul_packed(&mut dh_in, dg, batch, wt, true),
                None => matmul(&mut dh_in, dg, w_hh, batch, h3, h, false, true, true),
            }
            for b in 0..batch {
                let keep = 1.0 - starts[r0 + b];
                for (c, v) in carry[b * h..(b + 1) * h]
                    .iter_mut()
                    .zip(&dh_in[b * h..(b + 1) * h])
                {
                    *c = v * keep;
                }
            }
        }
        matmul(
            &mut grad[self.w_hh..self.w_hh + h * h3],
            &cache.h_in,
            &dgh,
            h,
            rows,
            h3,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.b_hh..self.b_hh + h3], &dgh, h3);
        matmul(
            &mut grad[self.w_ih..self.w_ih + d * h3],
            x,
            &dgi,
            d,
            rows,
            h3,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.b_ih..self.b_ih + h3], &dgi, h3);
    }
}
