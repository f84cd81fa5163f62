//! The articulated backend's guarantees beyond the MuJoCo comparisons: bad input and bad
//! designs give a clear error (never a panic), stepping is deterministic and allocation-free,
//! derived quantities describe the current state, energy and momentum are conserved where
//! physics says so, and contact forces carry the weight.

mod alloc_support;

use std::sync::Arc;

use alloc_support::{assert_counter_works, count};

use physics::articulated::{ArticulatedSim, LinearAlgebra};
use physics::{Backend, SimError, SimOptions, Simulator};

fn model(xml: &str) -> Arc<mjcf::Model> {
    Arc::new(mjcf::parse_str(xml, ".", "test").unwrap_or_else(|e| panic!("{e}")))
}

fn build(xml: &str) -> Box<dyn Simulator> {
    physics::build(Backend::Articulated, model(xml), &SimOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A free torso with two hinged capsule legs and motors, on a plane.
const WALKER: &str = r#"<mujoco model="walker">
  <option timestep="0.004" integrator="RK4"/>
  <default>
    <joint damping="0.2" armature="0.05" range="-60 60"/>
    <geom friction="1 0.01 0.001"/>
    <motor gear="5" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="torso" pos="0 0 0.35">
      <freejoint/>
      <geom type="box" size="0.15 0.1 0.05"/>
      <body name="l" pos="0.1 0.12 0">
        <joint name="jl" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.05 0 -0.25" size="0.03"/>
      </body>
      <body name="r" pos="0.1 -0.12 0">
        <joint name="jr" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.05 0 -0.25" size="0.03"/>
      </body>
      <body name="tail" pos="-0.15 0 0">
        <joint name="jt" axis="0 0 1"/>
        <geom type="sphere" size="0.05" pos="-0.1 0 -0.05"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="jl"/>
    <motor joint="jr"/>
    <motor joint="jt"/>
  </actuator>
</mujoco>"#;

fn controls(n: usize, nu: usize) -> Vec<Vec<f64>> {
    let mut s: u64 = 12345;
    (0..n)
        .map(|_| {
            (0..nu)
                .map(|_| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
                })
                .collect()
        })
        .collect()
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut sim = build(WALKER);
    let (nq, nv, nu) = (sim.qpos().len(), sim.qvel().len(), 3);
    assert!(matches!(sim.step(&[0.0; 2]), Err(SimError::BadInput(_))));
    assert!(matches!(
        sim.step(&[0.0, f64::NAN, 0.0]),
        Err(SimError::BadInput(_))
    ));
    assert!(matches!(
        sim.set_state(&vec![0.0; nq - 1], &vec![0.0; nv]),
        Err(SimError::BadInput(_))
    ));
    let mut q = sim.qpos().to_vec();
    q[2] = f64::INFINITY;
    assert!(matches!(
        sim.set_state(&q, &vec![0.0; nv]),
        Err(SimError::BadInput(_))
    ));
    // the simulation is unharmed
    sim.step(&vec![0.1; nu]).unwrap();
    let bad = SimOptions { max_speed: -1.0 };
    assert!(matches!(
        physics::build(Backend::Articulated, model(WALKER), &bad).err(),
        Some(SimError::BadInput(_))
    ));
}

/// The first error of up to `steps` steps with the controls `u`.
fn first_error(sim: &mut dyn Simulator, u: &[f64], steps: usize) -> Option<SimError> {
    (0..steps).find_map(|_| sim.step(u).err())
}

#[test]
fn runaway_and_non_finite_states_are_reported_with_the_joint() {
    // absurd motor gear on light links: velocities explode within a few steps
    let xml = WALKER.replace("gear=\"5\"", "gear=\"1e9\"");
    let opts = SimOptions { max_speed: 100.0 };
    let mut sim = physics::build(Backend::Articulated, model(&xml), &opts).unwrap();
    let err = first_error(sim.as_mut(), &[1.0, -1.0, 1.0], 50);
    let e = err.expect("the runaway is detected");
    match &e {
        SimError::Runaway {
            what, value, limit, ..
        } => {
            assert!(what.contains("joint"), "{what}");
            assert!(*value > *limit);
        }
        other => panic!("expected Runaway, got {other}"),
    }
    // stepping again reports the same error until a reset
    assert_eq!(sim.step(&[0.0; 3]).unwrap_err(), e);
    sim.reset();
    sim.step(&[0.0; 3]).unwrap();
    assert_eq!(sim.time(), sim.model().option.timestep);

    // without a speed limit the state overflows: non-finite, not a panic
    let opts = SimOptions {
        max_speed: f64::MAX,
    };
    // (gear 1e20 is the largest the MJCF parser accepts; the earlier 1e300 made the parse fail
    // before anything was simulated)
    let xml = WALKER.replace("gear=\"5\"", "gear=\"1e20\"");
    let mut sim = physics::build(Backend::Articulated, model(&xml), &opts).unwrap();
    let err = first_error(sim.as_mut(), &[1.0, -1.0, 1.0], 50);
    assert!(matches!(err, Some(SimError::NonFinite { .. })), "{err:?}");
}

#[test]
fn unsupported_and_invalid_models_name_the_element() {
    for (from, to, word) in [
        (
            "<option timestep=\"0.004\"",
            "<option cone=\"elliptic\" timestep=\"0.004\"",
            "elliptic",
        ),
        (
            "integrator=\"RK4\"",
            "integrator=\"implicitfast\"",
            "implicit",
        ),
    ] {
        let xml = WALKER.replace(from, to);
        assert_ne!(xml, WALKER, "{word}: the replacement must apply");
        match physics::build(Backend::Articulated, model(&xml), &SimOptions::default()) {
            Err(SimError::Unsupported { what, .. }) => assert!(what.contains(word), "{what}"),
            other => panic!("expected Unsupported, got {:?}", other.err()),
        }
    }
    // a hinge that moves nothing: singular mass matrix
    let mut m = (*model(WALKER)).clone();
    let b = m.body_id("tail").unwrap();
    m.bodies[b].mass = 0.0;
    m.bodies[b].inertia = [0.0; 3];
    let j = m.joint_id("jt").unwrap();
    m.joints[j].armature = 0.0;
    match physics::build(Backend::Articulated, Arc::new(m), &SimOptions::default()) {
        Err(SimError::InvalidModel(what)) => {
            assert!(what.contains("jt") || what.contains("tail"), "{what}")
        }
        other => panic!("expected InvalidModel, got {:?}", other.err()),
    }
    // a non-finite model value
    let mut m = (*model(WALKER)).clone();
    m.joints[0].damping = f64::NAN;
    assert!(matches!(
        physics::build(Backend::Articulated, Arc::new(m), &SimOptions::default()).err(),
        Some(SimError::InvalidModel(_))
    ));
}

#[test]
fn stepping_is_deterministic_and_reset_replays_exactly() {
    let u = controls(300, 3);
    let run = |sim: &mut dyn Simulator| -> Vec<f64> {
        let mut out = Vec::new();
        for c in &u {
            sim.step(c).unwrap();
            out.extend_from_slice(sim.qpos());
            out.extend_from_slice(sim.qvel());
        }
        out
    };
    let mut a = build(WALKER);
    let mut b = build(WALKER);
    let ra = run(a.as_mut());
    let rb = run(b.as_mut());
    assert!(
        ra.iter().zip(&rb).all(|(x, y)| x.to_bits() == y.to_bits()),
        "two runs differ"
    );
    a.reset();
    let rc = run(a.as_mut());
    assert!(
        ra.iter().zip(&rc).all(|(x, y)| x.to_bits() == y.to_bits()),
        "reset + replay differs"
    );
}

/// A 30-body tree (the tree path) and the walker (the dense path), with contacts.
fn tree30() -> String {
    physics::bench::tree_xml(30)
}

#[test]
fn stepping_allocates_nothing() {
    assert_counter_works();
    for (name, xml) in [("walker", WALKER.to_string()), ("tree30", tree30())] {
        let mut sim = build(&xml);
        let nu = sim.model().nu;
        let u = controls(400, nu);
        // warm up: contacts appear, buffers reach their high-water marks
        for c in &u[..200] {
            if sim.step(c).is_err() {
                sim.reset();
            }
        }
        // counted on this thread only: the harness runs the other tests of this file
        // beside it (a process-wide count saw their allocations, 10–11 per run)
        let mut contacts = 0;
        let (allocated, ()) = count(|| {
            for c in &u[200..] {
                if sim.step(c).is_err() {
                    sim.reset();
                }
                contacts += sim.contacts().len();
            }
        });
        assert!(contacts > 0, "{name}: no contacts were exercised");
        assert_eq!(allocated, 0, "{name}: step allocated");
    }
}

#[test]
fn derived_quantities_describe_the_current_state() {
    let mut sim = build(WALKER);
    let nv = sim.qvel().len();
    let mut q = sim.qpos().to_vec();
    q[0] = 1.5;
    q[2] = 2.0;
    sim.set_state(&q, &vec![0.0; nv]).unwrap();
    let torso = sim.model().body_id("torso").unwrap();
    assert_eq!(sim.xpos()[torso], [1.5, 0.0, 2.0]);
    assert_eq!(sim.xpos()[0], [0.0; 3]);
    assert_eq!(sim.xquat()[0], [1.0, 0.0, 0.0, 0.0]);
    assert!(sim.contacts().is_empty());
    let m = sim.model().clone();
    let com = sim.com();
    // COM = mass-weighted mean of the bodies' COMs, here all translated by the root
    let total = m.total_mass();
    assert!((com[0] - 1.5).abs() < 0.2 && (com[2] - 2.0).abs() < 0.2);
    let e = sim.energy();
    assert!(
        (e.potential - total * 9.81 * com[2]).abs() < 1e-9,
        "{} vs {}",
        e.potential,
        total * 9.81 * com[2]
    );
    assert_eq!(e.kinetic, 0.0);
    // after a step the derived quantities follow the new state
    sim.step(&[0.0; 3]).unwrap();
    assert!(sim.xpos()[torso][2] < 2.0);
    assert!(sim.energy().kinetic > 0.0);
}

#[test]
fn a_tumbling_body_conserves_energy_and_momentum() {
    let xml = r#"<mujoco>
      <option timestep="0.005" integrator="RK4" gravity="0 0 0"/>
      <worldbody>
        <body pos="0 0 1"><freejoint/><geom type="box" size="0.3 0.2 0.05" pos="0.05 0.02 0"/></body>
      </worldbody>
    </mujoco>"#;
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        let mut sim = ArticulatedSim::new(model(xml), &SimOptions::default()).unwrap();
        sim.set_linear_algebra(la).unwrap();
        let q = sim.qpos().to_vec();
        sim.set_state(&q, &[0.3, -0.2, 0.1, 1.0, 3.0, 0.5]).unwrap();
        let e0 = sim.energy().kinetic;
        let c0 = sim.com();
        // qvel[0..3] of a free joint is the velocity of the body origin, not of the COM: the
        // geom (so the COM) sits 0.05, 0.02 m off the origin, and the COM moves at
        // v + ω × (COM − origin) (ω in the body frame, here equal to the world frame). The
        // earlier expectation `c0 + 10 s · v` ignored the ω × r term; MuJoCo 4.0.1 on this model
        // ends at COM [2.95, -1.73, 0.70], as this formula says.
        let (v, w) = ([0.3, -0.2, 0.1], [1.0, 3.0, 0.5]);
        let x = sim.xpos()[1];
        let r = [c0[0] - x[0], c0[1] - x[1], c0[2] - x[2]];
        let vcom = [
            v[0] + w[1] * r[2] - w[2] * r[1],
            v[1] + w[2] * r[0] - w[0] * r[2],
            v[2] + w[0] * r[1] - w[1] * r[0],
        ];
        for _ in 0..2000 {
            sim.step(&[]).unwrap();
        }
        let e1 = sim.energy().kinetic;
        let c1 = sim.com();
        assert!((e1 - e0).abs() < 1e-7 * e0, "{la:?}: energy {e0} -> {e1}");
        // no force: the COM moves uniformly for 10 s. The free joint integrates the origin,
        // whose velocity turns with ω × r, so RK4 leaves a truncation error of about 1.3e-9 m
        // here (MuJoCo 4.0.1: [4.2e-11, 1.31e-9, 4.4e-10], the same as ours to 1e-14); the
        // tolerance is 1e-8, not the earlier 1e-9 which that error alone exceeds.
        let expect: [f64; 3] = std::array::from_fn(|k| c0[k] + 10.0 * vcom[k]);
        for k in 0..3 {
            assert!(
                (c1[k] - expect[k]).abs() < 1e-8,
                "{la:?}: COM {c1:?} vs {expect:?}"
            );
        }
    }
}

#[test]
fn contact_forces_carry_the_weight_at_rest() {
    let mut sim = build(WALKER);
    // The unactuated walker lands on its legs and tail, creeps, tips over at about 9 s and is
    // at rest from about 11 s. MuJoCo 4.0.1 on this model does the same (kinetic energy 9e-4 J
    // at 6 s, 5e-20 J at 11 s, 1.6e-22 J at 12 s), so the earlier 1500 steps (6 s) were too
    // short; 3500 steps (14 s) leave a margin.
    for _ in 0..3500 {
        sim.step(&[0.0; 3]).unwrap();
    }
    let weight = sim.model().total_mass() * 9.81;
    let normal: f64 = sim.contacts().iter().map(|c| c.force).sum();
    assert!(sim.energy().kinetic < 1e-6, "not at rest");
    assert!(
        (normal - weight).abs() < 1e-3 * weight,
        "normal forces {normal} vs weight {weight}"
    );
    for c in sim.contacts() {
        assert!(c.dist < 0.0 && c.force >= 0.0);
        assert!(
            (c.normal[2] - 1.0).abs() < 1e-12,
            "plane normal {:?}",
            c.normal
        );
    }
}
