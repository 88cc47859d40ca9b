//! Dense kernels on row-major `f32` slices: products through the `gemm` crate, column
//! sums, and the activations with their derivatives.
//!
//! Products always run single-threaded: the engine parallelises over shards of a
//! minibatch instead, so that no sum is ever split in a way that depends on the thread
//! count. Activations use only IEEE add, multiply, divide, min and max (no fused
//! multiply-add, no libm), so each element's result is the same whatever SIMD width the
//! CPU dispatches to.

use multiversion::multiversion;

/// `C[m, n] = A[m, k] · B[k, n]`.
pub fn matmul(c: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    product(c, a, b, m, k, n, false, false, false);
}

/// `C[m, n] = Aᵀ · B`, `a` holding `A` as `[k, m]`: a weight's gradient from a layer's
/// inputs and the gradient of its outputs.
pub fn matmul_tn(c: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    product(c, a, b, m, k, n, true, false, false);
}

/// `C[m, n] = A · Bᵀ`, `b` holding `B` as `[n, k]`: the gradient w.r.t. a layer's inputs
/// through its weight.
pub fn matmul_nt(c: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    product(c, a, b, m, k, n, false, true, false);
}

/// `C[m, n] += A · Bᵀ`: [`matmul_nt`] for an input that feeds more than one layer.
pub fn matmul_nt_add(c: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    product(c, a, b, m, k, n, false, true, true);
}

/// `C[m, n] (+)= op(A) · op(B)`, every matrix row-major. `op(A)` is `[m, k]`: `a` holds it
/// as `[m, k]`, or as `[k, m]` when `ta`. Likewise `op(B)` is `[k, n]`, held as `[n, k]`
/// when `tb`. With `accumulate` the product is added to `c`; otherwise `c` is overwritten.
#[allow(clippy::too_many_arguments)]
fn product(
    c: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    k: usize,
    n: usize,
    ta: bool,
    tb: bool,
    accumulate: bool,
) {
    assert!(c.len() >= m * n, "matmul: output {} < {m}x{n}", c.len());
    assert!(a.len() >= m * k, "matmul: lhs {} < {m}x{k}", a.len());
    assert!(b.len() >= k * n, "matmul: rhs {} < {k}x{n}", b.len());
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    let (a_rs, a_cs) = if ta { (1, m as isize) } else { (k as isize, 1) };
    let (b_rs, b_cs) = if tb { (1, k as isize) } else { (n as isize, 1) };
    // The depth is cut into equal blocks of at most 512 here, as gemm itself does on a CPU
    // with a 32 KiB 8-way L1d; left to gemm, the block depth follows the CPU's L1 size and
    // associativity (gemm-common's `kernel_params`: 1,024 on a 48 KiB 12-way L1d), which
    // changes the summation order, so training would differ in the last bits from one
    // CPU model to the next (docs/RELIABILITY.md). Only the general kernel path blocks by
    // the cache: products of at most 64 × 64 outputs, matrix-vector products and
    // gemm's dot-product path for at most 256 outputs use fixed blocks and are left whole.
    let general = k > DEPTH_BLOCK
        && !(m <= 64 && n <= 64)
        && m > 1
        && n > 1
        && !(m * n <= 256 && a_cs == 1 && b_rs == 1);
    let blocks = if general { k.div_ceil(DEPTH_BLOCK) } else { 1 };
    let depth = k.div_ceil(blocks);
    let mut p0 = 0;
    while p0 < k {
        let kb = depth.min(k - p0);
        // SAFETY: the asserts above bound every index the strides can reach: row i,
        // column p0 + j of op(A) is at i·a_rs + (p0 + j)·a_cs < m·k, and the same for
        // op(B) and C.
        unsafe {
            gemm::gemm(
                m,
                n,
                kb,
                c.as_mut_ptr(),
                1,
                n as isize,
                accumulate || p0 > 0,
                a.as_ptr().offset(p0 as isize * a_cs),
                a_cs,
                a_rs,
                b.as_ptr().offset(p0 as isize * b_rs),
                b_cs,
                b_rs,
                1.0f32,
                1.0f32,
                false,
                false,
                false,
                gemm::Parallelism::None,
            );
        }
        p0 += kb;
    }
}

/// The deepest block of a product's summation (see [`product`]).
const DEPTH_BLOCK: usize = 512;

