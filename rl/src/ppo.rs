//! One PPO update: epochs × shuffled minibatches of the clipped surrogate, the (clipped)
//! value loss and the entropy bonus ([`crate::loss`]), with global gradient-norm clipping and
//! Adam over the flat parameter buffer ([`crate::adam`]).
//!
//! Each minibatch is split into [`PpoConfig::update_shards`] shards; their gradients are
//! computed in parallel by the fused kernels, each shard in its own buffers, and summed in
//! shard order, so the result depends on the configuration only, not on the thread count.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::adam::Adam;
use crate::buffer::RolloutBuffer;
use crate::config::PpoConfig;
use crate::error::{Result, RlError};
use crate::kernel::{Heads, Net, OutputGrads, Workspace};
use crate::linalg::axpy;
use crate::loss::{LossTerms, Samples, ppo_loss};
use crate::policy::{Features, Policy};

/// Losses and diagnostics of one update (means over minibatches).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UpdateStats {
    /// Clipped-surrogate policy loss.
    pub policy_loss: f64,
    /// Value loss (½·MSE, clipped if configured).
    pub value_loss: f64,
    /// Entropy of the action distribution (nats, summed over actions).
    pub entropy: f64,
    /// Approximate KL(old‖new) (the `(r − 1) − ln r` estimator).
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped.
    pub clip_frac: f64,
    /// Global gradient norm before clipping.
    pub grad_norm: f64,
    /// Explained variance of the value predictions on this batch.
    pub explained_variance: f64,
    /// Gradient steps taken.
    pub grad_steps: usize,
}

/// One shard's inputs, buffers and results, kept across minibatches.
#[derive(Debug, Default)]
struct Shard {
    obs: Vec<f32>,
    input: Vec<f32>,
    actions: Vec<f32>,
    old_logp: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    old_values: Vec<f32>,
    ws: Workspace,
    dout: OutputGrads,
    grads: Vec<f32>,
    terms: LossTerms,
}

impl Shard {
    /// Copies the samples `idx` (advantages `adv`) out of the rollout.
    fn gather(&mut self, buffer: &RolloutBuffer, idx: &[usize], adv: &[f32]) {
        let (feat, nu) = (buffer.feat_len, buffer.action_dim);
        self.obs.clear();
        self.actions.clear();
        self.old_logp.clear();
        self.returns.clear();
        self.old_values.clear();
        for &i in idx {
            self.obs
                .extend_from_slice(&buffer.obs[i * feat..(i + 1) * feat]);
            self.actions
                .extend_from_slice(&buffer.actions[i * nu..(i + 1) * nu]);
            self.old_logp.push(buffer.logp[i]);
            self.returns.push(buffer.returns[i]);
            self.old_values.push(buffer.values[i]);
        }
        self.advantages.clear();
        self.advantages.extend_from_slice(adv);
    }

    /// Loss and gradient (scaled by `weight`) of the gathered samples.
    fn gradient(&mut self, net: &Net<'_>, features: &Features, config: &PpoConfig, weight: f64) {
        let b = self.old_logp.len();
        features.network_input(&self.obs, b, &mut self.input);
        net.forward(&self.input, b, Heads::Both, &mut self.ws);
        let samples = Samples {
            actions: &self.actions,
            old_logp: &self.old_logp,
            advantages: &self.advantages,
            returns: &self.returns,
            old_values: &self.old_values,
        };
        self.terms = ppo_loss(
            &self.ws.mean,
            &self.ws.log_std,
            &self.ws.value,
            &samples,
            config,
            weight,
            &mut self.dout,
        );
        self.grads.resize(net.layout.len, 0.0);
        net.backward(&self.input, b, &self.dout, &mut self.ws, &mut self.grads);
    }
}

/// The PPO loss of `samples` (stored features `obs`, one row per sample) scaled by `weight`,
/// and its gradient with respect to every parameter of `policy` (flat layout), by the fused
/// kernels: what [`PpoUpdater`] computes for each shard ([`crate::reference::loss_gradients`]
/// is burn's version).
pub fn loss_gradients(
    policy: &Policy,
    obs: &[f32],
    samples: &Samples<'_>,
    config: &PpoConfig,
    weight: f64,
) -> (LossTerms, Vec<f32>) {
    let mut shard = Shard {
        obs: obs.to_vec(),
        actions: samples.actions.to_vec(),
        old_logp: samples.old_logp.to_vec(),
        advantages: samples.advantages.to_vec(),
        returns: samples.returns.to_vec(),
        old_values: samples.old_values.to_vec(),
        ..Shard::default()
    };
    shard.gradient(&policy.net(), &policy.features(), config, weight);
    (shard.terms, shard.grads)
}

/// Owns the optimiser state and the update's buffers across updates.
#[derive(Debug)]
pub struct PpoUpdater {
    adam: Option<Adam>,
    adam_eps: f64,
    shards: Vec<Shard>,
}

/// Fisher–Yates shuffle of `0..n`.
fn permutation(n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
    v
}

/// Running sums of the per-minibatch diagnostics.
#[derive(Debug, Default)]
struct Totals {
    terms: LossTerms,
    grad_norm: f64,
    steps: usize,
}

impl PpoUpdater {
    /// Fresh Adam state (sized on the first update).
    pub fn new(config: &PpoConfig) -> Self {
        PpoUpdater {
            adam: None,
            adam_eps: config.adam_eps,
            shards: Vec::new(),
        }
    }

