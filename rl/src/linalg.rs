//! Dense building blocks of the fused network kernels ([`crate::kernel`]): matrix products on
//! row-major `f32` slices and the elementwise passes around them (bias + activation, the
//! activation's derivative, bias gradients).
//!
//! Matrix products go to the `gemm` crate (already in the build through burn-flex), single
//! threaded (`Parallelism::None`: parallelism is over gradient shards, so results do not depend
//! on the thread count). Measured on this project's layer shapes (rows 32–1 700, widths 1–192,
//! all three transpose patterns of a forward and backward pass) it was as fast as or faster
//! than `matrixmultiply` and than a hand-written 6×16 AVX2 tile without packing, and 5–10×
//! faster than plain loops on the thin products (the 3-wide action head, the 1-wide value
//! output), so there is no hand-written product here.

use crate::config::Activation;
use crate::fused::{multiversion, tanh_f32};

/// Whether a stored operand is used as is or transposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// As stored.
    N,
    /// Transposed.
    T,
}

/// Row and column strides of an `rows × cols` operand stored row-major as
/// `[rows, cols]` (`Op::N`) or `[cols, rows]` (`Op::T`).
fn strides(op: Op, rows: usize, cols: usize) -> (usize, usize) {
    match op {
        Op::N => (cols, 1),
        Op::T => (1, rows),
    }
}

/// `c = op(a)·op(b)` (or `c += …` with `accumulate`), `op(a)`: `m × k`, `op(b)`: `k × n`,
/// `c`: `[m, n]` row-major.
///
/// # Panics
/// If a slice is shorter than its shape needs (a bug of the caller, not of the input).
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    op_a: Op,
    b: &[f32],
    op_b: Op,
    c: &mut [f32],
    accumulate: bool,
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n);
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    let (ars, acs) = strides(op_a, m, k);
    let (brs, bcs) = strides(op_b, k, n);
    // SAFETY: the asserts above keep every index `i·rs + j·cs` of the three operands within
    // their slices (m·k, k·n, m·n elements), and `c` does not alias `a` or `b` (borrow rules).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.as_ptr(),
            acs as isize,
            ars as isize,
            b.as_ptr(),
            bcs as isize,
            brs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

multiversion!(
    fn add_bias(y: &mut [f32], bias: &[f32]) {
        for row in y.chunks_exact_mut(bias.len()) {
            for (v, b) in row.iter_mut().zip(bias) {
                *v += b;
            }
        }
    }
);

multiversion!(
    fn add_bias_tanh(y: &mut [f32], bias: &[f32]) {
        for row in y.chunks_exact_mut(bias.len()) {
            for (v, b) in row.iter_mut().zip(bias) {
                *v = tanh_f32(*v + b);
            }
        }
    }
);

multiversion!(
    fn add_bias_relu(y: &mut [f32], bias: &[f32]) {
        for row in y.chunks_exact_mut(bias.len()) {
            for (v, b) in row.iter_mut().zip(bias) {
                *v = (*v + b).max(0.0);
            }
        }
    }
);

/// `y = act(y + bias)` row by row (`act = None`: only the bias), `y`: `[rows, bias.len()]`.
pub fn bias_act(y: &mut [f32], bias: &[f32], act: Option<Activation>) {
    if bias.is_empty() {
        return;
    }
    match act {
        None => add_bias(y, bias),
        Some(Activation::Tanh) => add_bias_tanh(y, bias),
        Some(Activation::Relu) => add_bias_relu(y, bias),
    }
}

multiversion!(
    fn tanh_backward(d: &mut [f32], y: &[f32]) {
        for (d, &y) in d.iter_mut().zip(y) {
            *d *= 1.0 - y * y;
        }
    }
);

multiversion!(
    fn relu_backward(d: &mut [f32], y: &[f32]) {
        for (d, &y) in d.iter_mut().zip(y) {
            *d = if y > 0.0 { *d } else { 0.0 };
        }
    }
);

/// `d *= act'(·)` given the activation's output `y` (`tanh' = 1 − y²`, `relu' = [y > 0]`).
pub fn act_backward(d: &mut [f32], y: &[f32], act: Activation) {
    match act {
        Activation::Tanh => tanh_backward(d, y),
        Activation::Relu => relu_backward(d, y),
    }
}

