//! The articulated backend against MuJoCo 4.0.1 on the contact-free hinge chains (RK4 at the
//! reference time step): the core dynamics (kinematics, CRBA + sparse LDLᵀ, RNE, motors, RK4)
//! must follow MuJoCo over the whole 4 s. The limits are 10× what the backend reaches
//! (`docs/physics.md` §7); the reached errors are the references' 8-digit rounding.

mod articulated_support;

use articulated_support::{load, max_abs_diff};
use physics::articulated::LinearAlgebra;

fn check_chain(name: &str, la: LinearAlgebra) {
    let r = load(name);
    let mut sim = r.sim_la(la);
    let mut worst = 0.0f64;
    let mut worst_1s = 0.0f64;
    let mut worst_energy = 0.0f64;
    let mut worst_xpos = 0.0f64;
    let steps_1s = (1.0 / r.dt).round() as usize;
    r.replay(sim.as_mut(), |row, s| {
        let e = max_abs_diff(s.qpos(), &r.qpos[row]);
        worst = worst.max(e);
        if row <= steps_1s {
            worst_1s = worst_1s.max(e);
        }
        let en = s.energy();
        let e_ref = r.energy[row][0] + r.energy[row][1];
        worst_energy = worst_energy.max((en.potential + en.kinetic - e_ref).abs());
        for (b, p) in r.xpos[row].iter().enumerate() {
            worst_xpos = worst_xpos.max(max_abs_diff(&s.xpos()[b + 1], p));
        }
    });
    eprintln!(
        "{name} ({la:?}): max |dq| 1 s {worst_1s:.3e}, 4 s {worst:.3e}; max |dE| {worst_energy:.3e} J; max |dxpos| {worst_xpos:.3e} m"
    );
    assert!(
        worst <= 5e-8,
        "{name}: max |dqpos| = {worst:e} rad over 4 s"
    );
    // the stored energies have 8 significant digits of ~190 J (reached: 5.2e-6 J)
    assert!(
        worst_energy <= 5e-5,
        "{name}: max energy error {worst_energy:e} J"
    );
    assert!(
        worst_xpos <= 5e-7,
        "{name}: max body position error {worst_xpos:e} m"
    );
}

#[test]
fn chain3_swing_follows_mujoco_rk4() {
    check_chain("a_chain3_swing", LinearAlgebra::Dense);
    check_chain("a_chain3_swing", LinearAlgebra::Tree);
}

#[test]
fn chain3_torque_follows_mujoco_rk4() {
    check_chain("b_chain3_torque", LinearAlgebra::Dense);
    check_chain("b_chain3_torque", LinearAlgebra::Tree);
}

#[test]
fn chain_model_quantities_match_the_reference() {
    let r = load("a_chain3_swing");
    let model = r.model();
    let m = &r.json["model"];
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let mass = m["body_mass"][b].as_f64().unwrap();
        assert!((body.mass - mass).abs() <= 1e-6 * mass, "body {b} mass");
    }
    let sim = r.sim();
    assert_eq!(sim.qpos().len(), 3);
    assert_eq!(sim.xpos().len(), 4);
}

/// The chain files also store MuJoCo's end state with the Euler integrator at the same dt
/// (`checks.euler_qpos_end`, full precision): semi-implicit Euler must land on it.
#[test]
fn chains_follow_mujoco_euler() {
    for name in ["a_chain3_swing", "b_chain3_torque"] {
        let mut r = load(name);
        assert!(r.xml.contains("integrator=\"RK4\""));
        r.xml = r.xml.replace("integrator=\"RK4\"", "integrator=\"Euler\"");
        let expect: Vec<f64> = r.json["checks"]["euler_qpos_end"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
            let mut sim = r.sim_la(la);
            let mut last = Vec::new();
            r.replay(sim.as_mut(), |_, s| last = s.qpos().to_vec());
            let err = max_abs_diff(&last, &expect);
            eprintln!("{name} Euler ({la:?}): end |dq| {err:.3e}");
            // full-precision reference: reached 3.6e-15
            assert!(err <= 3e-14, "{name}: Euler end state off by {err:e}");
        }
    }
}
