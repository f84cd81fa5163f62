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
    for kind in [PolicyKind::Graph, PolicyKind::Mlp] {
        let (policy, _) =
            train_new(&robot, kind, &cfg, 256, 9, &mut |_, _| Ok(Flow::Continue)).expect("trains");
        let dir = tempdir(kind.name());
        Checkpoint::new(policy.clone(), "abc123", 9)
            .save(&dir)
            .expect("saves");
        let loaded = Checkpoint::load(&dir).expect("loads");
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
            "{kind}: loaded policy acts bit-identically"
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
    let a = tempdir("arch-a");
    let b = tempdir("arch-b");
    Checkpoint::new(p_small, "", 1).save(&a).expect("saves");
    Checkpoint::new(p_big, "", 1).save(&b).expect("saves");
    std::fs::copy(b.join("weights.bpk"), a.join("weights.bpk")).expect("copy");
    let err = Checkpoint::load(&a)
        .expect_err("mismatched weights")
        .to_string();
    assert!(err.contains("do not match"), "{err}");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}
