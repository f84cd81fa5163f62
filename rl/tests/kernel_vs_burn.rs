//! The fused kernels against burn, the reference: for MLP and graph networks (two trunks or
//! one, tanh or ReLU, with and without the root's features) on real robots, the forward
//! outputs agree and the PPO loss gradient of every parameter block matches burn autodiff's
//! (relative error = max |fused − burn| / max |burn| over the block); the fused Adam takes
//! burn's Adam steps.

mod common;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::Tensor;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rl::loss::{Samples, gaussian_logp};
use rl::policy::train_device;
use rl::{Activation, Policy, PolicyKind, PpoConfig};

/// Largest relative gradient error allowed. The kernels reach ≈ 1e-6 (f32 sums in another
/// order); the issue asks for ≤ 1e-4.
const GRAD_TOL: f64 = 1e-5;
/// Largest relative forward error allowed (reached: ≈ 1e-7).
const FORWARD_TOL: f64 = 1e-6;

fn normal(rng: &mut ChaCha8Rng) -> f32 {
    rl::init::standard_normal(rng) as f32
}

/// Named parameter ranges of a layout (each weight, each bias, the log-std).
fn blocks(policy: &Policy) -> Vec<(String, std::ops::Range<usize>)> {
    let layout = policy.shape().layout();
    let mut out = vec![("log_std".to_string(), layout.log_std.clone())];
    for (name, d) in layout.named_layers() {
        out.push((format!("{name}.w"), d.w..d.w + d.inp * d.out));
        out.push((format!("{name}.b"), d.b..d.b + d.out));
    }
    out
}

