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

use crate::buffer::RolloutBuffer;
use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::init::standard_normal;
use crate::normalizer::RewardScaler;
use crate::policy::{Inference, Policy, feature_len};
use crate::ppo::{PpoUpdater, UpdateStats};

/// ½·ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Episodes kept for the running means reported with every iteration.
pub const EPISODE_WINDOW: usize = 20;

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
        let feat = feature_len(policy.kind(), policy.spec());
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
            let frac = if self.config.anneal_lr {
                1.0 - (it - 1) as f64 / iterations as f64
            } else {
                1.0
            };
            let mut stats = self.iterate(frac * self.config.learning_rate)?;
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
        let mut inference = self.policy.inference();
        let finished = self.collect(&mut inference)?;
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
    fn collect(&mut self, inference: &mut Inference) -> Result<usize> {
        let (e_n, t_n) = (self.config.num_envs, self.config.num_steps);
        let nu = self.policy.spec().action_dim;
        let gamma = self.config.gamma;
        self.buffer.clear();
        let mut obs = Vec::new();
        let mut actions = vec![0.0f32; e_n * nu];
        let mut finished = 0usize;
        for _ in 0..t_n {
            self.observe(true, &mut obs);
            let out = inference.forward(&obs, e_n)?;
            if out.mean.iter().chain(&out.value).any(|v| !v.is_finite()) {
                return Err(RlError::NonFinite("policy output during rollout".into()));
            }
            let std: Vec<f64> = out.log_std.iter().map(|&l| (l as f64).exp()).collect();
            let log_std_sum: f64 = out.log_std.iter().map(|&l| l as f64).sum();
            for e in 0..e_n {
                let mut logp = -log_std_sum - HALF_LN_2PI * nu as f64;
                for k in 0..nu {
                    let eps = standard_normal(&mut self.rng);
                    actions[e * nu + k] = (out.mean[e * nu + k] as f64 + std[k] * eps) as f32;
                    logp -= 0.5 * eps * eps;
                }
                self.buffer.logp.push(logp as f32);
            }
            self.buffer.obs.extend_from_slice(&obs);
            self.buffer.actions.extend_from_slice(&actions);
            self.buffer.values.extend_from_slice(&out.value);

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
            let mut rewards: Vec<f32> = rewards.iter().map(|&r| r as f32).collect();
            let truncated: Vec<usize> = (0..e_n).filter(|&e| self.env.truncated()[e]).collect();
            if !truncated.is_empty() {
                let bootstrap = self.final_values(inference, &truncated)?;
                for (&e, v) in truncated.iter().zip(bootstrap) {
                    rewards[e] += (gamma * v as f64) as f32;
                }
            }
            self.buffer.rewards.extend_from_slice(&rewards);
            self.buffer.dones.extend_from_slice(&dones);
            for ep in self.env.drain_episodes() {
                finished += 1;
                if self.window.len() == EPISODE_WINDOW {
                    self.window.pop_front();
                }
                self.window.push_back(ep);
            }
        }
        self.observe(false, &mut obs);
        let last = inference.forward(&obs, e_n)?;
        self.buffer
            .compute_gae(&last.value, gamma, self.config.gae_lambda);
        Ok(finished)
    }

    /// Values of the last observation of the episodes that were truncated in the last step.
    fn final_values(&self, inference: &Inference, envs: &[usize]) -> Result<Vec<f32>> {
        let kind = self.policy.kind();
        let (raw, len) = match kind {
            PolicyKind::Mlp => (self.env.final_obs_flat(), self.policy.spec().flat_dim),
            PolicyKind::Graph => (
                self.env.final_obs_nodes(),
                self.policy.spec().graph.n_nodes * self.policy.spec().graph.node_dim,
            ),
        };
        let mut x = Vec::with_capacity(envs.len() * len);
        for &e in envs {
            x.extend_from_slice(&raw[e * len..(e + 1) * len]);
        }
        if self.config.norm_obs {
            self.policy
                .obs_normalizer()
                .normalize(&mut x, self.config.clip_obs);
        }
        Ok(inference.forward(&x, envs.len())?.value)
    }
}
