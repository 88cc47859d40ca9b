//! Products of a few rows with a weight matrix packed once: a recurrent layer's per-step
//! `[B, H] × [H, G·H]` (forward) and `[B, G·H] × [G·H, H]` (backward), B ≈ 5–10 and `G`
//! gates (3 for the GRU, 4 for the LSTM), repeated for every step of a sequence against
//! the same weights.
//!
//! A general GEMM re-examines and re-packs its operands on every call and sizes its
//! register tiles for many rows; here the weights are laid out once per forward or
//! backward pass in panels of 16 columns (`k × 16`, contiguous), and each call streams
//! every panel once per block of up to 6 rows held in 12 AVX registers.
//!
//! Every output element is `Σ_p a[i, p]·w[p, j]` accumulated with fused multiply-adds in
//! ascending `p`, then added to the destination. The portable path does exactly that with
//! `f32::mul_add` (correctly rounded, like the hardware instruction), so both paths give
//! the same bits on any CPU.

const NR: usize = 16;
const MR: usize = 6;

/// `op(W)` `[k, n]` in panels of 16 columns, zero-padded.
#[derive(Clone, Debug)]
pub struct Packed {
    k: usize,
    n: usize,
    data: Vec<f32>,
}

impl Packed {
    /// Packs `op(W)` `[k, n]`, held row-major as `[k, n]`, or as `[n, k]` when `transposed`.
    pub fn new(w: &[f32], k: usize, n: usize, transposed: bool) -> Self {
        assert!(w.len() >= k * n, "packing {} values as {k}x{n}", w.len());
        let panels = n.div_ceil(NR);
        let mut data = vec![0.0f32; panels * k * NR];
        for p in 0..panels {
            let panel = &mut data[p * k * NR..(p + 1) * k * NR];
            for j in 0..NR.min(n - p * NR) {
                let col = p * NR + j;
                for r in 0..k {
                    panel[r * NR + j] = if transposed {
                        w[col * k + r]
                    } else {
                        w[r * n + col]
                    };
                }
            }
        }
        Self { k, n, data }
    }

    pub fn rows(&self) -> usize {
        self.k
    }

    pub fn cols(&self) -> usize {
        self.n
    }
}

/// `C[m, n] (+)= A[m, k] · W`, all row-major (`A` and `C` contiguous rows).
pub fn matmul_packed(c: &mut [f32], a: &[f32], m: usize, w: &Packed, accumulate: bool) {
    let (k, n) = (w.k, w.n);
    assert!(
        a.len() >= m * k && c.len() >= m * n,
        "matmul_packed: operand sizes"
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the features the function is compiled for were just detected, and the
        // asserts above bound every access it makes.
        unsafe { x86::matmul(c, a, m, w, accumulate) };
        return;
    }
    portable(c, a, m, w, accumulate);
}

