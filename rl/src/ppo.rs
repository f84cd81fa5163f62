//! One PPO update: epochs × shuffled minibatches of the clipped surrogate, the (clipped)
//! value loss and the entropy bonus, with global gradient-norm clipping and Adam.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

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
        let nu = buffer.action_dim;
        let feat = buffer.feat_len;
        let kind = policy.kind();
        let spec = policy.spec().clone();
        let mut stats = UpdateStats::default();
        let mut steps = 0usize;
        let mut kl_stop = false;
        let mut mb_obs = Vec::with_capacity(mb * feat);

        for _epoch in 0..config.update_epochs {
            let order = permutation(n, rng);
            for chunk in order.chunks(mb) {
                if chunk.len() < mb && chunk.len() < 2 {
                    continue;
                }
                let b = chunk.len();
                mb_obs.clear();
                let mut act = Vec::with_capacity(b * nu);
                let (mut old_logp, mut adv, mut ret, mut old_v) = (
                    Vec::with_capacity(b),
                    Vec::with_capacity(b),
                    Vec::with_capacity(b),
                    Vec::with_capacity(b),
                );
                for &i in chunk {
                    mb_obs.extend_from_slice(&buffer.obs[i * feat..(i + 1) * feat]);
                    act.extend_from_slice(&buffer.actions[i * nu..(i + 1) * nu]);
                    old_logp.push(buffer.logp[i]);
                    adv.push(buffer.advantages[i]);
                    ret.push(buffer.returns[i]);
                    old_v.push(buffer.values[i]);
                }
                if config.norm_adv && b > 1 {
                    let mean = adv.iter().map(|&a| a as f64).sum::<f64>() / b as f64;
                    let var = adv.iter().map(|&a| (a as f64 - mean).powi(2)).sum::<f64>()
                        / (b - 1) as f64;
                    let std = var.sqrt() + 1e-8;
                    adv.iter_mut()
                        .for_each(|a| *a = ((*a as f64 - mean) / std) as f32);
                }
                let dev = &self.device;
                let x = input_tensor(kind, &spec, &mb_obs, b, dev);
                let actions = Tensor::<2>::from_data(TensorData::new(act, [b, nu]), dev);
                let old_logp = tensor1(old_logp, dev);
                let adv = tensor1(adv, dev);
                let ret = tensor1(ret, dev);
                let old_v = tensor1(old_v, dev);

                let (mean, log_std, value) = policy.net().forward(x, policy.tree(), b);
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
                let loss = pg_loss.clone() + v_loss.clone().mul_scalar(config.vf_coef)
                    - entropy.clone().mul_scalar(config.ent_coef);

                // Diagnostics (no gradient).
                let lr_d = log_ratio.detach();
                let ratio_d = ratio.detach();
                let approx_kl = scalar((ratio_d.clone().sub_scalar(1.0) - lr_d).mean());
                let clip_frac =
                    scalar(ratio_d.sub_scalar(1.0).abs().greater_elem(c).float().mean());
                let loss_value = scalar(loss.clone().detach());
                if !loss_value.is_finite() {
                    return Err(RlError::NonFinite("PPO loss".into()));
                }

                let grads = loss.backward();
                let mut gp = GradientsParams::from_grads(grads, policy.net());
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

                stats.policy_loss += scalar(pg_loss.detach());
                stats.value_loss += scalar(v_loss.detach());
                stats.entropy += scalar(entropy.detach());
                stats.approx_kl += approx_kl;
                stats.clip_frac += clip_frac;
                stats.grad_norm += grad_norm;
                steps += 1;
                if let Some(target) = config.target_kl
                    && approx_kl > target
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
