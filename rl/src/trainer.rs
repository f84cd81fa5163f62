//! `Trainer`: PPO on a [`VecEnv`] — rollouts (batched inference, parallel stepping), GAE,
//! updates, episode statistics and the learning-rate schedule.
//!
//! Determinism: the policy's weights, the action noise, the minibatch order and (through the
//! `VecEnv`) every reset seed come from explicit seeds; flex runs single-threaded and the pool
//! gives identical results for any thread count, so the same seed gives the same curve.

use std::collections::VecDeque;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tasks::{EpisodeStats, VecEnv};

use rayon::prelude::*;

use crate::buffer::RolloutBuffer;
use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::init::standard_normal;
use crate::kernel::Heads;
use crate::normalizer::RewardScaler;
use crate::policy::{Inference, InferenceBufs, Policy};
use crate::ppo::{PpoUpdater, UpdateStats};

/// ½·ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Episodes kept for the running means reported with every iteration.
pub const EPISODE_WINDOW: usize = 20;

/// Samples per critic batch when values are computed after a rollout.
const VALUE_CHUNK: usize = 256;

/// Learning rate of iteration `it` (from 1) of `iterations`: with `anneal_lr` a linear decay
/// from `learning_rate` (first iteration) to `learning_rate / iterations` (last), else constant.
pub fn learning_rate(config: &PpoConfig, it: usize, iterations: usize) -> f64 {
    if config.anneal_lr {
        config.learning_rate * (1.0 - (it - 1) as f64 / iterations as f64)
    } else {
        config.learning_rate
    }
}

/// Draws `out = mean + exp(log_std)·ε` with `ε` standard normal from `rng` and returns the
/// log-probability of the action, computed from `ε` (`(a − μ)/σ = ε`).
pub fn sample_action(mean: &[f32], log_std: &[f32], rng: &mut ChaCha8Rng, out: &mut [f32]) -> f64 {
    let mut logp = -HALF_LN_2PI * mean.len() as f64;
    for ((o, &m), &l) in out.iter_mut().zip(mean).zip(log_std) {
        let eps = standard_normal(rng);
        *o = (m as f64 + (l as f64).exp() * eps) as f32;
        logp -= 0.5 * eps * eps + l as f64;
    }
    logp
}

/// The outputs of one rollout step's forward pass.
#[derive(Debug, Default)]
struct StepOut {
    mean: Vec<f32>,
    log_std: Vec<f32>,
    value: Vec<f32>,
}

/// A rollout step's forward pass over all environments. A graph network runs the first and the
/// second half of the environments on two threads (a fixed split, so the result does not depend
/// on the thread count); the MLP's pass is too small to be worth the fork.
#[derive(Debug, Default)]
struct StepForward {
    halves: [InferenceBufs; 2],
    out: StepOut,
}

impl StepForward {
    fn run(&mut self, inference: &Inference, obs: &[f32], envs: usize, heads: Heads) -> &StepOut {
        let [lo_bufs, hi_bufs] = &mut self.halves;
        let out = &mut self.out;
        let split = if inference.kind() == PolicyKind::Graph {
            envs / 2
        } else {
            0
        };
        let feat = inference.feature_len();
        let (lo, hi) = obs[..envs * feat].split_at(split * feat);
        let (a, b) = if split == 0 {
            (None, inference.forward_with(hi, envs, heads, hi_bufs))
        } else {
            rayon::join(
                || Some(inference.forward_with(lo, split, heads, lo_bufs)),
                || inference.forward_with(hi, envs - split, heads, hi_bufs),
            )
        };
        out.mean.clear();
        out.value.clear();
        for ws in a.into_iter().chain([b]) {
            out.mean.extend_from_slice(&ws.mean);
            out.value.extend_from_slice(&ws.value);
        }
        out.log_std.clear();
        out.log_std.extend_from_slice(&b.log_std);
        out
    }
}