fn portable(c: &mut [f32], a: &[f32], m: usize, w: &Packed, accumulate: bool) {
    let (k, n) = (w.k, w.n);
    for (p, panel) in w.data.chunks_exact(k * NR).enumerate() {
        let cols = NR.min(n - p * NR);
        for i in 0..m {
            let mut acc = [0.0f32; NR];
            let row = &a[i * k..(i + 1) * k];
            for (q, x) in row.iter().enumerate() {
                let wr = &panel[q * NR..(q + 1) * NR];
                for j in 0..NR {
                    acc[j] = x.mul_add(wr[j], acc[j]);
                }
            }
            let out = &mut c[i * n + p * NR..i * n + p * NR + cols];
            for (o, v) in out.iter_mut().zip(&acc) {
                *o = if accumulate { *o + v } else { *v };
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{MR, NR, Packed};
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn matmul(c: &mut [f32], a: &[f32], m: usize, w: &Packed, accumulate: bool) {
        let (k, n) = (w.k, w.n);
        for (p, panel) in w.data.chunks_exact(k * NR).enumerate() {
            let cols = NR.min(n - p * NR);
            let mut i = 0;
            while i < m {
                let rows = MR.min(m - i);
                let a_blk = &a[i * k..];
                let c_blk = &mut c[i * n + p * NR..];
                // SAFETY: `rows` rows of `a` from row i and of `c` from row i exist
                // (checked by the caller), and the panel holds k × NR values.
                unsafe {
                    match rows {
                        6 => block::<6>(c_blk, n, a_blk, k, panel, cols, accumulate),
                        5 => block::<5>(c_blk, n, a_blk, k, panel, cols, accumulate),
                        4 => block::<4>(c_blk, n, a_blk, k, panel, cols, accumulate),
                        3 => block::<3>(c_blk, n, a_blk, k, panel, cols, accumulate),
                        2 => block::<2>(c_blk, n, a_blk, k, panel, cols, accumulate),
                        _ => block::<1>(c_blk, n, a_blk, k, panel, cols, accumulate),
                    }
                }
                i += rows;
            }
        }
    }

    #[target_feature(enable = "avx2,fma")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn block<const R: usize>(
        c: &mut [f32],
        ldc: usize,
        a: &[f32],
        k: usize,
        panel: &[f32],
        cols: usize,
        accumulate: bool,
    ) {
        let mut lo = [_mm256_setzero_ps(); R];
        let mut hi = [_mm256_setzero_ps(); R];
        let pp = panel.as_ptr();
        let ap = a.as_ptr();
        for q in 0..k {
            // SAFETY: q < k, so the panel row q (NR values) and a[r·k + q] for r < R lie
            // inside the slices the caller bounded.
            unsafe {
                let w0 = _mm256_loadu_ps(pp.add(q * NR));
                let w1 = _mm256_loadu_ps(pp.add(q * NR + 8));
                for r in 0..R {
                    let x = _mm256_broadcast_ss(&*ap.add(r * k + q));
                    lo[r] = _mm256_fmadd_ps(x, w0, lo[r]);
                    hi[r] = _mm256_fmadd_ps(x, w1, hi[r]);
                }
            }
        }
        for r in 0..R {
            let mut acc = [0.0f32; NR];
            // SAFETY: `acc` holds 16 floats.
            unsafe {
                _mm256_storeu_ps(acc.as_mut_ptr(), lo[r]);
                _mm256_storeu_ps(acc.as_mut_ptr().add(8), hi[r]);
            }
            let out = &mut c[r * ldc..r * ldc + cols];
            for (o, v) in out.iter_mut().zip(&acc) {
                *o = if accumulate { *o + v } else { *v };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_products_match_the_portable_path_bit_for_bit_and_the_definition() {
        for (m, k, n) in [
            (1, 3, 5),
            (5, 17, 40),
            (6, 512, 48),
            (10, 33, 16),
            (7, 8, 1),
        ] {
            let a: Vec<f32> = (0..m * k)
                .map(|i| ((i * 37 % 101) as f32 - 50.0) * 0.013)
                .collect();
            let w: Vec<f32> = (0..k * n)
                .map(|i| ((i * 53 % 97) as f32 - 48.0) * 0.021)
                .collect();
            let wt: Vec<f32> = (0..n * k).map(|i| w[(i % k) * n + i / k]).collect();
            for (packed, what) in [
                (Packed::new(&w, k, n, false), "W"),
                (Packed::new(&wt, k, n, true), "Wᵀ"),
            ] {
                let mut fast = vec![0.5f32; m * n];
                let mut slow = fast.clone();
                matmul_packed(&mut fast, &a, m, &packed, true);
                portable(&mut slow, &a, m, &packed, true);
                assert_eq!(fast, slow, "{m}x{k}x{n} {what}");
                for i in 0..m {
                    for j in 0..n {
                        let want: f64 = 0.5
                            + (0..k)
                                .map(|p| a[i * k + p] as f64 * w[p * n + j] as f64)
                                .sum::<f64>();
                        assert!(
                            (fast[i * n + j] as f64 - want).abs() < 1e-4,
                            "{m}x{k}x{n} [{i},{j}]"
                        );
                    }
                }
                // Without accumulation the destination's old values are ignored.
                let mut over = vec![f32::NAN; m * n];
                matmul_packed(&mut over, &a, m, &packed, false);
                for (o, f) in over.iter().zip(&fast) {
                    assert!((o + 0.5 - f).abs() < 1e-5);
                }
            }
        }
    }
}
