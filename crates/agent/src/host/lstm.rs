//! The LSTM cell's arithmetic for the engine's recurrent layer ([`super::recurrent`]):
//! issue 16's PPO-LSTM, the GRU's twin.
//!
//! The cell is PyTorch's and burn's `Lstm`: `i = σ(W_i x + b_ii + U_i h + b_hi)`, and so
//! `f`, `o` (σ) and `g` (tanh) with their own weights; `c' = f ⊙ c + i ⊙ g`,
//! `h' = o ⊙ tanh(c')`. It carries `c` besides `h`, so its recurrent state is `[h | c]`,
//! `2H` values a row.

use super::linalg::{sigmoid, tanh};
use super::recurrent::{BackIn, BackOut, Cell, CellShape, StepIn, StepOut, blocks, blocks_mut};
use multiversion::multiversion;

/// The LSTM's gates; their declaration order is their order in the fused parameter
/// blocks (PyTorch's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LstmGate {
    Input,
    Forget,
    Cell,
    Output,
}

impl LstmGate {
    pub const ALL: [LstmGate; 4] = [
        LstmGate::Input,
        LstmGate::Forget,
        LstmGate::Cell,
        LstmGate::Output,
    ];
}

const I: usize = LstmGate::Input as usize;
const F: usize = LstmGate::Forget as usize;
const G: usize = LstmGate::Cell as usize;
const O: usize = LstmGate::Output as usize;

/// The LSTM for [`super::recurrent::RecurrentNet`]. It keeps `tanh(c')` of each step.
#[derive(Clone, Copy, Debug)]
pub struct LstmCell;

impl Cell for LstmCell {
    fn shape(&self) -> CellShape {
        CellShape {
            name: "lstm",
            gates: LstmGate::ALL.len(),
            carry: 1,
            saved: 1,
            direct_h: false,
            input_grad: false,
        }
    }

    fn forward(&self, i: StepIn, o: StepOut) {
        forward_row(i.gi, i.gh, i.c, o.gates, o.c, o.saved, o.h);
    }

    fn backward(&self, i: BackIn, o: BackOut) {
        backward_row(i.dh, i.dc, i.c, i.gates, i.saved, o.dgh, o.dc);
    }
}

/// One step's gate arithmetic for one row: from the input and hidden projections and the
/// previous cell state to the gates and the next state.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn forward_row(
    gi: &[f32],
    gh: &[f32],
    c: &[f32],
    gates: &mut [f32],
    c_next: &mut [f32],
    tanh_c: &mut [f32],
    h_next: &mut [f32],
) {
    let (gi, gh) = (blocks::<4>(gi), blocks::<4>(gh));
    let a = blocks_mut::<4>(gates);
    for j in 0..c.len() {
        let i = sigmoid(gi[I][j] + gh[I][j]);
        let f = sigmoid(gi[F][j] + gh[F][j]);
        let g = tanh(gi[G][j] + gh[G][j]);
        let o = sigmoid(gi[O][j] + gh[O][j]);
        a[I][j] = i;
        a[F][j] = f;
        a[G][j] = g;
        a[O][j] = o;
        let cn = f * c[j] + i * g;
        let tc = tanh(cn);
        c_next[j] = cn;
        tanh_c[j] = tc;
        h_next[j] = o * tc;
    }
}

/// One step back through the cell for one row. In: `dh` and `dc` (w.r.t. the step's
/// outputs `h'` and `c'`). Out: `da` (w.r.t. the gates' pre-activations, the same for the
/// input and the hidden projection) and `dc_prev` (w.r.t. the step's incoming `c`, the
/// path that skips the gates). `h` reaches the gates only through `W_hh`.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn backward_row(
    dh: &[f32],
    dc: &[f32],
    c: &[f32],
    gates: &[f32],
    tanh_c: &[f32],
    da: &mut [f32],
    dc_prev: &mut [f32],
) {
    let a = blocks::<4>(gates);
    let d = blocks_mut::<4>(da);
    for j in 0..c.len() {
        let (i, f, g, o) = (a[I][j], a[F][j], a[G][j], a[O][j]);
        let tc = tanh_c[j];
        let dct = dc[j] + dh[j] * o * (1.0 - tc * tc);
        d[I][j] = dct * g * i * (1.0 - i);
        d[F][j] = dct * c[j] * f * (1.0 - f);
        d[G][j] = dct * i * (1.0 - g * g);
        d[O][j] = dh[j] * tc * o * (1.0 - o);
        dc_prev[j] = dct * f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gate_list_is_the_declaration_order() {
        for (k, g) in LstmGate::ALL.into_iter().enumerate() {
            assert_eq!(g as usize, k);
        }
    }
}
