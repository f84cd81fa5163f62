//! Criterion benches of the PPO building blocks on a synthetic 4-body-hopper layout
//! (node_dim 49, 3 actions): one rollout forward over 8 environments and one full update
//! (10 epochs × 8 minibatches of 256) for the MLP and the graph policy.
//!
//! `cargo bench -p morphogen-rl --bench ppo`

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rl::buffer::RolloutBuffer;
use rl::ppo::PpoUpdater;
use rl::{Policy, PolicyKind, PpoConfig};
use tasks::{EnvSpec, GraphSpec, TaskKind};

fn chain_spec(n: usize) -> EnvSpec {
    EnvSpec {
        task: TaskKind::Hopper.into(),
        graph: GraphSpec {
            n_nodes: n,
            node_dim: 49,
            parent: (0..n).map(|i| i.checked_sub(1)).collect(),
            depth: (0..n).collect(),
            max_actuators_per_node: 1,
            actuator_slot: (1..n).map(|i| (i, 0)).collect(),
        },
        flat_dim: 5 + 2 * (n - 1),
        action_dim: n - 1,
        horizon: 1000,
        control_dt: 0.008,
    }
}

fn synthetic(v: usize, m: usize, scale: f32) -> Vec<f32> {
    (0..v)
        .map(|i| ((i * 7919) % m) as f32 * scale - 0.5)
        .collect()
}

fn bench(c: &mut Criterion) {
    let spec = chain_spec(4);
    let cfg = PpoConfig::default();
    for kind in [PolicyKind::Mlp, PolicyKind::Graph] {
        let policy = Policy::new(kind, &spec, &cfg, 0).expect("policy");
        let inference = policy.inference();
        let feat = inference.feature_len();
        let x = synthetic(cfg.num_envs * feat, 13, 0.08);
        c.bench_function(&format!("forward_8_envs/{kind}"), |b| {
            b.iter(|| inference.forward(&x, cfg.num_envs).expect("forward"))
        });

        let n = cfg.batch_size();
        let nu = spec.action_dim;
        let mut buffer = RolloutBuffer::new(cfg.num_envs, cfg.num_steps, feat, nu);
        buffer.obs = synthetic(n * feat, 13, 0.08);
        buffer.actions = synthetic(n * nu, 7, 0.15);
        buffer.logp = vec![-1.0; n];
        buffer.values = vec![0.0; n];
        buffer.rewards = vec![0.0; n];
        buffer.dones = vec![false; n];
        buffer.advantages = synthetic(n, 5, 0.2);
        buffer.returns = synthetic(n, 5, 0.3);
        let mut group = c.benchmark_group(format!("update_2048/{kind}"));
        group.sample_size(10);
        group.bench_function("10x8x256", |b| {
            b.iter(|| {
                let mut p = policy.clone();
                let mut up = PpoUpdater::new(&cfg);
                let mut rng = ChaCha8Rng::seed_from_u64(0);
                up.update(&mut p, &buffer, &cfg, 3e-4, &mut rng)
                    .expect("update")
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
