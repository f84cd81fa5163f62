//! One PPO update: epochs × shuffled minibatches of the clipped surrogate, the (clipped)
//! value loss and the entropy bonus, with global gradient-norm clipping and Adam.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::buffer::RolloutBuffer;
use crate::config::PpoConfig;
use crate::error::{Result, RlError};
use crate::policy::{Policy, PolicyNet, input_tensor, train_device};

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_3;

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

/// Owns the optimiser state across updates.
pub struct PpoUpdater {
    optim: ModuleOptimizer,
    device: Device,
}

impl std::fmt::Debug for PpoUpdater {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PpoUpdater").finish_non_exhaustive()
    }
}

/// Sums the squares of every parameter's gradient.
struct GradNorm<'a> {
    grads: &'a GradientsParams,
    sum_sq: f64,
}

impl ModuleVisitor for GradNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            self.sum_sq += g.square().sum().into_scalar::<f32>() as f64;
        }
    }
}

/// Multiplies every parameter's gradient by `scale`.
struct GradScale<'a> {
    grads: &'a mut GradientsParams,
    scale: f32,
}

impl ModuleVisitor for GradScale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register::<D>(param.id, g.mul_scalar(self.scale));
        }
    }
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

fn tensor1(v: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), device)
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

impl PpoUpdater {
    /// Fresh Adam state.
    pub fn new(config: &PpoConfig) -> Self {
        let optim = AdamConfig::new()
            .with_epsilon(config.adam_eps as f32)
            .init();
        PpoUpdater {
            optim,
            device: train_device(),
        }
    }

    /// Runs `update_epochs` epochs over `buffer` (advantages computed) at learning rate `lr`.
    ///
    /// Each minibatch is split into [`PpoConfig::update_shards`] shards whose gradients are
    /// computed in parallel (on forked copies of the network, so the autodiff graphs are
    /// independent) and summed in shard order: the result does not depend on the number of
    /// threads.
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
        let mut stats = UpdateStats::default();
        let mut steps = 0usize;
        let mut kl_stop = false;

        for _epoch in 0..config.update_epochs {
            let order = permutation(n, rng);
            for chunk in order.chunks(mb) {
                if chunk.len() < 2 {
                    continue;
                }
                let adv = minibatch_advantages(buffer, chunk, config.norm_adv);
                let shards = config.update_shards.clamp(1, chunk.len() / 2);
                let size = chunk.len().div_ceil(shards);
                let pieces: Vec<(&[usize], &[f32])> =
                    chunk.chunks(size).zip(adv.chunks(size)).collect();
                let total = chunk.len() as f64;
                let nets: Vec<PolicyNet> = (0..pieces.len())
                    .map(|i| {
                        if i == 0 {
                            policy.net().clone()
                        } else {
                            policy.net().clone().fork(&self.device)
                        }
                    })
                    .collect();
                let policy_ref: &Policy = policy;
                let results: Vec<Result<ShardOut>> = nets
                    .into_par_iter()
                    .zip(pieces.into_par_iter())
                    .map(|(net, (idx, adv))| {
                        shard_gradients(
                            &net,
                            policy_ref,
                            buffer,
                            idx,
                            adv,
                            idx.len() as f64 / total,
                            config,
                            &self.device,
                        )
                    })
                    .collect();
                let mut outs = Vec::with_capacity(results.len());
                for r in results {
                    outs.push(r?);
                }
                let mut iter = outs.into_iter();
                let Some(first) = iter.next() else {
                    continue;
                };
                let mut diag = first.diag;
                let mut gp = first.grads;
                for other in iter {
                    diag.add(&other.diag);
                    let mut merge = GradMerge {
                        into: &mut gp,
                        from: other.grads,
                    };
                    policy.net().visit(&mut merge);
                }
                if !diag.loss.is_finite() {
                    return Err(RlError::NonFinite("PPO loss".into()));
                }
                let mut norm = GradNorm {
                    grads: &gp,
                    sum_sq: 0.0,
                };
                policy.net().visit(&mut norm);
                let grad_norm = norm.sum_sq.sqrt();
                if !grad_norm.is_finite() {
                    return Err(RlError::NonFinite("gradient".into()));
                }
                if grad_norm > config.max_grad_norm {
                    let mut scale = GradScale {
                        grads: &mut gp,
                        scale: (config.max_grad_norm / (grad_norm + 1e-6)) as f32,
                    };
                    policy.net().visit(&mut scale);
                }
                let net: PolicyNet = policy.net().clone();
                let net = self.optim.step(lr, net, gp);
                policy.set_net(net);

                stats.policy_loss += diag.policy_loss;
                stats.value_loss += diag.value_loss;
                stats.entropy += diag.entropy;
                stats.approx_kl += diag.approx_kl;
                stats.clip_frac += diag.clip_frac;
                stats.grad_norm += grad_norm;
                steps += 1;
                if let Some(target) = config.target_kl
                    && diag.approx_kl > target
                {
                    kl_stop = true;
                    break;
                }
            }
            if kl_stop {
                break;
            }
        }
        if steps > 0 {
            let k = steps as f64;
            stats.policy_loss /= k;
            stats.value_loss /= k;
            stats.entropy /= k;
            stats.approx_kl /= k;
            stats.clip_frac /= k;
            stats.grad_norm /= k;
        }
        stats.grad_steps = steps;
        stats.explained_variance = explained_variance(&buffer.values, &buffer.returns);
        Ok(stats)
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

/// Loss terms of one shard, already weighted by the shard's share of the minibatch.
#[derive(Debug, Clone, Copy, Default)]
struct Diag {
    loss: f64,
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    approx_kl: f64,
    clip_frac: f64,
}

impl Diag {
    fn add(&mut self, o: &Diag) {
        self.loss += o.loss;
        self.policy_loss += o.policy_loss;
        self.value_loss += o.value_loss;
        self.entropy += o.entropy;
        self.approx_kl += o.approx_kl;
        self.clip_frac += o.clip_frac;
    }
}

struct ShardOut {
    grads: GradientsParams,
    diag: Diag,
}

/// Adds `from`'s gradients into `into`, parameter by parameter.
struct GradMerge<'a> {
    into: &'a mut GradientsParams,
    from: GradientsParams,
}