/// Values of `count` normalised samples, in batches of [`VALUE_CHUNK`] on all threads (fixed
/// batches, so the result does not depend on the thread count).
fn critic_values(inference: &Inference, samples: &[f32], count: usize) -> Result<Vec<f32>> {
    let feat = inference.feature_len();
    let chunks: Vec<Vec<f32>> = samples[..count * feat]
        .par_chunks(VALUE_CHUNK * feat)
        .map_init(InferenceBufs::default, |bufs, x| {
            let n = x.len() / feat;
            inference
                .forward_with(x, n, Heads::Critic, bufs)
                .value
                .clone()
        })
        .collect();
    let values: Vec<f32> = chunks.concat();
    if values.iter().any(|v| !v.is_finite()) {
        return Err(RlError::NonFinite("value during rollout".into()));
    }
    Ok(values)
}

/// What one iteration (rollout + update) did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IterationStats {
    /// Iteration number within this `train` call (from 1).
    pub iteration: usize,
    /// Environment steps taken by this trainer so far.
    pub steps: u64,
    /// Total environment steps the policy has been trained for (including earlier runs).
    pub policy_steps: u64,
    /// Mean return of the last [`EPISODE_WINDOW`] finished episodes (NaN before the first).
    pub episode_return: f64,
    /// Mean length of those episodes (NaN before the first).
    pub episode_length: f64,
    /// Mean final distance of those episodes (m) (NaN before the first).
    pub episode_distance: f64,
    /// Episodes finished during this iteration.
    pub episodes_finished: usize,
    /// Episodes ended by an unstable simulation so far.
    pub unstable_episodes: usize,
    /// Environment steps per second over this iteration (rollout + update).
    pub fps: f64,
    /// Seconds spent collecting the rollout.
    pub rollout_secs: f64,
    /// Seconds spent in the PPO update.
    pub update_secs: f64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Losses and diagnostics.
    pub update: UpdateStats,
}

/// Summary of one `train` call.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainReport {
    /// Iterations run.
    pub iterations: usize,
    /// Environment steps taken.
    pub steps: u64,
    /// Seconds of wall-clock time.
    pub seconds: f64,
    /// Every iteration's statistics, in order.
    pub history: Vec<IterationStats>,
}

/// What the observer of a training run wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep training.
    Continue,
    /// Stop after this iteration.
    Stop,
}