/// Adds each row of `x` (`[rows, cols]`) into `out` (`[cols]`), rows in order.
pub fn add_column_sums(out: &mut [f32], x: &[f32], cols: usize) {
    for row in x.chunks_exact(cols) {
        for (o, v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}

/// Adds `bias` (`[cols]`) to every row of `x`.
pub fn add_bias(x: &mut [f32], bias: &[f32]) {
    let cols = bias.len();
    for row in x.chunks_exact_mut(cols) {
        for (v, b) in row.iter_mut().zip(bias) {
            *v += b;
        }
    }
}

/// `e^x` to about 2 ulp, branch-free so that loops over it vectorise (Cephes' `expf`:
/// `x = n ln 2 + r`, a degree-6 polynomial for `e^r`, `2^n` built in the exponent bits).
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const ROUND: f32 = 12_582_912.0; // 1.5 · 2^23: adding it rounds to an integer
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let x = x.clamp(-87.0, 88.0);
    let n = (x * LOG2E + ROUND) - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.987_569_1e-4f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    p = p * r + 0.5;
    let er = (p * r) * r + r + 1.0;
    let scale = f32::from_bits(((n as i32 + 127) as u32) << 23);
    er * scale
}

#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    // 1 − 2/(e^{2x} + 1): exact at ±∞ and odd up to rounding; absolute error ≈ 1e-7.
    1.0 - 2.0 / (exp(2.0 * x) + 1.0)
}

/// `x ← tanh(x)` in place.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
pub fn tanh_in_place(x: &mut [f32]) {
    for v in x.iter_mut() {
        *v = tanh(*v);
    }
}

/// `x ← max(x, 0)` in place.
pub fn relu_in_place(x: &mut [f32]) {
    for v in x.iter_mut() {
        *v = v.max(0.0);
    }
}

/// Back through `y = tanh(a)`: `g ← g · (1 − y²)`.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma", "aarch64+neon"))]
pub fn tanh_backward(g: &mut [f32], y: &[f32]) {
    for (g, y) in g.iter_mut().zip(y) {
        *g *= 1.0 - y * y;
    }
}

/// Back through `y = relu(a)`: `g ← g · [y > 0]`.
pub fn relu_backward(g: &mut [f32], y: &[f32]) {
    for (g, y) in g.iter_mut().zip(y) {
        if *y <= 0.0 {
            *g = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut c = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|p| a[i * k + p] * b[p * n + j]).sum();
            }
        }
        c
    }

    fn transpose(x: &[f32], rows: usize, cols: usize) -> Vec<f32> {
        let mut t = vec![0.0; x.len()];
        for r in 0..rows {
            for c in 0..cols {
                t[c * rows + r] = x[r * cols + c];
            }
        }
        t
    }

    #[test]
    fn matmul_matches_the_definition_in_every_layout() {
        // A small product, and one deep enough to be cut into depth blocks.
        for (m, k, n) in [(5, 7, 3), (70, 1100, 90)] {
            matmul_matches_the_definition(m, k, n);
        }
    }

    fn matmul_matches_the_definition(m: usize, k: usize, n: usize) {
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos()).collect();
        let want = naive(&a, &b, m, k, n);
        let at = transpose(&a, m, k);
        let bt = transpose(&b, k, n);
        let tol = 1e-5 * (k as f32).sqrt();
        let close = |c: &[f32], scale: f32, what: &str| {
            for (x, y) in c.iter().zip(&want) {
                assert!((x - scale * y).abs() < scale * tol, "{what}: {x} vs {y}");
            }
        };
        type Product = fn(&mut [f32], &[f32], &[f32], usize, usize, usize);
        let plain: [(Product, &[f32], &[f32], &str); 3] = [
            (matmul as Product, &a[..], &b[..], "A·B"),
            (matmul_tn, &at[..], &b[..], "Aᵀ·B"),
            (matmul_nt, &a[..], &bt[..], "A·Bᵀ"),
        ];
        for (f, aa, bb, what) in plain {
            // The destination's old values are overwritten.
            let mut c = vec![1.0; m * n];
            f(&mut c, aa, bb, m, k, n);
            close(&c, 1.0, what);
        }
        let mut c = want.clone();
        matmul_nt_add(&mut c, &a, &bt, m, k, n);
        close(&c, 2.0, "C + A·Bᵀ");
    }

    #[test]
    fn activations_match_libm() {
        let mut worst = (0.0f32, 0.0f32, 0.0f32);
        for i in -20_000..=20_000 {
            let x = i as f32 * 1e-3;
            let e = (exp(x) - x.exp()).abs() / x.exp();
            let t = (tanh(x) - x.tanh()).abs();
            let s = (sigmoid(x) - 1.0 / (1.0 + (-x).exp())).abs();
            worst = (worst.0.max(e), worst.1.max(t), worst.2.max(s));
        }
        assert!(worst.0 < 4e-7, "exp relative error {}", worst.0);
        assert!(worst.1 < 2e-7, "tanh absolute error {}", worst.1);
        assert!(worst.2 < 2e-7, "sigmoid absolute error {}", worst.2);
        assert_eq!(tanh(200.0), 1.0);
        assert_eq!(tanh(-200.0), -1.0);
        assert!(sigmoid(-200.0) < 1e-37 && sigmoid(200.0) == 1.0);
        let mut v = vec![0.5f32, -3.0];
        tanh_in_place(&mut v);
        assert_eq!(v, vec![tanh(0.5), tanh(-3.0)]);
    }
}