fn rel_err(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, &v| m.max(v.abs() as f64));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (&x, &y)| m.max((x as f64 - y as f64).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

struct Case {
    name: &'static str,
    kind: PolicyKind,
    robot: (usize, usize),
    config: PpoConfig,
}

fn cases() -> Vec<Case> {
    let base = PpoConfig {
        ent_coef: 0.01,
        ..PpoConfig::default()
    };
    vec![
        Case {
            name: "mlp tanh",
            kind: PolicyKind::Mlp,
            robot: (5, 2),
            config: base.clone(),
        },
        Case {
            name: "mlp relu, 3 layers, unclipped value loss",
            kind: PolicyKind::Mlp,
            robot: (4, 1),
            config: PpoConfig {
                activation: Activation::Relu,
                mlp_layers: 3,
                clip_vloss: false,
                ..base.clone()
            },
        },
        Case {
            name: "graph tanh, two trunks",
            kind: PolicyKind::Graph,
            robot: (5, 2),
            config: base.clone(),
        },
        Case {
            name: "graph relu, shared trunk, root input, 2 rounds, hidden 32",
            kind: PolicyKind::Graph,
            robot: (7, 3),
            config: PpoConfig {
                activation: Activation::Relu,
                gnn_shared_trunk: true,
                gnn_root_input: true,
                gnn_rounds: 2,
                hidden_size: 32,
                ..base.clone()
            },
        },
        Case {
            name: "graph tanh, 2-body robot",
            kind: PolicyKind::Graph,
            robot: (2, 1),
            config: base,
        },
    ]
}

/// A policy for the case with trained-looking (non-initial) weights, and `batch` samples.
fn setup(case: &Case, batch: usize, seed: u64) -> (Policy, Vec<f32>) {
    let robot = common::planar_tree(case.robot.0, case.robot.1);
    let spec = robot.tasks(1).expect("task")[0].spec().clone();
    let mut policy = Policy::new(case.kind, &spec, &case.config, seed).expect("policy");
    // Perturb every weight so the output layers (gain 0.01) and zero biases are not special.
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    let mut params = policy.params().to_vec();
    params
        .iter_mut()
        .for_each(|p| *p += 0.05 * normal(&mut rng));
    policy.set_params(&params).expect("same length");
    let feat = policy.features().len();
    let obs: Vec<f32> = (0..batch * feat)
        .map(|_| normal(&mut rng).clamp(-3.0, 3.0))
        .collect();
    (policy, obs)
}

#[test]
fn forward_outputs_agree_with_burn() {
    for case in cases() {
        let batch = 13;
        let (policy, obs) = setup(&case, batch, 1);
        let fused = policy
            .inference()
            .forward(&obs, batch)
            .expect("fused forward");
        let burn = rl::reference::forward(&policy, &obs, batch).expect("burn forward");
        let errs = [
            rel_err(&fused.mean, &burn.mean),
            rel_err(&fused.log_std, &burn.log_std),
            rel_err(&fused.value, &burn.value),
        ];
        eprintln!(
            "{}: forward relative errors (mean, log_std, value) {errs:?}",
            case.name
        );
        assert!(
            errs.iter().all(|&e| e <= FORWARD_TOL),
            "{}: {errs:?}",
            case.name
        );
    }
}

#[test]
fn loss_gradients_agree_with_burn_autodiff() {
    for case in cases() {
        let batch = 37;
        let (policy, obs) = setup(&case, batch, 2);
        let out = policy.inference().forward(&obs, batch).expect("forward");
        let nu = out.log_std.len();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut actions = Vec::with_capacity(batch * nu);
        let mut old_logp = Vec::with_capacity(batch);
        for b in 0..batch {
            let mean = &out.mean[b * nu..(b + 1) * nu];
            let a: Vec<f32> = mean
                .iter()
                .zip(&out.log_std)
                .map(|(&m, &l)| m + l.exp() * normal(&mut rng))
                .collect();
            // Behaviour log-probabilities off by up to ±0.4: ratios inside and outside the
            // clip range 1 ± 0.2.
            let shift: f64 = rng.random_range(-0.4..0.4);
            old_logp.push((gaussian_logp(&a, mean, &out.log_std) + shift) as f32);
            actions.extend(a);
        }
        let advantages: Vec<f32> = (0..batch).map(|_| normal(&mut rng)).collect();
        let returns: Vec<f32> = out
            .value
            .iter()
            .map(|&v| v + 0.5 * normal(&mut rng))
            .collect();
        let old_values: Vec<f32> = out
            .value
            .iter()
            .map(|&v| v + rng.random_range(-0.4f32..0.4))
            .collect();
        let samples = Samples {
            actions: &actions,
            old_logp: &old_logp,
            advantages: &advantages,
            returns: &returns,
            old_values: &old_values,
        };
        let weight = 0.75;
        let (ft, fg) = rl::ppo::loss_gradients(&policy, &obs, &samples, &case.config, weight);
        let (bt, bg) = rl::reference::loss_gradients(&policy, &obs, &samples, &case.config, weight)
            .expect("burn gradients");
        assert!(
            bt.clip_frac > 0.05 && bt.clip_frac < 0.7,
            "{}: both branches: {bt:?}",
            case.name
        );
        for (name, f, b) in [
            ("loss", ft.loss, bt.loss),
            ("policy_loss", ft.policy_loss, bt.policy_loss),
            ("value_loss", ft.value_loss, bt.value_loss),
            ("entropy", ft.entropy, bt.entropy),
            ("approx_kl", ft.approx_kl, bt.approx_kl),
            ("clip_frac", ft.clip_frac, bt.clip_frac),
        ] {
            assert!(
                (f - b).abs() <= 1e-5 * (1.0 + b.abs()),
                "{}: {name} {f} vs {b}",
                case.name
            );
        }
        let mut worst = (0.0f64, String::new());
        for (block, range) in blocks(&policy) {
            let e = rel_err(&fg[range.clone()], &bg[range]);
            if e > worst.0 {
                worst = (e, block.clone());
            }
            assert!(
                e <= GRAD_TOL,
                "{}: {block}: relative gradient error {e:.2e}",
                case.name
            );
        }
        eprintln!(
            "{}: worst relative gradient error {:.2e} ({})",
            case.name, worst.0, worst.1
        );
    }
}

#[test]
fn fused_adam_takes_burns_steps() {
    let case = &cases()[2];
    let (policy, obs) = setup(case, 9, 3);
    let dev = train_device();
    let mut net = policy.burn_net(&dev);
    let mut optim = AdamConfig::new().with_epsilon(1e-5).init();
    let mut flat = policy.params().to_vec();
    let mut adam = rl::adam::Adam::new(flat.len(), 1e-5);
    let tree = rl::nets::TreeTensors::new(&policy.spec().graph, &dev);
    let mut rows = Vec::new();
    policy.features().network_input(&obs, 9, &mut rows);
    let width = rows.len() / (9 * policy.spec().graph.n_nodes);
    for step in 0..4 {
        let x = Tensor::<2>::from_data(
            burn::tensor::TensorData::new(rows.clone(), [rows.len() / width, width]),
            &dev,
        );
        let (mean, log_std, value) = net.forward(x, Some(&tree), 9);
        let loss = mean.square().sum() + value.mul_scalar(0.3).sum() + log_std.sum();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        let g = net.grads_to_flat(&grads);
        let lr = 3e-4 * (1.0 + step as f64);
        net = optim.step(lr, net, grads);
        adam.step(&mut flat, &g, lr);
        let burn_params = net.to_flat();
        let e = rel_err(&flat, &burn_params);
        assert!(e < 1e-6, "step {step}: relative parameter error {e:.2e}");
    }
    assert_eq!(net.num_params(), flat.len());
}