/// PPO training of one policy on one robot.
pub struct Trainer {
    config: PpoConfig,
    policy: Policy,
    env: VecEnv,
    updater: PpoUpdater,
    reward_scaler: RewardScaler,
    rng: ChaCha8Rng,
    buffer: RolloutBuffer,
    window: VecDeque<EpisodeStats>,
    steps: u64,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("config", &self.config)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Trainer {
    /// A trainer for `policy` on the pool `env` (which must have `config.num_envs`
    /// environments of the robot the policy is bound to). PPO settings come from `config`;
    /// the network shape is the policy's own. `seed` drives action noise and minibatch order.
    pub fn new(policy: Policy, env: VecEnv, config: PpoConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        if env.n_envs() != config.num_envs {
            return Err(RlError::BadConfig(format!(
                "the pool has {} environments but num_envs is {}",
                env.n_envs(),
                config.num_envs
            )));
        }
        if env.spec() != policy.spec() {
            policy.check_fits(env.spec())?;
            return Err(RlError::Incompatible(
                "the policy is bound to a different robot than the pool's; call Policy::rebind \
                 with the pool's EnvSpec first"
                    .into(),
            ));
        }
        let feat = policy.features().len();
        let buffer = RolloutBuffer::new(
            config.num_envs,
            config.num_steps,
            feat,
            policy.spec().action_dim,
        );
        let mut reward_scaler = RewardScaler::new(config.gamma);
        reward_scaler.stats = policy.return_stats().clone();
        Ok(Trainer {
            updater: PpoUpdater::new(&config),
            rng: ChaCha8Rng::seed_from_u64(seed),
            config,
            policy,
            env,
            reward_scaler,
            buffer,
            window: VecDeque::with_capacity(EPISODE_WINDOW),
            steps: 0,
        })
    }

    /// The policy being trained.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    /// Ends training and returns the policy.
    pub fn into_policy(self) -> Policy {
        self.policy
    }

    /// The PPO settings.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// Environment steps taken by this trainer.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The environment pool.
    pub fn env(&self) -> &VecEnv {
        &self.env
    }

    /// Trains for at least `total_steps` environment steps (whole iterations of
    /// `num_envs × num_steps`). After every iteration `observer` sees the statistics and the
    /// policy and may stop the run early.
    pub fn train(
        &mut self,
        total_steps: u64,
        observer: &mut dyn FnMut(&IterationStats, &Policy) -> Result<Flow>,
    ) -> Result<TrainReport> {
        let batch = self.config.batch_size() as u64;
        let iterations = total_steps.div_ceil(batch).max(1) as usize;
        let start = Instant::now();
        let start_steps = self.steps;
        let mut history = Vec::with_capacity(iterations);
        for it in 1..=iterations {
            let mut stats = self.iterate(learning_rate(&self.config, it, iterations))?;
            stats.iteration = it;
            let flow = observer(&stats, &self.policy)?;
            history.push(stats);
            if flow == Flow::Stop {
                break;
            }
        }
        Ok(TrainReport {
            iterations: history.len(),
            steps: self.steps - start_steps,
            seconds: start.elapsed().as_secs_f64(),
            history,
        })
    }

    /// One rollout of `num_envs × num_steps` steps and one PPO update at learning rate `lr`.
    pub fn iterate(&mut self, lr: f64) -> Result<IterationStats> {
        let t0 = Instant::now();
        let inference = self.policy.inference();
        let finished = self.collect(&inference)?;
        let t1 = Instant::now();
        let update = self.updater.update(
            &mut self.policy,
            &self.buffer,
            &self.config,
            lr,
            &mut self.rng,
        )?;
        self.policy
            .set_return_stats(self.reward_scaler.stats.clone());
        let t2 = Instant::now();
        let n = self.buffer.len() as u64;
        self.steps += n;
        self.policy.add_steps(n);
        let mean = |f: fn(&EpisodeStats) -> f64| {
            if self.window.is_empty() {
                f64::NAN
            } else {
                self.window.iter().map(f).sum::<f64>() / self.window.len() as f64
            }
        };
        let secs = (t2 - t0).as_secs_f64();
        Ok(IterationStats {
            iteration: 0,
            steps: self.steps,
            policy_steps: self.policy.steps_trained(),
            episode_return: mean(|e| e.episode_return),
            episode_length: mean(|e| e.length as f64),
            episode_distance: mean(|e| e.distance),
            episodes_finished: finished,
            unstable_episodes: self.env.unstable_episodes(),
            fps: n as f64 / secs.max(1e-9),
            rollout_secs: (t1 - t0).as_secs_f64(),
            update_secs: (t2 - t1).as_secs_f64(),
            learning_rate: lr,
            update,
        })
    }

    /// Current observations of the pool, normalised with (updated) running statistics.
    fn observe(&mut self, update_stats: bool, out: &mut Vec<f32>) {
        let kind = self.policy.kind();
        let raw = match kind {
            PolicyKind::Mlp => self.env.obs_flat(),
            PolicyKind::Graph => self.env.obs_nodes(),
        };
        out.clear();
        out.extend_from_slice(raw);
        if self.config.norm_obs {
            if update_stats {
                self.policy.obs_normalizer_mut().update(raw);
            }
            self.policy
                .obs_normalizer()
                .normalize(out, self.config.clip_obs);
        }
    }

    /// Fills the buffer with one rollout; returns the number of episodes finished.
    ///
    /// Each step runs only what it needs ([`Inference::rollout_heads`]); values missing then
    /// are computed afterwards in large batches, for the stored observations, the last one of
    /// each environment and the final observations of truncated episodes.
    fn collect(&mut self, inference: &Inference) -> Result<usize> {
        let (e_n, t_n) = (self.config.num_envs, self.config.num_steps);
        let nu = self.policy.spec().action_dim;
        let heads = inference.rollout_heads();
        self.buffer.clear();
        let mut obs = Vec::new();
        let mut actions = vec![0.0f32; e_n * nu];
        let mut step = StepForward::default();
        // Normalised final observations of truncated episodes and their sample indices.
        let (mut finals, mut final_at) = (Vec::new(), Vec::new());
        let mut finished = 0usize;
        for t in 0..t_n {
            self.observe(true, &mut obs);
            let out = step.run(inference, &obs, e_n, heads);
            if out.mean.iter().chain(&out.value).any(|v| !v.is_finite()) {
                return Err(RlError::NonFinite("policy output during rollout".into()));
            }
            for (e, a) in actions.chunks_exact_mut(nu).enumerate() {
                let logp = sample_action(
                    &out.mean[e * nu..(e + 1) * nu],
                    &out.log_std,
                    &mut self.rng,
                    a,
                );
                self.buffer.logp.push(logp as f32);
            }
            if heads == Heads::Both {
                self.buffer.values.extend_from_slice(&out.value);
            }
            self.buffer.obs.extend_from_slice(&obs);
            self.buffer.actions.extend_from_slice(&actions);

            self.env.step(&actions)?;

            let dones: Vec<bool> = self
                .env
                .terminated()
                .iter()
                .zip(self.env.truncated())
                .map(|(a, b)| *a || *b)
                .collect();
            let rewards = if self.config.norm_reward {
                self.reward_scaler
                    .scale(self.env.rewards(), &dones, self.config.clip_reward)
            } else {
                self.env.rewards().to_vec()
            };
            self.buffer
                .rewards
                .extend(rewards.iter().map(|&r| r as f32));
            self.buffer.dones.extend_from_slice(&dones);
            self.buffer
                .truncated
                .extend_from_slice(self.env.truncated());
            self.buffer.bootstrap.extend(std::iter::repeat_n(0.0, e_n));
            for e in (0..e_n).filter(|&e| self.env.truncated()[e]) {
                self.final_observation(e, &mut finals);
                final_at.push(t * e_n + e);
            }
            for ep in self.env.drain_episodes() {
                finished += 1;
                if self.window.len() == EPISODE_WINDOW {
                    self.window.pop_front();
                }
                self.window.push_back(ep);
            }
        }
        if heads != Heads::Both {
            self.buffer.values = critic_values(inference, &self.buffer.obs, e_n * t_n)?;
        }
        self.observe(false, &mut obs);
        obs.extend_from_slice(&finals);
        let tail = critic_values(inference, &obs, e_n + final_at.len())?;
        let (last, bootstrap) = tail.split_at(e_n);
        for (&i, &v) in final_at.iter().zip(bootstrap) {
            self.buffer.bootstrap[i] = v;
        }
        self.buffer
            .compute_gae(last, self.config.gamma, self.config.gae_lambda);
        Ok(finished)
    }

    /// Appends the normalised final observation of environment `e`'s episode that was
    /// truncated in the last step.
    fn final_observation(&self, e: usize, out: &mut Vec<f32>) {
        let len = self.policy.features().len();
        let raw = match self.policy.kind() {
            PolicyKind::Mlp => self.env.final_obs_flat(),
            PolicyKind::Graph => self.env.final_obs_nodes(),
        };
        let start = out.len();
        out.extend_from_slice(&raw[e * len..(e + 1) * len]);
        if self.config.norm_obs {
            self.policy
                .obs_normalizer()
                .normalize(&mut out[start..], self.config.clip_obs);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::loss::gaussian_logp;
    use crate::robot::RobotSetup;

    #[test]
    fn learning_rate_anneals_linearly_to_one_nth_in_the_last_iteration() {
        let mut cfg = PpoConfig {
            learning_rate: 1e-3,
            ..PpoConfig::default()
        };
        let lrs: Vec<f64> = (1..=4).map(|it| learning_rate(&cfg, it, 4)).collect();
        for (got, want) in lrs.iter().zip([1e-3, 7.5e-4, 5e-4, 2.5e-4]) {
            assert!((got - want).abs() < 1e-15, "{lrs:?}");
        }
        cfg.anneal_lr = false;
        assert!((1..=4).all(|it| learning_rate(&cfg, it, 4) == 1e-3));
    }

    /// The rollout computes an action's log-probability from its noise ε; the update from
    /// the stored action, mean and log-std. They must agree, or the first ratio is not 1.
    #[test]
    fn rollout_and_update_log_probabilities_agree() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut worst = 0.0f64;
        for trial in 0..200 {
            let nu = 1 + trial % 7;
            let mean: Vec<f32> = (0..nu).map(|_| standard_normal(&mut rng) as f32).collect();
            let log_std: Vec<f32> = (0..nu)
                .map(|_| (0.8 * standard_normal(&mut rng) - 0.5) as f32)
                .collect();
            let mut action = vec![0.0f32; nu];
            let from_noise = sample_action(&mean, &log_std, &mut rng, &mut action);
            let from_action = gaussian_logp(&action, &mean, &log_std);
            worst = worst.max((from_noise - from_action).abs());
        }
        // The only difference is the rounding of the action to f32.
        assert!(worst < 1e-4, "largest difference {worst:e}");
    }

    fn hopper(horizon: usize) -> RobotSetup {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/robots/hopper.xml");
        let model = mjcf::parse_file(path).expect("starting hopper loads");
        let task = tasks::BuiltinTask::new(tasks::TaskKind::Hopper, physics::Backend::Articulated)
            .with_horizon(horizon);
        RobotSetup::new(Arc::new(task), Arc::new(model))
    }

    /// Every environment reaches the 4-step horizon at the last step of a 4-step rollout:
    /// those steps must carry the critic's value of the episode's final observation (not of
    /// the reset observation that follows), and no other step a bootstrap.
    #[test]
    fn truncated_episodes_bootstrap_with_the_value_of_their_final_observation() {
        for (kind, shared) in [(PolicyKind::Mlp, false), (PolicyKind::Graph, true)] {
            let cfg = PpoConfig {
                num_envs: 3,
                num_steps: 4,
                num_minibatches: 1,
                gnn_shared_trunk: shared,
                ..PpoConfig::default()
            };
            let robot = hopper(4);
            let env = robot.pool(3, 5).expect("pool");
            let policy = Policy::new(kind, env.spec(), &cfg, 1).expect("policy");
            let mut trainer = Trainer::new(policy, env, cfg.clone(), 2).expect("trainer");
            let inference = trainer.policy.inference();
            trainer.collect(&inference).expect("rollout");
            let buf = &trainer.buffer;
            let last = 3 * cfg.num_envs;
            assert!(
                buf.truncated[last..].iter().all(|&t| t),
                "{kind}: all hit the horizon"
            );
            assert!(buf.truncated[..last].iter().all(|&t| !t));
            assert!(buf.bootstrap[..last].iter().all(|&v| v == 0.0));
            // The final observations, normalised as the rollout did, through the critic.
            let mut finals = Vec::new();
            for e in 0..cfg.num_envs {
                trainer.final_observation(e, &mut finals);
            }
            let want = inference
                .forward(&finals, cfg.num_envs)
                .expect("values")
                .value;
            for (got, want) in buf.bootstrap[last..].iter().zip(&want) {
                assert!(
                    (got - want).abs() <= 1e-6 * (1.0 + want.abs()),
                    "{kind}: {got} vs {want}"
                );
            }
            // …which differ from the values of the observations the pool continues from.
            let mut now = Vec::new();
            trainer.observe(false, &mut now);
            let next = inference.forward(&now, cfg.num_envs).expect("values").value;
            assert_ne!(want, next);
        }
    }
}
