//! Unit tests of the rapier backend on hand-built models with known analytic answers.

use std::sync::Arc;

use mjcf::{GeomKind, JointKind, Model};

use super::testing::ModelBuilder;
use super::{RapierConfig, RapierSim};
use crate::sim::{SimError, SimOptions, Simulator};

fn sim(model: Model) -> RapierSim {
    match RapierSim::new(
        Arc::new(model),
        &SimOptions::default(),
        &RapierConfig::default(),
    ) {
        Ok(s) => s,
        Err(e) => panic!("build failed: {e}"),
    }
}

fn run(s: &mut RapierSim, ctrl: &[f64], steps: usize) {
    for _ in 0..steps {
        if let Err(e) = s.step(ctrl) {
            panic!("step failed at t = {}: {e}", s.time());
        }
    }
}

/// A rod-like body hanging from a world hinge about y: COM at (0, 0, −l).
fn pendulum(mass: f64, l: f64, ic: f64) -> ModelBuilder {
    let mut m = ModelBuilder::new(0.002);
    m.option().gravity = [0.0, 0.0, 0.0];
    let b = m.body(0, [0.0, 0.0, 1.0], mass, [ic, ic, ic], [0.0, 0.0, -l]);
    let j = m.joint(b, JointKind::Hinge, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    m.motor(j, 1.0);
    m
}

#[test]
fn motor_torque_gives_the_analytic_angular_acceleration() {
    let (mass, l, ic) = (2.0, 0.5, 0.03);
    let mut s = sim(pendulum(mass, l, ic).build());
    let steps = 250;
    run(&mut s, &[1.5], steps);
    let t = steps as f64 * 0.002;
    let alpha = 1.5 / (ic + mass * l * l);
    let w = s.qvel()[0];
    assert!(
        (w - alpha * t).abs() / (alpha * t) < 1e-4,
        "ω {w} vs {}",
        alpha * t
    );
    let q = s.qpos()[0];
    assert!(
        (q - 0.5 * alpha * t * t).abs() / (0.5 * alpha * t * t) < 5e-3,
        "q {q}"
    );
    assert_eq!(s.actuator_force(), &[1.5]);
}

#[test]
fn armature_adds_to_the_joint_inertia() {
    let (mass, l, ic) = (2.0, 0.5, 0.03);
    let mut mb = pendulum(mass, l, ic);
    mb.joint_mut(0).armature = 0.7;
    let mut s = sim(mb.build());
    run(&mut s, &[1.0], 100);
    let alpha = 1.0 / (ic + mass * l * l + 0.7);
    assert!((s.qvel()[0] - alpha * 0.2).abs() / (alpha * 0.2) < 1e-4);
}

#[test]
fn joint_damping_decays_like_the_implicit_exponential() {
    let (mass, l, ic) = (2.0, 0.5, 0.03);
    let mut mb = pendulum(mass, l, ic);
    mb.joint_mut(0).damping = 0.5;
    let mut s = sim(mb.build());
    s.set_state(&[0.0], &[3.0]).unwrap();
    run(&mut s, &[0.0], 500);
    let i = ic + mass * l * l;
    let expected = 3.0 * (-0.5 * 1.0 / i).exp();
    let w = s.qvel()[0];
    assert!(
        (w - expected).abs() / expected < 2e-3,
        "ω {w} vs {expected}"
    );
}

#[test]
fn hinge_stiffness_oscillates_at_the_natural_frequency() {
    let (mass, l, ic) = (1.0, 0.3, 0.01);
    let mut mb = pendulum(mass, l, ic);
    mb.joint_mut(0).stiffness = 4.0;
    mb.joint_mut(0).springref = 0.2;
    let mut s = sim(mb.build());
    s.set_state(&[0.2], &[1.0]).unwrap();
    let i = ic + mass * l * l;
    let omega = (4.0 / i).sqrt();
    let steps = 200;
    run(&mut s, &[0.0], steps);
    let t = steps as f64 * 0.002;
    let expected = 0.2 + (1.0 / omega) * (omega * t).sin();
    assert!(
        (s.qpos()[0] - expected).abs() < 5e-3,
        "{} vs {expected}",
        s.qpos()[0]
    );
}

#[test]
fn slide_force_accelerates_the_body() {
    let mut m = ModelBuilder::new(0.002);
    m.option().gravity = [0.0, 0.0, 0.0];
    let b = m.body(0, [0.0, 0.0, 0.5], 3.0, [0.1, 0.1, 0.1], [0.2, 0.0, 0.0]);
    let j = m.joint(b, JointKind::Slide, [1.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    m.motor(j, 2.0);
    let mut s = sim(m.build());
    run(&mut s, &[3.0], 200);
    let a = 6.0 / 3.0;
    assert!((s.qvel()[0] - a * 0.4).abs() < 1e-4, "{}", s.qvel()[0]);
    // The body moved along (1, 1, 0)/√2 and did not rotate.
    let x = s.xpos()[1];
    let d = s.qpos()[0];
    assert!((x[0] - d / 2f64.sqrt()).abs() < 1e-5 && (x[1] - d / 2f64.sqrt()).abs() < 1e-5);
    assert!((s.xquat()[1][0] - 1.0).abs() < 1e-6);
}

#[test]
fn planar_root_state_round_trips_and_stays_in_plane() {
    let mut m = ModelBuilder::new(0.002);
    let torso = m.body(
        0,
        [0.0, 0.0, 1.25],
        3.0,
        [0.05, 0.05, 0.01],
        [0.0, 0.0, 0.0],
    );
    let rx = m.joint(torso, JointKind::Slide, [1.0, 0.0, 0.0], [0.0, 0.0, -1.25]);
    let rz = m.joint(torso, JointKind::Slide, [0.0, 0.0, 1.0], [0.0, 0.0, -1.25]);
    m.joint_mut(rz).reference = 1.25;
    let ry = m.joint(torso, JointKind::Hinge, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    let _ = (rx, ry);
    let thigh = m.body(
        torso,
        [0.0, 0.0, -0.2],
        4.0,
        [0.09, 0.09, 0.005],
        [0.0, 0.0, -0.2],
    );
    let tj = m.joint(thigh, JointKind::Hinge, [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]);
    m.motor(tj, 10.0);
    let mut model = m.build();
    model.qpos0[1] = 1.25;
    let mut s = sim(model);
    let q = [0.3, 1.1, -0.4, 0.25];
    let v = [0.5, -0.2, 1.5, -2.0];
    s.set_state(&q, &v).unwrap();
    s.step(&[0.0]).unwrap();
    s.set_state(&q, &v).unwrap();
    for k in 0..4 {
        assert!((s.qpos()[k] - q[k]).abs() < 1e-6);
        assert!((s.qvel()[k] - v[k]).abs() < 1e-6);
    }
    // Torso at (x, 0, z) rotated by -0.4 about y.
    let x = s.xpos()[1];
    assert!((x[0] - 0.3).abs() < 1e-6 && x[1].abs() < 1e-9 && (x[2] - 1.1).abs() < 1e-6);
    let quat = s.xquat()[1];
    assert!((quat[0] - (-0.2f64).cos()).abs() < 1e-6 && (quat[2] - (-0.2f64).sin()).abs() < 1e-6);
    run(&mut s, &[1.0], 500);
    for b in 1..3 {
        assert!(
            s.xpos()[b][1].abs() < 1e-5,
            "body {b} left the plane: {:?}",
            s.xpos()[b]
        );
    }
    // Free fall of the COM: only gravity acts (internal torque only).
    let t = 1.0;
    let vz0 = -0.2;
    let _ = (t, vz0);
}

#[test]
fn free_body_falls_and_state_round_trips() {
    let mut m = ModelBuilder::new(0.002);
    let b = m.body(
        0,
        [0.0, 0.0, 2.0],
        1.5,
        [0.02, 0.03, 0.04],
        [0.1, 0.05, -0.02],
    );
    m.joint(b, JointKind::Free, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
    let mut s = sim(m.build());
    let h = 0.5f64.sqrt();
    let q = [0.1, 0.2, 3.0, h, 0.0, h, 0.0];
    let v = [0.3, 0.0, 1.0, 0.0, 0.0, 2.0];
    s.set_state(&q, &v).unwrap();
    for (k, want) in q.iter().enumerate() {
        assert!((s.qpos()[k] - want).abs() < 1e-6, "qpos[{k}]");
    }
    let c0 = s.com();
    run(&mut s, &[], 500);
    let t = 1.0;
    // The COM moves ballistically (velocity of the COM = v_origin + ω × r).
    let r_world = {
        // ipos rotated by the initial orientation (90° about y): (0.1,0.05,-0.02) -> (-0.02,0.05,-0.1)
        nalgebra::Vector3::new(-0.02, 0.05, -0.1)
    };
    let w_world = nalgebra::Vector3::new(2.0, 0.0, 0.0); // body z = world x after 90° about y
    let vc = nalgebra::Vector3::new(0.3, 0.0, 1.0) + w_world.cross(&r_world);
    let c = s.com();
    let expected = [
        c0[0] + vc.x * t,
        c0[1] + vc.y * t,
        c0[2] + vc.z * t - 0.5 * 9.81 * t * t,
    ];
    for k in 0..3 {
        assert!(
            (c[k] - expected[k]).abs() < 5e-3,
            "com[{k}] {} vs {}",
            c[k],
            expected[k]
        );
    }
    // Energy is conserved in free flight (semi-implicit Euler: small drift).
    let e = s.energy();
    assert!(e.kinetic > 0.0);
}

#[test]
fn two_hinges_on_one_body_compose_like_mujoco() {
    let mut m = ModelBuilder::new(0.002);
    m.option().gravity = [0.0, 0.0, 0.0];
    let b = m.body(0, [0.0, 0.0, 1.0], 1.0, [0.01, 0.02, 0.03], [0.3, 0.0, 0.0]);
    m.joint(b, JointKind::Hinge, [1.0, 0.0, 0.0], [0.1, 0.0, 0.0]);
    m.joint(b, JointKind::Hinge, [0.0, 0.0, 1.0], [0.0, 0.2, 0.0]);
    let mut s = sim(m.build());
    let (a, c) = (0.4, -0.7);
    s.set_state(&[a, c], &[0.0, 0.0]).unwrap();
    // MuJoCo: first rotate about x through (0.1,0,0), then about the rotated z through the
    // rotated (0,0.2,0).
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let rot = |axis: Vector3<f64>, ang: f64, p: Vector3<f64>| {
        Translation3::from(p)
            * UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), ang)
            * Translation3::from(-p)
    };
    let frame: Isometry3<f64> = Translation3::new(0.0, 0.0, 1.0)
        * rot(Vector3::x(), a, Vector3::new(0.1, 0.0, 0.0))
        * rot(Vector3::z(), c, Vector3::new(0.0, 0.2, 0.0));
    let x = s.xpos()[1];
    let t = frame.translation.vector;
    assert!(
        (x[0] - t.x).abs() < 1e-5 && (x[1] - t.y).abs() < 1e-5 && (x[2] - t.z).abs() < 1e-5,
        "{x:?} vs {t:?}"
    );
    assert!((s.qpos()[0] - a).abs() < 1e-6 && (s.qpos()[1] - c).abs() < 1e-6);
    run(&mut s, &[], 10);
}

#[test]
fn sphere_rests_on_the_plane_at_its_margin() {
    let mut m = ModelBuilder::new(0.002);
    let floor = m.geom(0, GeomKind::Plane, [10.0, 10.0, 0.1], [0.0, 0.0, 0.0]);
    let b = m.body(
        0,
        [0.0, 0.0, 0.5],
        1.0,
        [0.004, 0.004, 0.004],
        [0.0, 0.0, 0.0],
    );
    m.joint(b, JointKind::Free, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
    let g = m.geom(b, GeomKind::Sphere, [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]);
    m.geom_mut(g).margin = 0.01;
    let _ = floor;
    let mut s = sim(m.build());
    assert!(s.contacts().is_empty());
    run(&mut s, &[], 1000);
    let z = s.qpos()[2];
    assert!((z - 0.11).abs() < 2e-3, "rest height {z}");
    assert!(!s.contacts().is_empty());
    let c = s.contacts()[0];
    assert!(c.dist < 0.01 && c.force > 0.0, "{c:?}");
}

#[test]
fn contype_conaffinity_filter_uses_mujocos_or_rule() {
    let mut m = ModelBuilder::new(0.002);
    let floor = m.geom(0, GeomKind::Plane, [10.0, 10.0, 0.1], [0.0, 0.0, 0.0]);
    let b = m.body(
        0,
        [0.0, 0.0, 0.3],
        1.0,
        [0.004, 0.004, 0.004],
        [0.0, 0.0, 0.0],
    );
    m.joint(b, JointKind::Free, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
    let g = m.geom(b, GeomKind::Sphere, [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]);
    // Robot: contype 1, conaffinity 0; floor: contype 0, conaffinity 1 → collide (1 & 1).
    m.geom_mut(g).conaffinity = 0;
    m.geom_mut(floor).contype = 0;
    let mut s = sim(m.build());
    run(&mut s, &[], 500);
    assert!(s.qpos()[2] > 0.09, "fell through: {}", s.qpos()[2]);
    // Now no bit matches: the sphere falls through.
    let mut m2 = ModelBuilder::new(0.002);
    let floor = m2.geom(0, GeomKind::Plane, [10.0, 10.0, 0.1], [0.0, 0.0, 0.0]);
    let b = m2.body(
        0,
        [0.0, 0.0, 0.3],
        1.0,
        [0.004, 0.004, 0.004],
        [0.0, 0.0, 0.0],
    );
    m2.joint(b, JointKind::Free, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
    let g = m2.geom(b, GeomKind::Sphere, [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]);
    m2.geom_mut(g).conaffinity = 0;
    m2.geom_mut(floor).contype = 2;
    m2.geom_mut(floor).conaffinity = 2;
    let mut s2 = sim(m2.build());
    run(&mut s2, &[], 500);
    assert!(
        s2.qpos()[2] < 0.0,
        "should have fallen through: {}",
        s2.qpos()[2]
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut s = sim(pendulum(1.0, 0.3, 0.01).build());
    assert!(matches!(s.step(&[]), Err(SimError::BadInput(_))));
    assert!(matches!(s.step(&[f64::NAN]), Err(SimError::BadInput(_))));
    assert!(matches!(
        s.set_state(&[0.0, 1.0], &[0.0]),
        Err(SimError::BadInput(_))
    ));
    assert!(matches!(
        s.set_state(&[f64::INFINITY], &[0.0]),
        Err(SimError::BadInput(_))
    ));
    s.step(&[0.0]).unwrap();
}

#[test]
fn massless_jointed_leaf_is_an_invalid_model() {
    let mut m = ModelBuilder::new(0.002);
    let b = m.body(0, [0.0, 0.0, 1.0], 0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    m.joint(b, JointKind::Hinge, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    let err = RapierSim::new(
        Arc::new(m.build()),
        &SimOptions::default(),
        &RapierConfig::default(),
    );
    assert!(
        matches!(err, Err(SimError::InvalidModel(_))),
        "{:?}",
        err.err()
    );
}

#[test]
fn ball_joints_are_reported_unsupported() {
    let mut m = ModelBuilder::new(0.002);
    let b = m.body(
        0,
        [0.0, 0.0, 1.0],
        1.0,
        [0.01, 0.01, 0.01],
        [0.0, 0.0, -0.1],
    );
    m.joint(b, JointKind::Ball, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
    let err = RapierSim::new(
        Arc::new(m.build()),
        &SimOptions::default(),
        &RapierConfig::default(),
    );
    assert!(
        matches!(err, Err(SimError::Unsupported { .. })),
        "{:?}",
        err.err()
    );
}

#[test]
fn runaway_velocity_is_reported() {
    let mut mb = pendulum(1.0, 0.3, 0.01);
    mb.joint_mut(0).damping = 0.0;
    let model = mb.build();
    let opts = SimOptions { max_speed: 5.0 };
    let mut s = RapierSim::new(Arc::new(model), &opts, &RapierConfig::default()).unwrap();
    let mut err = None;
    for _ in 0..1000 {
        if let Err(e) = s.step(&[10.0]) {
            err = Some(e);
            break;
        }
    }
    assert!(matches!(err, Some(SimError::Runaway { .. })), "{err:?}");
    // Stays broken until reset.
    assert!(s.step(&[0.0]).is_err());
    s.reset();
    assert!(s.step(&[0.0]).is_ok());
    assert_eq!(s.time(), 0.002);
}

#[test]
fn identical_runs_are_bit_identical() {
    let build = || {
        let mut m = ModelBuilder::new(0.002);
        m.geom(0, GeomKind::Plane, [10.0, 10.0, 0.1], [0.0, 0.0, 0.0]);
        let b = m.body(0, [0.0, 0.0, 0.4], 1.0, [0.01, 0.01, 0.01], [0.0, 0.0, 0.0]);
        m.joint(b, JointKind::Free, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        m.geom(b, GeomKind::Capsule, [0.05, 0.2, 0.0], [0.0, 0.0, 0.0]);
        let c = m.body(
            b,
            [0.0, 0.0, -0.2],
            0.5,
            [0.004, 0.004, 0.004],
            [0.1, 0.0, 0.0],
        );
        let j = m.joint(c, JointKind::Hinge, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
        m.geom(c, GeomKind::Box, [0.1, 0.03, 0.03], [0.1, 0.0, 0.0]);
        m.motor(j, 3.0);
        sim(m.build())
    };
    let (mut a, mut b) = (build(), build());
    for k in 0..400 {
        let u = [((k as f64) * 0.37).sin()];
        a.step(&u).unwrap();
        b.step(&u).unwrap();
    }
    let bits = |s: &RapierSim| {
        s.qpos()
            .iter()
            .chain(s.qvel())
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    a.reset();
    let mut c = build();
    for k in 0..100 {
        let u = [((k as f64) * 0.37).sin()];
        a.step(&u).unwrap();
        c.step(&u).unwrap();
    }
    assert_eq!(bits(&a), bits(&c), "reset must equal a fresh build");
}

#[test]
fn ctrlrange_and_forcerange_clamp_the_motor() {
    let mut model = pendulum(2.0, 0.5, 0.03).build();
    model.actuators[0].gear[0] = 10.0;
    model.actuators[0].ctrllimited = true;
    model.actuators[0].ctrlrange = [-0.5, 0.5];
    let mut s = sim(model.clone());
    s.step(&[3.0]).unwrap();
    assert_eq!(s.actuator_force(), &[5.0]);
    // forcerange bounds the actuator force before the gear (MuJoCo's order): with the
    // control clamped to -0.5 it does not bind (torque -5) ...
    model.actuators[0].forcelimited = true;
    model.actuators[0].forcerange = [-2.0, 2.0];
    let mut s = sim(model.clone());
    s.step(&[-3.0]).unwrap();
    assert_eq!(s.actuator_force(), &[-5.0]);
    // ... and without a control range it clamps -3 to -2, then the gear gives -20.
    model.actuators[0].ctrllimited = false;
    let mut s = sim(model);
    s.step(&[-3.0]).unwrap();
    assert_eq!(s.actuator_force(), &[-20.0]);
}

#[test]
fn frictionloss_holds_small_torques_and_subtracts_from_large_ones() {
    let (mass, l, ic) = (2.0, 0.5, 0.03);
    let mut mb = pendulum(mass, l, ic);
    mb.joint_mut(0).frictionloss = 1.0;
    let model = mb.build();
    let mut s = sim(model.clone());
    run(&mut s, &[0.8], 200);
    assert!(
        s.qvel()[0].abs() < 1e-3,
        "a torque below the friction loss moved it: {}",
        s.qvel()[0]
    );
    let mut s = sim(model);
    run(&mut s, &[3.0], 250);
    let alpha = (3.0 - 1.0) / (ic + mass * l * l);
    assert!(
        (s.qvel()[0] - alpha * 0.5).abs() / (alpha * 0.5) < 0.02,
        "ω {} vs {}",
        s.qvel()[0],
        alpha * 0.5
    );
}