impl ModuleVisitor for GradMerge<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let Some(b) = self.from.remove::<D>(param.id) else {
            return;
        };
        let sum = match self.into.remove::<D>(param.id) {
            Some(a) => a + b,
            None => b,
        };
        self.into.register::<D>(param.id, sum);
    }
}

/// Forward and backward of the PPO loss on the samples `idx` (advantages `adv`), scaled by
/// `weight` (the shard's share of the minibatch), with `net`.
#[allow(clippy::too_many_arguments)]
fn shard_gradients(
    net: &PolicyNet,
    policy: &Policy,
    buffer: &RolloutBuffer,
    idx: &[usize],
    adv: &[f32],
    weight: f64,
    config: &PpoConfig,
    dev: &Device,
) -> Result<ShardOut> {
    let b = idx.len();
    let nu = buffer.action_dim;
    let feat = buffer.feat_len;
    let mut obs = Vec::with_capacity(b * feat);
    let mut act = Vec::with_capacity(b * nu);
    let (mut old_logp, mut ret, mut old_v) = (
        Vec::with_capacity(b),
        Vec::with_capacity(b),
        Vec::with_capacity(b),
    );
    for &i in idx {
        obs.extend_from_slice(&buffer.obs[i * feat..(i + 1) * feat]);
        act.extend_from_slice(&buffer.actions[i * nu..(i + 1) * nu]);
        old_logp.push(buffer.logp[i]);
        ret.push(buffer.returns[i]);
        old_v.push(buffer.values[i]);
    }
    let x = input_tensor(policy.kind(), policy.spec(), policy.config(), &obs, b, dev);
    let actions = Tensor::<2>::from_data(TensorData::new(act, [b, nu]), dev);
    let old_logp = tensor1(old_logp, dev);
    let adv = tensor1(adv.to_vec(), dev);
    let ret = tensor1(ret, dev);
    let old_v = tensor1(old_v, dev);

    let (mean, log_std, value) = net.forward(x, policy.tree(), b);
    let inv_std = log_std.clone().neg().exp().unsqueeze::<2>();
    let z = (actions - mean) * inv_std;
    let logp = z.square().sum_dim(1).squeeze_dim::<1>(1).mul_scalar(-0.5)
        - log_std.clone().sum().unsqueeze::<1>()
        - (0.5 * LN_2PI * nu as f64);
    let log_ratio = logp - old_logp;
    let ratio = log_ratio.clone().exp();
    let c = config.clip_coef;
    let pg1 = adv.clone().neg() * ratio.clone();
    let pg2 = adv.neg() * ratio.clone().clamp(1.0 - c, 1.0 + c);
    let pg_loss = pg1.max_pair(pg2).mean();

    let v_err = (value.clone() - ret.clone()).square();
    let v_loss = if config.clip_vloss {
        let clipped = old_v.clone() + (value - old_v).clamp(-c, c);
        let v_err2 = (clipped - ret).square();
        v_err.max_pair(v_err2).mean().mul_scalar(0.5)
    } else {
        v_err.mean().mul_scalar(0.5)
    };
    let entropy = log_std.sum().add_scalar(0.5 * (1.0 + LN_2PI) * nu as f64);
    let loss = (pg_loss.clone() + v_loss.clone().mul_scalar(config.vf_coef)
        - entropy.clone().mul_scalar(config.ent_coef))
    .mul_scalar(weight);

    let lr_d = log_ratio.detach();
    let ratio_d = ratio.detach();
    let diag = Diag {
        loss: scalar(loss.clone().detach()),
        policy_loss: weight * scalar(pg_loss.detach()),
        value_loss: weight * scalar(v_loss.detach()),
        entropy: weight * scalar(entropy.detach()),
        approx_kl: weight * scalar((ratio_d.clone().sub_scalar(1.0) - lr_d).mean()),
        clip_frac: weight * scalar(ratio_d.sub_scalar(1.0).abs().greater_elem(c).float().mean()),
    };
    let grads = loss.backward();
    let grads = GradientsParams::from_grads(grads, net);
    Ok(ShardOut { grads, diag })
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
