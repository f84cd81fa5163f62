//! One policy trained on several robots (π0 on all seed designs of a task): PPO iterations
//! in round-robin chunks, robot after robot, over the whole budget, with one learning-rate
//! schedule for the whole run. Training robot after robot instead (each to completion, with
//! its own schedule) leaves the policy tuned to whichever robot came last.
//!
//! Built on [`Trainer`]'s public API: a chunk is a fresh trainer on the shared policy (re-bound
//! to the chunk's robot), so the observation normaliser and the return statistics carry over
//! between chunks (they live in the policy) while Adam's moments and the environments start
//! afresh with each chunk.

use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::policy::Policy;
use crate::robot::{RobotSetup, pool_seed};
use crate::trainer::{IterationStats, Trainer};

/// PPO iterations on one robot before the next robot's turn (default chunk).
pub const DEFAULT_CHUNK_ITERATIONS: usize = 2;

/// One chunk of an interleaved run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Chunk {
    /// Index of the robot trained on.
    pub robot: usize,
    /// Statistics of the chunk's last iteration.
    pub last: IterationStats,
}

/// The learning rate of global iteration `it` (0-based) of `iterations`.
fn learning_rate(config: &PpoConfig, it: usize, iterations: usize) -> f64 {
    if config.anneal_lr {
        config.learning_rate * (1.0 - it as f64 / iterations as f64)
    } else {
        config.learning_rate
    }
}

/// SplitMix64 step, for per-chunk seeds.
fn mix(seed: u64, k: u64) -> u64 {
    let mut z = seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Trains a fresh policy of `kind` on all `robots` for at least `steps` environment steps:
/// chunks of `chunk_iterations` PPO iterations go to robot 0, 1, …, n−1, 0, 1, … until the
/// budget is spent. Every robot gets the same number of iterations (± one chunk). The same
/// arguments give the same policy.
pub fn train_interleaved(
    robots: &[RobotSetup],
    kind: PolicyKind,
    config: &PpoConfig,
    steps: u64,
    seed: u64,
    chunk_iterations: usize,
) -> Result<(Policy, Vec<Chunk>)> {
    config.validate()?;
    if robots.is_empty() {
        return Err(RlError::BadConfig("no robots to train on".into()));
    }
    if chunk_iterations == 0 {
        return Err(RlError::BadConfig(
            "chunk_iterations must be at least 1".into(),
        ));
    }
    let batch = config.batch_size() as u64;
    let iterations = steps.div_ceil(batch).max(1) as usize;
    let first = robots[0].pool(config.num_envs, pool_seed(seed))?;
    let mut policy = Policy::new(kind, first.spec(), config, seed)?;
    let mut first = Some(first);
    let mut chunks = Vec::new();
    let mut it = 0usize;
    let mut c = 0u64;
    while it < iterations {
        let r = (c as usize) % robots.len();
        let env = match first.take() {
            Some(env) => env,
            None => robots[r].pool(config.num_envs, pool_seed(mix(seed, c)))?,
        };
        let bound = policy.rebind(env.spec())?;
        let mut trainer = Trainer::new(bound, env, config.clone(), mix(seed ^ 0x7a1e, c))?;
        let mut last = None;
        for _ in 0..chunk_iterations.min(iterations - it) {
            let mut stats = trainer.iterate(learning_rate(config, it, iterations))?;
            it += 1;
            stats.iteration = it;
            last = Some(stats);
        }
        policy = trainer.into_policy();
        if let Some(last) = last {
            chunks.push(Chunk { robot: r, last });
        }
        c += 1;
    }
    Ok((policy, chunks))
}
