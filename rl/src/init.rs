//! Seeded weight initialisation: orthogonal matrices (as cleanrl's `layer_init`) drawn from a
//! ChaCha8 stream, so the same seed gives the same network on every machine.
//!
//! burn's initialisers draw from its own global generator; we draw ourselves to keep every
//! random number of a training run under the run's seed.

use nalgebra::DMatrix;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// One standard-normal sample (Box–Muller; `rand_distr` is not a workspace dependency and
/// this is all we need of it).
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A `rows × cols` matrix (row-major) with orthonormal rows or columns, scaled by `gain`.
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut ChaCha8Rng) -> Vec<f32> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    // QR of a tall Gaussian matrix gives orthonormal columns; transpose for wide shapes.
    let (tall, short) = (rows.max(cols), rows.min(cols));
    let a = DMatrix::from_fn(tall, short, |_, _| standard_normal(rng));
    let qr = a.qr();
    let mut q = qr.q();
    let r = qr.r();
    // Sign fix so the distribution is uniform (Mezzadri 2007).
    for j in 0..short {
        if r[(j, j)] < 0.0 {
            q.column_mut(j).neg_mut();
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for i in 0..rows {
        for j in 0..cols {
            let v = if rows >= cols { q[(i, j)] } else { q[(j, i)] };
            out[i * cols + j] = (gain * v) as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn columns_are_orthonormal() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (rows, cols) in [(7, 3), (3, 7), (5, 5)] {
            let w = orthogonal(rows, cols, 2.0, &mut rng);
            let m = DMatrix::from_row_slice(rows, cols, &w).map(|x| x as f64 / 2.0);
            let g = if rows >= cols {
                m.transpose() * &m
            } else {
                &m * m.transpose()
            };
            let eye = DMatrix::<f64>::identity(g.nrows(), g.ncols());
            assert!((g - eye).abs().max() < 1e-5);
        }
    }

    #[test]
    fn same_seed_same_matrix() {
        let a = orthogonal(4, 6, 1.0, &mut ChaCha8Rng::seed_from_u64(9));
        let b = orthogonal(4, 6, 1.0, &mut ChaCha8Rng::seed_from_u64(9));
        let c = orthogonal(4, 6, 1.0, &mut ChaCha8Rng::seed_from_u64(10));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