multiversion!(
    fn col_sum_into(out: &mut [f32], d: &[f32]) {
        out.fill(0.0);
        for row in d.chunks_exact(out.len()) {
            for (o, v) in out.iter_mut().zip(row) {
                *o += v;
            }
        }
    }
);

/// `out[j] = Σ_rows d[row, j]` (the bias gradient), `d`: `[rows, out.len()]`.
pub fn col_sum(out: &mut [f32], d: &[f32]) {
    if !out.is_empty() {
        col_sum_into(out, d);
    }
}

multiversion!(
    fn axpy_impl(y: &mut [f32], alpha: f32, x: &[f32]) {
        for (y, x) in y.iter_mut().zip(x) {
            *y += alpha * x;
        }
    }
);

/// `y += alpha·x` elementwise.
pub fn axpy(y: &mut [f32], alpha: f32, x: &[f32]) {
    axpy_impl(y, alpha, x);
}

/// Resizes `v` to `len` (new elements 0; no reallocation once it was that large).
pub fn ensure(v: &mut Vec<f32>, len: usize) {
    v.resize(len, 0.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, k: usize, n: usize, a: &[f32], ta: Op, b: &[f32], tb: Op) -> Vec<f32> {
        let (ars, acs) = strides(ta, m, k);
        let (brs, bcs) = strides(tb, k, n);
        let mut c = vec![0.0f64; m * n];
        for i in 0..m {
            for j in 0..n {
                for kk in 0..k {
                    c[i * n + j] += a[i * ars + kk * acs] as f64 * b[kk * brs + j * bcs] as f64;
                }
            }
        }
        c.into_iter().map(|x| x as f32).collect()
    }

    #[test]
    fn products_match_a_naive_loop_for_every_transpose_and_shape() {
        for &(m, k, n) in &[
            (33, 49, 64),
            (17, 64, 3),
            (5, 3, 64),
            (64, 40, 1),
            (9, 192, 20),
        ] {
            let a: Vec<f32> = (0..m * k)
                .map(|i| ((i * 37) % 17) as f32 * 0.1 - 0.8)
                .collect();
            let b: Vec<f32> = (0..k * n)
                .map(|i| ((i * 11) % 13) as f32 * 0.1 - 0.6)
                .collect();
            for (ta, tb) in [
                (Op::N, Op::N),
                (Op::T, Op::N),
                (Op::N, Op::T),
                (Op::T, Op::T),
            ] {
                let want = naive(m, k, n, &a, ta, &b, tb);
                let mut c = vec![1.0f32; m * n];
                gemm(m, k, n, &a, ta, &b, tb, &mut c, false);
                let mut acc = vec![1.0f32; m * n];
                gemm(m, k, n, &a, ta, &b, tb, &mut acc, true);
                for i in 0..m * n {
                    assert!((c[i] - want[i]).abs() < 1e-4, "{m}x{k}x{n} {ta:?}{tb:?}");
                    assert!((acc[i] - 1.0 - want[i]).abs() < 1e-4);
                }
            }
        }
    }

    #[test]
    fn elementwise_passes() {
        let mut y = vec![0.5f32, -2.0, 1.0, 0.0];
        bias_act(&mut y, &[0.5, 1.0], Some(Activation::Relu));
        assert_eq!(y, [1.0, 0.0, 1.5, 1.0]);
        let mut d = vec![1.0f32; 4];
        act_backward(&mut d, &y, Activation::Relu);
        assert_eq!(d, [1.0, 0.0, 1.0, 1.0]);
        let mut t = vec![0.3f32, -0.2];
        bias_act(&mut t, &[0.1, 0.2], Some(Activation::Tanh));
        assert!((t[0] - 0.4f32.tanh()).abs() < 1e-6 && t[1].abs() < 1e-7);
        let mut g = vec![2.0f32, 2.0];
        act_backward(&mut g, &t, Activation::Tanh);
        assert!((g[0] - 2.0 * (1.0 - t[0] * t[0])).abs() < 1e-7);
        let mut s = vec![9.0f32; 2];
        col_sum(&mut s, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(s, [9.0, 12.0]);
    }
}
