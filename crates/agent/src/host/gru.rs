//! The GRU cell's arithmetic for the engine's recurrent layer ([`super::recurrent`]).
//!
//! The cell is PyTorch's (`reset_after`), as burn's `Gru` with `reset_after = true`:
//! `r = σ(W_r x + b_ir + U_r h + b_hr)`, `z = σ(W_z x + b_iz + U_z h + b_hz)`,
//! `n = tanh(W_n x + b_in + r ⊙ (U_n h + b_hn))`, `h' = (1 − z) ⊙ n + z ⊙ h`.

use super::linalg::{sigmoid, tanh};
use super::recurrent::{BackIn, BackOut, Cell, CellShape, StepIn, StepOut, blocks, blocks_mut};
use multiversion::multiversion;

/// The GRU's gates; their declaration order is their order in the fused parameter blocks
/// (PyTorch's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GruGate {
    Reset,
    Update,
    New,
}

impl GruGate {
    pub const ALL: [GruGate; 3] = [GruGate::Reset, GruGate::Update, GruGate::New];
}

const R: usize = GruGate::Reset as usize;
const Z: usize = GruGate::Update as usize;
const N: usize = GruGate::New as usize;

/// The GRU for [`super::recurrent::RecurrentNet`]. It keeps `U_n h + b_hn` of each step,
/// which `r` scales.
#[derive(Clone, Copy, Debug)]
pub struct GruCell;

impl Cell for GruCell {
    fn shape(&self) -> CellShape {
        CellShape {
            name: "gru",
            gates: GruGate::ALL.len(),
            carry: 0,
            saved: 1,
            direct_h: true,
            input_grad: true,
        }
    }

    fn forward(&self, i: StepIn, o: StepOut) {
        forward_row(i.gi, i.gh, i.h, o.gates, o.saved, o.h);
    }

    fn backward(&self, i: BackIn, o: BackOut) {
        backward_row(i.dh, i.h, i.gates, i.saved, o.dgh, o.dgi, o.dh);
    }
}

/// One step's gate arithmetic for one row: from the input and hidden projections to the
/// gates, `U_n h + b_hn` and the next state.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn forward_row(
    gi: &[f32],
    gh: &[f32],
    h: &[f32],
    gates: &mut [f32],
    hn: &mut [f32],
    h_next: &mut [f32],
) {
    let (gi, gh) = (blocks::<3>(gi), blocks::<3>(gh));
    let g = blocks_mut::<3>(gates);
    for j in 0..h.len() {
        let r = sigmoid(gi[R][j] + gh[R][j]);
        let z = sigmoid(gi[Z][j] + gh[Z][j]);
        let n = tanh(gi[N][j] + r * gh[N][j]);
        g[R][j] = r;
        g[Z][j] = z;
        g[N][j] = n;
        hn[j] = gh[N][j];
        h_next[j] = (1.0 - z) * n + z * h[j];
    }
}

/// One step back through the cell for one row. In: `dh` (w.r.t. the step's output).
/// Out: `dgh` (w.r.t. `U h + b_h`), `dgi` (w.r.t. `W x + b_i`: `dgh` but for `n`, which
/// `r` does not scale on the input side) and `dh_direct = dh ⊙ z` (the path to `h` that
/// skips `U`).
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
fn backward_row(
    dh: &[f32],
    h: &[f32],
    gates: &[f32],
    hn: &[f32],
    dgh: &mut [f32],
    dgi: &mut [f32],
    dh_direct: &mut [f32],
) {
    let g = blocks::<3>(gates);
    let d_h = blocks_mut::<3>(dgh);
    let d_i = blocks_mut::<3>(dgi);
    for j in 0..h.len() {
        let (r, z, n) = (g[R][j], g[Z][j], g[N][j]);
        let d = dh[j];
        let dan = d * (1.0 - z) * (1.0 - n * n);
        let daz = d * (h[j] - n) * z * (1.0 - z);
        let dar = dan * hn[j] * r * (1.0 - r);
        d_h[R][j] = dar;
        d_h[Z][j] = daz;
        d_h[N][j] = dan * r;
        d_i[R][j] = dar;
        d_i[Z][j] = daz;
        d_i[N][j] = dan;
        dh_direct[j] = d * z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gate_list_is_the_declaration_order() {
        for (k, g) in GruGate::ALL.into_iter().enumerate() {
            assert_eq!(g as usize, k);
        }
    }
}
