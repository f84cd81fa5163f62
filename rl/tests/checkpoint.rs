//! Checkpoint round trip: the loaded policy acts exactly like the saved one, keeps its
//! statistics and step count; a graph checkpoint binds to another robot, an MLP checkpoint
//! refuses with a clear error; corrupt checkpoints are errors, not panics.

mod common;

use rl::{Checkpoint, Flow, PolicyKind, train_new};

fn actions_on(policy: &rl::Policy, robot: &rl::RobotSetup, seed: u64) -> Vec<f32> {
    let mut tasks = robot.tasks(1).expect("task");
    tasks[0].reset(seed).expect("reset");
    let inference = policy.inference();
    let mut all = Vec::new();
    for _ in 0..20 {
        let a = inference.act_mean(&[tasks[0].observation()]).expect("act");
        all.extend_from_slice(&a);
        let t = tasks[0].step(&a).expect("step");
        if t.terminated || t.truncated {
            break;
        }
    }
    all
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rl-ckpt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn round_trip_preserves_behaviour_and_metadata() {
    let robot = common::planar_tree(4, 1);
    let cfg = common::tiny_config();
    // The graph options flipped from their defaults must survive the round trip too.
    let flipped = rl::PpoConfig {
        gnn_root_input: !cfg.gnn_root_input,
        gnn_shared_trunk: !cfg.gnn_shared_trunk,
        ..cfg.clone()
    };
    for (name, kind, cfg) in [
        ("graph", PolicyKind::Graph, &cfg),
        ("mlp", PolicyKind::Mlp, &cfg),
        ("graph-flipped", PolicyKind::Graph, &flipped),
    ] {
        let (policy, _) =
            train_new(&robot, kind, cfg, 256, 9, &mut |_, _| Ok(Flow::Continue)).expect("trains");
        let dir = tempdir(name);
        Checkpoint::new(policy.clone(), "abc123", 9)
            .save(&dir)
            .expect("saves");
        let loaded = Checkpoint::load(&dir).expect("loads");
        assert_eq!(&loaded.meta.config, cfg);
        assert_eq!(loaded.meta.policy, kind);
        assert_eq!(loaded.meta.robot_hash, "abc123");
        assert_eq!(loaded.meta.steps_trained, 256);
        assert_eq!(loaded.policy.steps_trained(), 256);
        assert_eq!(loaded.policy.obs_normalizer(), policy.obs_normalizer());
        assert_eq!(loaded.policy.return_stats(), policy.return_stats());
        assert_eq!(loaded.policy.spec(), policy.spec());
        assert_eq!(
            actions_on(&loaded.policy, &robot, 4),
            actions_on(&policy, &robot, 4),
            "{name}: loaded policy acts bit-identically"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn graph_checkpoint_binds_to_other_robots_and_mlp_refuses() {
    let robot = common::planar_tree(4, 1);
    let other = common::planar_tree(6, 2);
    let other_spec = other.tasks(1).expect("task")[0].spec().clone();
    let cfg = common::tiny_config();
    for kind in [PolicyKind::Graph, PolicyKind::Mlp] {
        let (policy, _) =
            train_new(&robot, kind, &cfg, 128, 1, &mut |_, _| Ok(Flow::Continue)).expect("trains");
        let dir = tempdir(&format!("bind-{kind}"));
        Checkpoint::new(policy, "robot-a", 1)
            .save(&dir)
            .expect("saves");
        let ckpt = Checkpoint::load(&dir).expect("loads");
        let res = ckpt.policy_for(&other_spec, "robot-b");
        match kind {
            PolicyKind::Graph => {
                let p = res.expect("graph binds");
                assert_eq!(p.spec().graph.n_nodes, 6);
                assert_eq!(actions_on(&p, &other, 2).len() % 5, 0);
            }
            PolicyKind::Mlp => {
                let err = res.expect_err("MLP refuses").to_string();
                assert!(err.contains("MLP") && err.contains("robot-a"), "{err}");
                // Same robot is fine.
                let spec = ckpt.meta.spec.clone();
                ckpt.policy_for(&spec, "robot-a").expect("same robot");
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn corrupt_checkpoints_are_clear_errors() {
    let dir = tempdir("corrupt");
    let missing = Checkpoint::load(&dir).expect_err("no directory");
    assert!(missing.to_string().contains("meta.json"), "{missing}");

    let robot = common::planar_tree(3, 1);
    let (policy, _) = train_new(
        &robot,
        PolicyKind::Graph,
        &common::tiny_config(),
        128,
        1,
        &mut |_, _| Ok(Flow::Continue),
    )
    .expect("trains");
    Checkpoint::new(policy, "", 1).save(&dir).expect("saves");
    std::fs::write(dir.join("weights.bpk"), b"not burnpack").expect("write");
    let err = Checkpoint::load(&dir).expect_err("bad weights").to_string();
    assert!(err.contains("weights"), "{err}");
    std::fs::write(dir.join("meta.json"), b"{ \"format\": 3 }").expect("write");
    let err = Checkpoint::load(&dir).expect_err("bad meta").to_string();
    assert!(err.contains("meta.json"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn weights_of_another_architecture_are_refused() {
    let robot = common::planar_tree(3, 1);
    let small = common::tiny_config();
    let big = rl::PpoConfig {
        hidden_size: 48,
        ..small.clone()
    };
    let (p_small, _) = train_new(&robot, PolicyKind::Graph, &small, 128, 1, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains");
    let (p_big, _) = train_new(&robot, PolicyKind::Graph, &big, 128, 1, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains");
    // Same sizes, but one trunk shared by actor and critic: the weights lack the critic's.
    let shared = rl::PpoConfig {
        gnn_shared_trunk: !small.gnn_shared_trunk,
        ..small.clone()
    };
    let (p_shared, _) = train_new(&robot, PolicyKind::Graph, &shared, 128, 1, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("trains");
    let a = tempdir("arch-a");
    let b = tempdir("arch-b");
    let c = tempdir("arch-c");
    Checkpoint::new(p_small, "", 1).save(&a).expect("saves");
    Checkpoint::new(p_big, "", 1).save(&b).expect("saves");
    Checkpoint::new(p_shared, "", 1).save(&c).expect("saves");
    for other in [&b, &c] {
        std::fs::copy(other.join("weights.bpk"), a.join("weights.bpk")).expect("copy");
        let err = Checkpoint::load(&a)
            .expect_err("mismatched weights")
            .to_string();
        assert!(err.contains("do not match"), "{}: {err}", other.display());
    }
    for dir in [a, b, c] {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A graph checkpoint written by rl before `gnn_root_input` and `gnn_shared_trunk` existed
/// (`tests/data/graph_v1_hidden8`: rl at commit cc6a4bb, the hopper start robot, hidden 8,
/// one round, 256 steps; `graph_v1_hidden8_outputs.json` holds one normalised observation and
/// what that policy output for it) loads with both options off and acts as it did then.
#[test]
fn graph_checkpoint_from_before_the_graph_options_acts_as_it_did() {
    let data = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let ckpt = Checkpoint::load(data.join("graph_v1_hidden8")).expect("old checkpoint loads");
    assert!(
        !ckpt.meta.config.gnn_root_input,
        "absent field = the old behaviour"
    );
    assert!(!ckpt.meta.config.gnn_shared_trunk);
    let text = std::fs::read_to_string(data.join("graph_v1_hidden8_outputs.json")).expect("read");
    let want: serde_json::Value = serde_json::from_str(&text).expect("json");
    let floats = |key: &str| -> Vec<f32> {
        want[key]
            .as_array()
            .expect("array")
            .iter()
            .map(|v| v.as_f64().expect("number") as f32)
            .collect()
    };
    let out = ckpt
        .policy
        .inference()
        .forward(&floats("features"), 1)
        .expect("forward");
    assert_eq!(out.log_std, floats("log_std"));
    // Then: tanh as 2·σ(2x) − 1 and matmul + bias; now: the fused tanh (error < 2e-7) and
    // burn's linear, so equal up to float rounding.
    for (key, got) in [("mean", &out.mean), ("value", &out.value)] {
        let old = floats(key);
        assert_eq!(got.len(), old.len(), "{key}");
        for (g, o) in got.iter().zip(&old) {
            assert!((g - o).abs() <= 1e-5 * (1.0 + o.abs()), "{key}: {g} vs {o}");
        }
    }
}
