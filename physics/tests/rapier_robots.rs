//! The rapier backend on the project's robot files: every starting robot and seed design runs
//! under random bang-bang control without an error, bad designs give an error value instead of
//! a panic, the state follows MuJoCo's conventions, and runs are bit-identical across threads.

#![cfg(feature = "rapier")]

use std::path::PathBuf;
use std::sync::Arc;

use physics::bench::{random_controls, tree_xml};
use physics::{Backend, SimError, SimOptions, build};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn robot_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in [
        "assets/robots",
        "assets/seeds/hopper",
        "assets/seeds/ant",
        "assets/seeds/swimmer",
        "assets/seeds/gap",
    ] {
        let Ok(rd) = std::fs::read_dir(repo().join(dir)) else {
            panic!("missing {dir}");
        };
        for e in rd.flatten() {
            if e.path().extension().is_some_and(|x| x == "xml") {
                files.push(e.path());
            }
        }
    }
    files.sort();
    files
}

fn load(path: &PathBuf) -> Arc<mjcf::Model> {
    match mjcf::parse_file(path) {
        Ok(m) => Arc::new(m),
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// Every starting robot and seed design survives 1 s of saturated random control (each
/// control ±1 held for 4 steps) with no instability.
#[test]
fn every_project_robot_runs_under_bang_bang_control() {
    let files = robot_files();
    assert!(
        files.len() >= 10,
        "expected the asset robots, found {}",
        files.len()
    );
    for path in files {
        let model = load(&path);
        let mut sim = match build(Backend::Rapier, model.clone(), &SimOptions::default()) {
            Ok(s) => s,
            Err(e) => panic!("{}: {e}", path.display()),
        };
        let steps = (1.0 / model.option.timestep).round() as usize;
        let ctrl = random_controls(&model, steps / 4 + 1, 7);
        for k in 0..steps {
            let u: Vec<f64> = ctrl[k / 4].iter().map(|c| c.signum()).collect();
            if let Err(e) = sim.step(&u) {
                panic!("{} at step {k}: {e}", path.display());
            }
        }
        assert!(sim.qpos().iter().chain(sim.qvel()).all(|x| x.is_finite()));
    }
}

/// A design that cannot be simulated is an error value, with the element named.
#[test]
fn bad_designs_are_errors_not_panics() {
    // A jointed body with no mass and no inertia.
    let massless = r#"<mujoco><worldbody><body pos="0 0 1"><joint type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/></body></worldbody></mujoco>"#;
    // Either the parser or the backend must reject it, with a message, not a panic.
    match mjcf::parse_str(massless, ".", "massless") {
        Err(e) => assert!(!e.to_string().is_empty()),
        Ok(m) => match build(Backend::Rapier, Arc::new(m), &SimOptions::default()) {
            Err(SimError::InvalidModel(msg)) => assert!(msg.contains("mass"), "{msg}"),
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("a massless jointed body must be rejected"),
        },
    }
    // An absurd gear makes the state run away: reported, and the simulation stays usable after
    // a reset.
    let wild = tree_xml(4).replace("gear=\"20\"", "gear=\"1e9\"");
    let m = Arc::new(mjcf::parse_str(&wild, ".", "wild").unwrap());
    let mut sim = build(Backend::Rapier, m.clone(), &SimOptions::default()).unwrap();
    let u = vec![1.0; m.nu];
    let mut err = None;
    for _ in 0..200 {
        if let Err(e) = sim.step(&u) {
            err = Some(e);
            break;
        }
    }
    match err {
        Some(SimError::Runaway { .. }) | Some(SimError::NonFinite { .. }) => {}
        other => panic!("expected an instability error, got {other:?}"),
    }
    assert!(
        sim.step(&u).is_err(),
        "a broken simulation must keep failing until reset"
    );
    sim.reset();
    sim.step(&vec![0.0; m.nu]).unwrap();
}

/// Free-joint state is position + unit quaternion [w, x, y, z], linear velocity in the world
/// frame and angular velocity in the body frame; set_state round-trips it.
#[test]
fn free_joint_state_uses_mujoco_conventions() {
    let m = load(&repo().join("assets/seeds/ant/gym_ant.xml"));
    let mut sim = build(Backend::Rapier, m.clone(), &SimOptions::default()).unwrap();
    let mut q = m.qpos0.clone();
    let (w, x, y, z) = (0.9f64, 0.1, -0.3, 0.2);
    let n = (w * w + x * x + y * y + z * z).sqrt();
    q[3..7].copy_from_slice(&[w / n, x / n, y / n, z / n]);
    q[2] = 1.0;
    let mut v = vec![0.0; m.nv];
    v[0..6].copy_from_slice(&[0.3, -0.2, 0.1, 0.0, 0.0, 2.0]);
    sim.set_state(&q, &v).unwrap();
    assert_eq!(sim.qpos(), q.as_slice());
    // xquat of the torso is the free joint's quaternion; body-frame ω about its own z.
    let xq = sim.xquat()[1];
    for k in 0..4 {
        assert!(
            (xq[k] - q[3 + k]).abs() < 1e-6,
            "xquat {xq:?} vs {:?}",
            &q[3..7]
        );
    }
    sim.step(&vec![0.0; m.nu]).unwrap();
    let v1 = sim.qvel();
    assert!(
        (v1[5] - 2.0).abs() < 0.05,
        "body-frame ωz {} (was 2)",
        v1[5]
    );
    let qn: f64 = sim.qpos()[3..7].iter().map(|c| c * c).sum();
    assert!((qn - 1.0).abs() < 1e-6);
}

fn trajectory() -> Vec<u64> {
    let m = Arc::new(mjcf::parse_str(&tree_xml(9), ".", "tree9").unwrap());
    let mut sim = build(Backend::Rapier, m.clone(), &SimOptions::default()).unwrap();
    let ctrl = random_controls(&m, 50, 11);
    for row in &ctrl {
        for _ in 0..4 {
            sim.step(row).unwrap();
        }
    }
    sim.qpos()
        .iter()
        .chain(sim.qvel())
        .map(|x| x.to_bits())
        .collect()
}

/// The same inputs give bit-identical trajectories, also in two threads at once.
#[test]
fn runs_are_bit_identical_across_threads() {
    let a = trajectory();
    let h1 = std::thread::spawn(trajectory);
    let h2 = std::thread::spawn(trajectory);
    assert_eq!(a, h1.join().unwrap());
    assert_eq!(a, h2.join().unwrap());
}
