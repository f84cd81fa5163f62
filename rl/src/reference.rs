//! burn as the reference for the fused kernels: the same network ([`crate::nets`], built from
//! the policy's flat parameters) and the same PPO loss, differentiated by burn's autodiff.
//! `rl/tests/kernel_vs_burn.rs` compares outputs and gradients with [`crate::kernel`].

use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};

use crate::config::{PolicyKind, PpoConfig};
use crate::error::Result;
use crate::loss::{LN_2PI, LossTerms, Samples};
use crate::nets::{TreeTensors, to_vec};
use crate::policy::{Policy, PolicyOutput, infer_device, train_device};

fn tensor1(v: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(v.to_vec(), [v.len()]), device)
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}

/// The burn network's input for `batch` stored samples, and the tree for a graph policy.
fn input(
    policy: &Policy,
    samples: &[f32],
    batch: usize,
    device: &Device,
) -> (Tensor<2>, Option<TreeTensors>) {
    let mut rows = Vec::new();
    policy.features().network_input(samples, batch, &mut rows);
    let graph = policy.kind() == PolicyKind::Graph;
    let n_rows = if graph {
        policy.spec().graph.n_nodes * batch
    } else {
        batch
    };
    let width = rows.len() / n_rows.max(1);
    let x = Tensor::from_data(TensorData::new(rows, [n_rows, width]), device);
    let tree = graph.then(|| TreeTensors::new(&policy.spec().graph, device));
    (x, tree)
}

/// burn's forward pass of `policy` on `batch` normalised samples.
pub fn forward(policy: &Policy, samples: &[f32], batch: usize) -> Result<PolicyOutput> {
    let device = infer_device();
    let net = policy.burn_net(&device);
    let (x, tree) = input(policy, samples, batch, &device);
    let (mean, log_std, value) = net.forward(x, tree.as_ref(), batch);
    Ok(PolicyOutput {
        mean: to_vec(mean)?,
        log_std: to_vec(log_std)?,
        value: to_vec(value)?,
    })
}

/// The PPO loss of `samples` (stored features `obs`, `batch` of them) scaled by `weight`, and
/// its gradient with respect to every parameter of `policy` (flat layout), by burn autodiff.
pub fn loss_gradients(
    policy: &Policy,
    obs: &[f32],
    samples: &Samples<'_>,
    config: &PpoConfig,
    weight: f64,
) -> Result<(LossTerms, Vec<f32>)> {
    let dev = train_device();
    let b = samples.old_logp.len();
    let nu = samples.actions.len() / b.max(1);
    let net = policy.burn_net(&dev);
    let (x, tree) = input(policy, obs, b, &dev);
    let actions = Tensor::<2>::from_data(TensorData::new(samples.actions.to_vec(), [b, nu]), &dev);
    let old_logp = tensor1(samples.old_logp, &dev);
    let adv = tensor1(samples.advantages, &dev);
    let ret = tensor1(samples.returns, &dev);
    let old_v = tensor1(samples.old_values, &dev);

    let (mean, log_std, value) = net.forward(x, tree.as_ref(), b);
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
    let terms = LossTerms {
        loss: scalar(loss.clone().detach()),
        policy_loss: weight * scalar(pg_loss.detach()),
        value_loss: weight * scalar(v_loss.detach()),
        entropy: weight * scalar(entropy.detach()),
        approx_kl: weight * scalar((ratio_d.clone().sub_scalar(1.0) - lr_d).mean()),
        clip_frac: weight * scalar(ratio_d.sub_scalar(1.0).abs().greater_elem(c).float().mean()),
    };
    let grads = GradientsParams::from_grads(loss.backward(), &net);
    Ok((terms, net.grads_to_flat(&grads)))
}
