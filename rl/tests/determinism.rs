//! Same seed (and thread count) → the same training curve and the same weights; another seed
//! → a different curve.

mod common;

use rl::{Flow, PolicyKind, TrainReport, train_new};

fn run(kind: PolicyKind, seed: u64) -> (TrainReport, Vec<f32>) {
    let robot = common::planar_tree(4, 1);
    let cfg = common::tiny_config();
    let (policy, report) = train_new(&robot, kind, &cfg, 512, seed, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains");
    let mut tasks = robot.tasks(1).expect("task");
    tasks[0].reset(1).expect("reset");
    let actions = policy
        .inference()
        .act_mean(&[tasks[0].observation()])
        .expect("act");
    (report, actions)
}

/// The parts of a report that must repeat exactly (timings do not).
fn curve(r: &TrainReport) -> Vec<[f64; 7]> {
    r.history
        .iter()
        .map(|s| {
            [
                s.steps as f64,
                s.episode_return,
                s.episode_length,
                s.update.policy_loss,
                s.update.value_loss,
                s.update.entropy,
                s.update.approx_kl,
            ]
        })
        .collect()
}

fn bits(c: &[[f64; 7]]) -> Vec<[u64; 7]> {
    c.iter().map(|row| row.map(f64::to_bits)).collect()
}

#[test]
fn same_seed_same_curve_different_seed_different_curve() {
    for kind in [PolicyKind::Mlp, PolicyKind::Graph] {
        let (a, wa) = run(kind, 7);
        let (b, wb) = run(kind, 7);
        let (c, wc) = run(kind, 8);
        assert_eq!(a.history.len(), 4);
        assert_eq!(bits(&curve(&a)), bits(&curve(&b)), "{kind}: curves differ");
        assert_eq!(wa, wb, "{kind}: final policies differ");
        assert_ne!(
            bits(&curve(&a)),
            bits(&curve(&c)),
            "{kind}: seed has no effect"
        );
        assert_ne!(wa, wc);
    }
}

#[test]
fn curve_does_not_depend_on_the_thread_count() {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    // Both policies: the graph rollout forward runs on two halves of the environments, and
    // every update sums its gradient shards in a fixed order, whatever the pool's size.
    for kind in [PolicyKind::Mlp, PolicyKind::Graph] {
        let (a, wa) = one.install(|| run(kind, 3));
        let (b, wb) = two.install(|| run(kind, 3));
        assert_eq!(bits(&curve(&a)), bits(&curve(&b)), "{kind}: curves differ");
        assert_eq!(wa, wb, "{kind}: final policies differ");
    }
}
