//! The PPO loss on a network's outputs and its gradient with respect to them (the start of the
//! fused backward pass), and the Gaussian log-probability of an action.
//!
//! Per sample `b` with advantage `A`, behaviour log-probability `ℓ_old`, return `R` and old
//! value `V_old` (`c` = `clip_coef`):
//!
//! ```text
//! ℓ      = −½·Σ_k ((a_k − μ_k)/σ_k)² − Σ_k ln σ_k − ½·nu·ln 2π
//! r      = exp(ℓ − ℓ_old)
//! pg     = max(−A·r, −A·clamp(r, 1 − c, 1 + c))
//! v_loss = ½·max((V − R)², (V_old + clamp(V − V_old, −c, c) − R)²)    (½·(V − R)² unclipped)
//! H      = Σ_k ln σ_k + ½·nu·(1 + ln 2π)
//! loss   = weight·(mean_b pg + vf_coef·mean_b v_loss − ent_coef·H)
//! ```

use crate::config::PpoConfig;
use crate::kernel::OutputGrads;

/// ln(2π).
pub const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// Log-density of `action` under the diagonal Gaussian `(mean, exp(log_std))`.
pub fn gaussian_logp(action: &[f32], mean: &[f32], log_std: &[f32]) -> f64 {
    let mut logp = -0.5 * LN_2PI * action.len() as f64;
    for ((&a, &m), &l) in action.iter().zip(mean).zip(log_std) {
        let z = (a as f64 - m as f64) * (-(l as f64)).exp();
        logp -= 0.5 * z * z + l as f64;
    }
    logp
}

/// The training samples of one loss evaluation (all `[B]` except `actions`, `[B, nu]`).
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// Actions taken.
    pub actions: &'a [f32],
    /// Their log-probability under the behaviour policy.
    pub old_logp: &'a [f32],
    /// Advantages (normalised if configured).
    pub advantages: &'a [f32],
    /// Value targets.
    pub returns: &'a [f32],
    /// Value predictions of the behaviour policy.
    pub old_values: &'a [f32],
}

/// Loss terms of one evaluation, each multiplied by its `weight`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LossTerms {
    /// The total loss.
    pub loss: f64,
    /// Clipped-surrogate policy loss.
    pub policy_loss: f64,
    /// Value loss.
    pub value_loss: f64,
    /// Entropy.
    pub entropy: f64,
    /// Approximate KL(old‖new) (`(r − 1) − ln r`).
    pub approx_kl: f64,
    /// Fraction of samples with `|r − 1| > c`.
    pub clip_frac: f64,
}

impl LossTerms {
    /// Adds `o` term by term.
    pub fn add(&mut self, o: &LossTerms) {
        self.loss += o.loss;
        self.policy_loss += o.policy_loss;
        self.value_loss += o.value_loss;
        self.entropy += o.entropy;
        self.approx_kl += o.approx_kl;
        self.clip_frac += o.clip_frac;
    }
}

/// `∂(pg)/∂r` of one sample: the unclipped branch carries the gradient unless the clipped
/// branch is strictly larger (then `r` is outside the clip range and the gradient is 0).
fn surrogate(adv: f64, ratio: f64, c: f64) -> (f64, f64) {
    let pg1 = -adv * ratio;
    let pg2 = -adv * ratio.clamp(1.0 - c, 1.0 + c);
    if pg1 >= pg2 { (pg1, -adv) } else { (pg2, 0.0) }
}

/// Value loss of one sample and its derivative with respect to the value.
fn value_term(v: f64, ret: f64, old_v: f64, c: f64, clip: bool) -> (f64, f64) {
    let e1 = (v - ret) * (v - ret);
    if !clip {
        return (0.5 * e1, v - ret);
    }
    let dv = v - old_v;
    let clipped = old_v + dv.clamp(-c, c);
    let e2 = (clipped - ret) * (clipped - ret);
    if e1 >= e2 {
        (0.5 * e1, v - ret)
    } else {
        let inside = dv > -c && dv < c;
        (0.5 * e2, if inside { clipped - ret } else { 0.0 })
    }
}

