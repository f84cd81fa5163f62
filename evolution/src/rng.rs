//! Seeded random streams.
//!
//! Every random decision in a run draws from its own ChaCha8 stream, derived from the run seed
//! and the decision's coordinates (generation, island, slot, purpose). No stream is shared
//! between decisions, so a run's outcome does not depend on thread scheduling, on the order
//! evaluations finish in, or on where a run was interrupted: the checkpointed state of the
//! "random number generator" is the seed plus the generation counter, and resuming replays
//! exactly the streams an uninterrupted run would have used.

use rand::SeedableRng;

/// Sampling methods (`random`, `random_range`, `random_bool`) on any generator.
pub use rand::RngExt;
/// The generator every operator receives (re-exported so that implementing an operator needs
/// no extra dependency).
pub use rand_chacha::ChaCha8Rng;

/// What a stream is used for (part of its derivation, so streams never collide).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Parent-pool sampling of an island.
    Sampling = 1,
    /// One offspring's operator choice and edit.
    Operator = 2,
    /// One evaluation's seed (reset noise, fine-tuning).
    Evaluation = 3,
    /// Migration choices.
    Migration = 4,
    /// Pretraining the base controller.
    Pretrain = 5,
    /// The random perturbation of one seed design (`seed_perturbation`).
    SeedPerturbation = 6,
}

/// SplitMix64 finaliser: a well-mixed 64-bit hash step (used only to derive stream seeds).
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit seed derived from the run seed, a purpose and coordinates.
pub fn derive_seed(seed: u64, purpose: Purpose, coords: &[u64]) -> u64 {
    let mut h = mix(seed ^ mix(purpose as u64));
    for &c in coords {
        h = mix(h ^ c);
    }
    h
}

/// A fresh ChaCha8 stream for one decision.
pub fn stream(seed: u64, purpose: Purpose, coords: &[u64]) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, purpose, coords))
}

/// A standard normal sample (Box–Muller; `rand_distr` is not among the workspace crates and
/// this is the only distribution we need).
pub fn normal(rng: &mut impl rand::Rng) -> f64 {
    use rand::RngExt;
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, Purpose::Operator, &[1, 2, 3]).random();
        let b: u64 = stream(7, Purpose::Operator, &[1, 2, 3]).random();
        let c: u64 = stream(7, Purpose::Operator, &[1, 2, 4]).random();
        let d: u64 = stream(7, Purpose::Sampling, &[1, 2, 3]).random();
        let e: u64 = stream(8, Purpose::Operator, &[1, 2, 3]).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        assert_ne!(a, e);
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut rng = stream(1, Purpose::Operator, &[]);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "var {var}");
    }
}