    /// Runs `update_epochs` epochs over `buffer` (advantages computed) at learning rate `lr`.
    pub fn update(
        &mut self,
        policy: &mut Policy,
        buffer: &RolloutBuffer,
        config: &PpoConfig,
        lr: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats> {
        let n = buffer.len();
        let mb = config.minibatch_size().min(n);
        let n_params = policy.num_params();
        if self.adam.as_ref().is_none_or(|a| a.len() != n_params) {
            self.adam = Some(Adam::new(n_params, self.adam_eps));
        }
        let mut totals = Totals::default();
        'epochs: for _epoch in 0..config.update_epochs {
            let order = permutation(n, rng);
            for chunk in order.chunks(mb) {
                if chunk.len() < 2 {
                    continue;
                }
                let (terms, grad_norm) = self.minibatch_step(policy, buffer, chunk, config, lr)?;
                totals.terms.add(&terms);
                totals.grad_norm += grad_norm;
                totals.steps += 1;
                if config.target_kl.is_some_and(|t| terms.approx_kl > t) {
                    break 'epochs;
                }
            }
        }
        let k = totals.steps.max(1) as f64;
        let t = &totals.terms;
        Ok(UpdateStats {
            policy_loss: t.policy_loss / k,
            value_loss: t.value_loss / k,
            entropy: t.entropy / k,
            approx_kl: t.approx_kl / k,
            clip_frac: t.clip_frac / k,
            grad_norm: totals.grad_norm / k,
            explained_variance: explained_variance(&buffer.values, &buffer.returns),
            grad_steps: totals.steps,
        })
    }

    /// Gradient of one minibatch (in shards, in parallel), clipping and one Adam step; returns
    /// the loss terms and the gradient norm before clipping.
    fn minibatch_step(
        &mut self,
        policy: &mut Policy,
        buffer: &RolloutBuffer,
        chunk: &[usize],
        config: &PpoConfig,
        lr: f64,
    ) -> Result<(LossTerms, f64)> {
        let adv = minibatch_advantages(buffer, chunk, config.norm_adv);
        let n_shards = config.update_shards.clamp(1, chunk.len() / 2);
        let size = chunk.len().div_ceil(n_shards);
        let n_shards = chunk.len().div_ceil(size);
        if self.shards.len() < n_shards {
            self.shards.resize_with(n_shards, Shard::default);
        }
        let total = chunk.len() as f64;
        let features = policy.features();
        let net = policy.net();
        self.shards[..n_shards]
            .par_iter_mut()
            .zip(chunk.par_chunks(size).zip(adv.par_chunks(size)))
            .for_each(|(shard, (idx, adv))| {
                shard.gather(buffer, idx, adv);
                shard.gradient(&net, &features, config, idx.len() as f64 / total);
            });
        let (first, rest) = self.shards[..n_shards].split_at_mut(1);
        let grads = &mut first[0].grads;
        let mut terms = first[0].terms;
        for s in rest.iter() {
            axpy(grads, 1.0, &s.grads);
            terms.add(&s.terms);
        }
        if !terms.loss.is_finite() {
            return Err(RlError::NonFinite("PPO loss".into()));
        }
        let grad_norm = grads
            .iter()
            .map(|&g| g as f64 * g as f64)
            .sum::<f64>()
            .sqrt();
        if !grad_norm.is_finite() {
            return Err(RlError::NonFinite("gradient".into()));
        }
        if grad_norm > config.max_grad_norm {
            let scale = (config.max_grad_norm / (grad_norm + 1e-6)) as f32;
            grads.iter_mut().for_each(|g| *g *= scale);
        }
        let adam = self
            .adam
            .as_mut()
            .unwrap_or_else(|| unreachable!("created at the start of the update"));
        adam.step(policy.params_mut(), grads, lr);
        Ok((terms, grad_norm))
    }
}

/// The minibatch's advantages, normalised over the whole minibatch if asked.
fn minibatch_advantages(buffer: &RolloutBuffer, chunk: &[usize], normalize: bool) -> Vec<f32> {
    let mut adv: Vec<f32> = chunk.iter().map(|&i| buffer.advantages[i]).collect();
    let b = adv.len();
    if normalize && b > 1 {
        let mean = adv.iter().map(|&a| a as f64).sum::<f64>() / b as f64;
        let var = adv.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>() / (b - 1) as f64;
        let std = var.sqrt() + 1e-8;
        adv.iter_mut()
            .for_each(|a| *a = ((*a as f64 - mean) / std) as f32);
    }
    adv
}

/// 1 − Var(returns − values)/Var(returns) (NaN-free: 0 when the returns are constant).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = returns.len() as f64;
    if n < 2.0 {
        return 0.0;
    }
    let mean = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>() / n;
    let mr = mean(&mut returns.iter().map(|&r| r as f64));
    let var_r = mean(&mut returns.iter().map(|&r| (r as f64 - mr).powi(2)));
    let diff: Vec<f64> = returns
        .iter()
        .zip(values)
        .map(|(&r, &v)| r as f64 - v as f64)
        .collect();
    let md = diff.iter().sum::<f64>() / n;
    let var_d = diff.iter().map(|d| (d - md).powi(2)).sum::<f64>() / n;
    if var_r <= 0.0 {
        0.0
    } else {
        1.0 - var_d / var_r
    }
}
