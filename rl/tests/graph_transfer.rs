//! A graph policy trained on one tree drives trees of other sizes (2, 5 and 15 bodies) with
//! finite actions of the right size, and an MLP refuses to.

mod common;

use rl::{Flow, PolicyKind, evaluate_robot, train_new};

#[test]
fn graph_policy_runs_on_trees_of_2_5_and_15_bodies() {
    let base = common::planar_tree(4, 1);
    let cfg = common::tiny_config();
    let (policy, report) = train_new(&base, PolicyKind::Graph, &cfg, 256, 3, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains on the 4-body tree");
    assert_eq!(report.steps, 256);
    for (n, legs) in [(2, 1), (5, 2), (15, 2)] {
        let robot = common::planar_tree(n, legs);
        let mut tasks = robot.tasks(1).expect("task builds");
        let spec = tasks[0].spec().clone();
        assert_eq!(spec.graph.n_nodes, n);
        let bound = policy
            .rebind(&spec)
            .expect("graph policy re-binds to any tree");
        let inference = bound.inference();
        // Run 30 steps by hand, checking every action vector.
        tasks[0].reset(11).expect("reset");
        for _ in 0..30 {
            let actions = inference
                .act_mean(&[tasks[0].observation()])
                .expect("forward");
            assert_eq!(
                actions.len(),
                n - 1,
                "one action per motor on the {n}-body tree"
            );
            assert!(actions.iter().all(|a| a.is_finite()), "{actions:?}");
            let t = tasks[0].step(&actions).expect("step");
            if t.terminated || t.truncated {
                tasks[0].reset(12).expect("reset");
            }
        }
        // And the evaluation entry point.
        let stats = evaluate_robot(&policy, &robot, 2, 2, 5).expect("evaluates");
        assert_eq!(stats.episodes, 2);
        assert!(stats.return_mean.is_finite() && stats.distance_mean.is_finite());
    }
}

#[test]
fn mlp_policy_refuses_another_tree() {
    let base = common::planar_tree(4, 1);
    let cfg = common::tiny_config();
    let (policy, _) = train_new(&base, PolicyKind::Mlp, &cfg, 128, 3, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains");
    let other = common::planar_tree(5, 2);
    let spec = other.tasks(1).expect("task")[0].spec().clone();
    let err = policy.rebind(&spec).expect_err("an MLP cannot re-bind");
    assert!(err.to_string().contains("MLP"), "{err}");
    let err = evaluate_robot(&policy, &other, 1, 1, 0).expect_err("nor evaluate there");
    assert!(err.to_string().contains("MLP"), "{err}");
}

/// `gnn_root_input` widens each trunk's encoder by one node's features, `gnn_shared_trunk`
/// drops the critic's trunk; every combination trains and re-binds to another tree.
#[test]
fn graph_options_reshape_the_network_and_still_transfer() {
    let base = common::planar_tree(4, 1);
    let other = common::planar_tree(6, 2);
    let mut tasks = other.tasks(1).expect("task builds");
    let other_spec = tasks[0].spec().clone();
    let node_dim = other_spec.graph.node_dim;
    let tiny = common::tiny_config();
    let d = tiny.hidden_size;
    let mut params = std::collections::HashMap::new();
    for root_input in [false, true] {
        for shared in [false, true] {
            let cfg = rl::PpoConfig {
                gnn_root_input: root_input,
                gnn_shared_trunk: shared,
                ..tiny.clone()
            };
            let (policy, _) = train_new(&base, PolicyKind::Graph, &cfg, 128, 3, &mut |_, _| {
                Ok(Flow::Continue)
            })
            .expect("trains");
            params.insert((root_input, shared), policy.num_params());
            let inference = policy.rebind(&other_spec).expect("re-binds").inference();
            tasks[0].reset(1).expect("reset");
            let actions = inference
                .act_mean(&[tasks[0].observation()])
                .expect("forward");
            assert_eq!(actions.len(), 5);
            assert!(actions.iter().all(|a| a.is_finite()), "{actions:?}");
        }
    }
    // Encoder weight: node_dim·D more per trunk with the root's features.
    assert_eq!(
        params[&(true, false)] - params[&(false, false)],
        2 * node_dim * d
    );
    assert_eq!(params[&(true, true)] - params[&(false, true)], node_dim * d);
    // One trunk (encoder plus rounds) less when shared.
    let trunk = node_dim * d + d + tiny.gnn_rounds * (3 * d * d + d);
    assert_eq!(params[&(false, false)] - params[&(false, true)], trunk);
}