/// The PPO loss of `samples` given the network's `mean` `[B, nu]`, per-action `log_std` `[nu]`
/// and `value` `[B]`, scaled by `weight`; writes `∂loss/∂(mean, log_std, value)` into `grads`.
pub fn ppo_loss(
    mean: &[f32],
    log_std: &[f32],
    value: &[f32],
    samples: &Samples<'_>,
    config: &PpoConfig,
    weight: f64,
    grads: &mut OutputGrads,
) -> LossTerms {
    let nu = log_std.len();
    let b_n = value.len();
    let c = config.clip_coef;
    let inv_std: Vec<f64> = log_std.iter().map(|&l| (-(l as f64)).exp()).collect();
    let ls_sum: f64 = log_std.iter().map(|&l| l as f64).sum();
    let per_sample = weight / b_n as f64;
    grads.mean.clear();
    grads.mean.resize(b_n * nu, 0.0);
    grads.value.clear();
    grads.value.resize(b_n, 0.0);
    let mut dls = vec![0.0f64; nu];
    let mut t = LossTerms::default();
    let mut z = vec![0.0f64; nu];
    for (b, &v) in value.iter().enumerate() {
        let mut sq = 0.0;
        for k in 0..nu {
            let i = b * nu + k;
            z[k] = (samples.actions[i] as f64 - mean[i] as f64) * inv_std[k];
            sq += z[k] * z[k];
        }
        let logp = -0.5 * sq - ls_sum - 0.5 * LN_2PI * nu as f64;
        let log_ratio = logp - samples.old_logp[b] as f64;
        let ratio = log_ratio.exp();
        let (pg, dpg_dr) = surrogate(samples.advantages[b] as f64, ratio, c);
        // ∂loss/∂logp of this sample; ∂logp/∂μ_k = z_k/σ_k, ∂logp/∂ln σ_k = z_k² − 1.
        let g = per_sample * dpg_dr * ratio;
        for k in 0..nu {
            grads.mean[b * nu + k] = (g * z[k] * inv_std[k]) as f32;
            dls[k] += g * (z[k] * z[k] - 1.0);
        }
        let (vl, dv) = value_term(
            v as f64,
            samples.returns[b] as f64,
            samples.old_values[b] as f64,
            c,
            config.clip_vloss,
        );
        grads.value[b] = (per_sample * config.vf_coef * dv) as f32;
        t.policy_loss += pg;
        t.value_loss += vl;
        t.approx_kl += (ratio - 1.0) - log_ratio;
        t.clip_frac += f64::from(u8::from((ratio - 1.0).abs() > c));
    }
    let entropy = ls_sum + 0.5 * (1.0 + LN_2PI) * nu as f64;
    grads.log_std.clear();
    grads
        .log_std
        .extend(dls.iter().map(|&d| (d - weight * config.ent_coef) as f32));
    let mean_of = |s: f64| weight * s / b_n as f64;
    let (policy_loss, value_loss) = (mean_of(t.policy_loss), mean_of(t.value_loss));
    LossTerms {
        loss: policy_loss + config.vf_coef * value_loss - weight * config.ent_coef * entropy,
        policy_loss,
        value_loss,
        entropy: weight * entropy,
        approx_kl: mean_of(t.approx_kl),
        clip_frac: mean_of(t.clip_frac),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(clip_vloss: bool) -> PpoConfig {
        PpoConfig {
            clip_coef: 0.2,
            vf_coef: 0.5,
            ent_coef: 0.0,
            clip_vloss,
            ..PpoConfig::default()
        }
    }

    /// One sample with one action: mean 0, σ = 1, action 0 (so ℓ = −½ ln 2π), and the given
    /// behaviour log-probability shift, advantage, return and old value.
    fn one(
        log_ratio: f64,
        adv: f32,
        value: f32,
        ret: f32,
        old_v: f32,
        clip_vloss: bool,
    ) -> (LossTerms, OutputGrads) {
        let logp = gaussian_logp(&[0.0], &[0.0], &[0.0]);
        let old_logp = [(logp - log_ratio) as f32];
        let samples = Samples {
            actions: &[0.0],
            old_logp: &old_logp,
            advantages: &[adv],
            returns: &[ret],
            old_values: &[old_v],
        };
        let mut g = OutputGrads::default();
        let t = ppo_loss(
            &[0.0],
            &[0.0],
            &[value],
            &samples,
            &config(clip_vloss),
            1.0,
            &mut g,
        );
        (t, g)
    }

    #[test]
    fn clipped_surrogate_takes_the_pessimistic_branch() {
        // ∂loss/∂ln σ = −A·r·(z² − 1) = A·r with z = 0: nonzero exactly when the unclipped branch
        // is active.
        // Inside the clip range: loss −A·r, gradient flows.
        let (t, g) = one(0.1, 2.0, 0.0, 0.0, 0.0, true);
        let r = 0.1f64.exp();
        assert!((t.policy_loss + 2.0 * r).abs() < 1e-6, "{t:?}");
        assert!((g.log_std[0] as f64 - 2.0 * r).abs() < 1e-5, "{g:?}");
        assert_eq!(t.clip_frac, 0.0);
        // r > 1 + c with A > 0: the clipped branch −A·(1 + c) is larger, no gradient.
        let (t, g) = one(0.5, 2.0, 0.0, 0.0, 0.0, true);
        assert!((t.policy_loss + 2.0 * 1.2).abs() < 1e-6, "{t:?}");
        assert_eq!(g.log_std[0], 0.0);
        assert_eq!(t.clip_frac, 1.0);
        // r > 1 + c with A < 0: the unclipped branch −A·r is larger (pessimistic), gradient flows.
        let (t, g) = one(0.5, -2.0, 0.0, 0.0, 0.0, true);
        let r = 0.5f64.exp();
        assert!((t.policy_loss - 2.0 * r).abs() < 1e-5, "{t:?}");
        assert!((g.log_std[0] as f64 + 2.0 * r).abs() < 1e-5);
        // r < 1 − c with A < 0: clipped branch −A·(1 − c) is larger, no gradient.
        let (t, g) = one(-0.5, -2.0, 0.0, 0.0, 0.0, true);
        assert!((t.policy_loss - 2.0 * 0.8).abs() < 1e-6, "{t:?}");
        assert_eq!(g.log_std[0], 0.0);
        // Approximate KL (r − 1) − ln r.
        assert!((t.approx_kl - ((-0.5f64).exp() - 1.0 + 0.5)).abs() < 1e-6);
    }

    #[test]
    fn value_loss_is_clipped_around_the_old_value() {
        // Unclipped: ½(V − R)², gradient vf·(V − R).
        let (t, g) = one(0.0, 0.0, 1.0, 3.0, 0.0, false);
        assert!((t.value_loss - 2.0).abs() < 1e-9);
        assert!((g.value[0] + 0.5 * 2.0).abs() < 1e-7);
        // Clipped, V moved 1.0 from V_old = 0 towards R = 3: the clipped prediction 0.2 is
        // further from R, so the loss is ½(0.2 − 3)² and the gradient is 0 (V is past the clip).
        let (t, g) = one(0.0, 0.0, 1.0, 3.0, 0.0, true);
        assert!((t.value_loss - 0.5 * 2.8f64 * 2.8).abs() < 1e-6, "{t:?}");
        assert_eq!(g.value[0], 0.0);
        // V moved away from R: the unclipped error is larger and carries the gradient.
        let (t, g) = one(0.0, 0.0, -1.0, 3.0, 0.0, true);
        assert!((t.value_loss - 8.0).abs() < 1e-6);
        assert!((g.value[0] + 0.5 * 4.0).abs() < 1e-6);
        // Within the clip range both errors agree.
        let (t, g) = one(0.0, 0.0, 0.1, 3.0, 0.0, true);
        assert!((t.value_loss - 0.5 * 2.9f64 * 2.9).abs() < 1e-6);
        assert!((g.value[0] as f64 + 0.5 * 2.9).abs() < 1e-6);
    }

    #[test]
    fn entropy_and_its_gradient() {
        let samples = Samples {
            actions: &[0.3, -0.1],
            old_logp: &[-2.0],
            advantages: &[0.0],
            returns: &[0.0],
            old_values: &[0.0],
        };
        let cfg = PpoConfig {
            ent_coef: 0.5,
            ..config(true)
        };
        let mut g = OutputGrads::default();
        let ls = [-0.5f32, 0.25];
        let t = ppo_loss(&[0.0, 0.0], &ls, &[0.0], &samples, &cfg, 2.0, &mut g);
        let h = -0.25 + (1.0 + LN_2PI);
        assert!((t.entropy - 2.0 * h).abs() < 1e-6);
        assert!((t.loss + 2.0 * 0.5 * h).abs() < 1e-6, "{t:?}");
        // With A = 0 only the entropy bonus moves the log-std: −weight·ent_coef each.
        assert!(g.log_std.iter().all(|&d| (d + 1.0).abs() < 1e-6), "{g:?}");
        assert!(g.mean.iter().all(|&d| d == 0.0));
    }
}
