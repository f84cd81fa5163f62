//! `morphogen rollout`: writes a trajectory that follows docs/trajectory.md, is reproducible
//! from its seed, drives the robot with a saved policy, and rejects a robot the task cannot run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use physics::Backend;
use tasks::{TaskKind, Trajectory};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("rollout", name)
}

fn rollout(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .arg("rollout")
        .args(args)
        .output()
        .expect("run morphogen")
}

fn read(path: &Path) -> Trajectory {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn random_rollout_follows_the_schema_and_repeats_with_its_seed() {
    let dir = scratch("random");
    let (a, b, c) = (dir.join("a.json"), dir.join("b.json"), dir.join("c.json"));
    for (out, seed) in [(&a, "4"), (&b, "4"), (&c, "5")] {
        let o = rollout(&[
            "--task",
            "hopper",
            "--random",
            "--steps",
            "200",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same seed, different file"
    );
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());

    let t = read(&a);
    assert_eq!((t.format.as_str(), t.version), ("morphogen-trajectory", 1));
    assert_eq!(
        (t.task, t.backend, t.controller.as_str()),
        (TaskKind::Hopper.into(), Backend::Articulated, "random")
    );
    assert_eq!(t.robot, "assets/robots/hopper.xml");
    assert_eq!(t.bodies.len(), 2);
    assert_eq!(t.bodies[1].parent, Some(0));
    assert!(
        t.geoms
            .iter()
            .any(|g| g.body.is_none() && g.kind == "plane")
    );
    assert!(
        t.geoms
            .iter()
            .filter(|g| g.body.is_some())
            .all(|g| g.kind == "capsule")
    );
    assert!((t.control_dt - 0.008).abs() < 1e-12 && t.frame_skip == 4);
    let steps: usize = t.episodes.iter().map(|e| e.length).sum();
    assert_eq!(steps, 200);
    for e in &t.episodes {
        assert_eq!(e.frames.len(), e.length + 1);
        assert!(e.frames[0].action.is_none() && e.frames[0].reward.is_none());
        let ret: f64 = e.frames.iter().filter_map(|f| f.reward).sum();
        assert!((ret - e.episode_return).abs() < 1e-9);
        for (k, f) in e.frames.iter().enumerate() {
            assert_eq!(f.step, k);
            assert_eq!(f.body_pos.len(), 2);
            assert_eq!(f.body_quat.len(), 2);
            assert_eq!(f.root_pos, f.body_pos[0]);
            assert_eq!(f.qpos.len(), 4);
            if let Some(a) = &f.action {
                assert!(a.len() == 1 && a[0].abs() <= 1.0);
            }
        }
        let last = e.frames.last().unwrap();
        assert_eq!(last.info.map(|i| i.distance), Some(e.distance));
    }
    // All but the last episode ended by termination or the horizon.
    for e in &t.episodes[..t.episodes.len() - 1] {
        assert!(e.terminated || e.truncated);
    }
}

#[test]
fn zero_rollout_of_a_seed_on_the_gap_task_shows_the_terrain() {
    let dir = scratch("gap");
    let out = dir.join("gap.json");
    let xml = repo("assets/seeds/gap/walker2d_gap.xml");
    let o = rollout(&[
        xml.to_str().unwrap(),
        "--task",
        "gap",
        "--zero",
        "--steps",
        "30",
        "--backend",
        "rapier",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = read(&out);
    assert_eq!(t.backend, Backend::Rapier);
    assert_eq!(t.geoms.iter().filter(|g| g.body.is_none()).count(), 60);
    assert_eq!(t.bodies.len(), 7);
    let f = &t.episodes[0].frames[1];
    assert_eq!(f.action.as_deref(), Some(&[0.0f32; 6][..]));
}

#[test]
fn policy_rollout_acts_with_the_checkpoint_mean_action() {
    let dir = scratch("policy");
    let xml = repo("assets/seeds/hopper/gym_hopper.xml");
    let model = mjcf::parse_file(&xml).unwrap();
    let hash = mjcf::canonical_hash(&model);
    let model = Arc::new(model);
    let mut task = tasks::make(
        TaskKind::Hopper,
        model,
        Backend::Articulated,
        &tasks::TaskOptions::default(),
    )
    .unwrap();
    let policy = rl::Policy::new(
        rl::PolicyKind::Graph,
        task.spec(),
        &rl::PpoConfig::default(),
        3,
    )
    .unwrap();
    let ckpt = dir.join("ckpt");
    rl::Checkpoint::new(policy.clone(), hash, 3)
        .save(&ckpt)
        .unwrap();

    let out = dir.join("p.json");
    let o = rollout(&[
        xml.to_str().unwrap(),
        "--task",
        "hopper",
        "--policy",
        ckpt.to_str().unwrap(),
        "--steps",
        "5",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = read(&out);
    assert_eq!(t.controller, "policy");
    task.reset(t.episodes[0].seed).unwrap();
    let expected = policy.inference().act_mean(&[task.observation()]).unwrap();
    assert_eq!(
        t.episodes[0].frames[1].action.as_deref(),
        Some(&expected[..])
    );
}

#[test]
fn zero_rollout_accepts_passive_joints_on_both_backends() {
    // the gymnasium hopper with its foot motor removed: the foot joint is passive (nu 2 < 3)
    let dir = scratch("passive");
    let xml = std::fs::read_to_string(repo("tests/data/mjcf/gymnasium/hopper.xml")).unwrap();
    let motor = xml.find(
        "<motor ctrllimited=\"true\" ctrlrange=\"-1.0 1.0\" gear=\"200.0\" joint=\"foot_joint\"",
    );
    let start = motor.expect("the foot motor of gymnasium/hopper.xml");
    let end = start + xml[start..].find("/>").unwrap() + 2;
    let file = dir.join("passive_foot.xml");
    std::fs::write(&file, format!("{}{}", &xml[..start], &xml[end..])).unwrap();
    for backend in ["articulated", "rapier"] {
        let out = dir.join(format!("{backend}.json"));
        let o = rollout(&[
            file.to_str().unwrap(),
            "--task",
            "hopper",
            "--zero",
            "--steps",
            "40",
            "--backend",
            backend,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let t = read(&out);
        let f = &t.episodes[0].frames[1];
        assert_eq!(f.action.as_deref(), Some(&[0.0f32; 2][..]), "{backend}");
    }
    // a model whose root no task has (the cart-pole's slider) is refused with the reason
    let o = rollout(&[
        repo("tests/data/mjcf/gymnasium/inverted_pendulum.xml")
            .to_str()
            .unwrap(),
        "--task",
        "hopper",
        "--zero",
        "--out",
        dir.join("x.json").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the hopper task cannot run this robot") && err.contains("planar x–z root"),
        "{err}"
    );
}

#[test]
fn a_robot_the_task_cannot_run_is_a_clear_error() {
    let out = scratch("bad").join("x.json");
    let o = rollout(&[
        repo("assets/robots/hopper.xml").to_str().unwrap(),
        "--task",
        "ant",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("the ant task cannot run this robot") && err.contains("free-jointed root"),
        "{err}"
    );
    assert!(!out.exists());
    let o = rollout(&[
        "--task",
        "hopper",
        "--zero",
        "--random",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
}
