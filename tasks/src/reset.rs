//! Reset noise: every qpos and qvel entry gets an independent `U(−a, a)` offset (T2A's
//! `reset_state`); a free joint's quaternion is renormalised afterwards.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Adds `U(−scale, scale)` to every entry of `qpos` and of `qvel` (qpos first, in order).
pub fn add_noise(rng: &mut ChaCha8Rng, scale: f64, qpos: &mut [f64], qvel: &mut [f64]) {
    if scale == 0.0 {
        return;
    }
    for v in qpos.iter_mut().chain(qvel.iter_mut()) {
        *v += rng.random_range(-scale..=scale);
    }
}

/// Renormalises the quaternion at `qpos[adr..adr + 4]`.
pub fn normalize_quat(qpos: &mut [f64], adr: usize) {
    let q =
        crate::geometry::quat_normalize([qpos[adr], qpos[adr + 1], qpos[adr + 2], qpos[adr + 3]]);
    qpos[adr..adr + 4].copy_from_slice(&q);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn noise_stays_in_range_and_covers_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let base = [0.0, 1.25, 0.0, 0.3];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..2000 {
            let mut q = base;
            let mut v = [0.0; 4];
            add_noise(&mut rng, 0.005, &mut q, &mut v);
            for (d, b) in q.iter().zip(base).chain(v.iter().zip([0.0; 4])) {
                let e = d - b;
                assert!(e.abs() <= 0.005, "{e}");
                lo = lo.min(e);
                hi = hi.max(e);
            }
        }
        assert!(lo < -0.0049 && hi > 0.0049, "{lo} {hi}");
    }

    #[test]
    fn same_seed_same_noise() {
        let draw = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut q = [0.0; 5];
            let mut v = [0.0; 5];
            add_noise(&mut rng, 0.1, &mut q, &mut v);
            (q, v)
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }
}
