//! The articulated backend against MuJoCo 4.0.1 on the gymnasium robots (RK4, the files'
//! dt and frame skip): hopper and ant dropped with zero control (contacts, friction, joint
//! limits), and the swimmer's travelling wave (inertia-box fluid forces).

mod articulated_support;

use articulated_support::{Reference, load, max_abs_diff};
use physics::articulated::LinearAlgebra;

struct Drop {
    first_contact: Option<usize>,
    final_qpos: Vec<f64>,
    worst_1s: f64,
    worst_all: f64,
    worst_energy_1s: f64,
}

fn drop(r: &Reference, la: LinearAlgebra) -> Drop {
    let mut sim = r.sim_la(la);
    let mut first_contact = None;
    let mut worst_1s = 0.0f64;
    let mut worst_all = 0.0f64;
    let mut worst_energy_1s = 0.0f64;
    let mut final_qpos = Vec::new();
    let rows_1s = (1.0 / r.dt).round() as usize;
    r.replay(sim.as_mut(), |row, s| {
        if first_contact.is_none() && !s.contacts().is_empty() {
            first_contact = Some(row);
        }
        let dq = max_abs_diff(s.qpos(), &r.qpos[row]);
        worst_all = worst_all.max(dq);
        if row <= rows_1s {
            worst_1s = worst_1s.max(dq);
            let e = s.energy();
            let eref = r.energy[row][0] + r.energy[row][1];
            worst_energy_1s = worst_energy_1s.max((e.potential + e.kinetic - eref).abs());
        }
        final_qpos = s.qpos().to_vec();
    });
    Drop {
        first_contact,
        final_qpos,
        worst_1s,
        worst_all,
        worst_energy_1s,
    }
}

fn ref_first_contact(r: &Reference) -> usize {
    r.ncon
        .iter()
        .position(|&n| n > 0)
        .expect("the reference touches the floor")
}

#[test]
fn hopper_drop_matches_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        hopper_drop(la);
    }
}

fn hopper_drop(la: LinearAlgebra) {
    let r = load("c_hopper_zero");
    let out = drop(&r, la);
    let ours = out.first_contact.expect("the hopper reaches the floor");
    let theirs = ref_first_contact(&r);
    let dt_contact = (ours as f64 - theirs as f64).abs() * r.dt;
    let z = out.final_qpos[1];
    let z_ref = r.qpos.last().unwrap()[1];
    eprintln!(
        "hopper ({la:?}): first contact row {ours} vs {theirs}; resting torso z {z:.5} vs {z_ref:.5}; \
         max |dq| first 1 s {:.3e}, whole run {:.3e}; max |dE| first 1 s {:.3e} J; final qpos {:?} vs {:?}",
        out.worst_1s,
        out.worst_all,
        out.worst_energy_1s,
        out.final_qpos,
        r.qpos.last().unwrap()
    );
    // reached: the same step, and the stored height to its 8 digits (3e-10 m)
    assert!(dt_contact == 0.0, "first contact off by {dt_contact} s");
    assert!(
        (z - z_ref).abs() <= 5e-8,
        "resting torso height {z} vs MuJoCo {z_ref}"
    );
    // same soft-contact formulation: the whole 8 s trajectory follows MuJoCo pointwise. The
    // hopper starts exactly on two joint limits (q = 0 = range max), so whether a limit row is
    // active during the free fall is decided by 1e-16 rounding; the dense path rounds as
    // MuJoCo does, the tree path differently (same physics, a slightly different trajectory).
    // Reached: 5.0e-8 (Dense, the references' rounding) and 1.7e-3 (Tree).
    let bound = if la == LinearAlgebra::Dense {
        5e-7
    } else {
        1e-2
    };
    assert!(
        out.worst_all <= bound,
        "hopper trajectory off by {}",
        out.worst_all
    );
}

#[test]
fn ant_drop_matches_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        ant_drop(la);
    }
}

fn ant_drop(la: LinearAlgebra) {
    let r = load("f_ant_zero");
    let out = drop(&r, la);
    let ours = out.first_contact.expect("the ant reaches the floor");
    let theirs = ref_first_contact(&r);
    let dt_contact = (ours as f64 - theirs as f64).abs() * r.dt;
    let z = out.final_qpos[2];
    let z_ref = r.qpos.last().unwrap()[2];
    eprintln!(
        "ant ({la:?}): first contact row {ours} vs {theirs}; resting torso z {z:.5} vs {z_ref:.5}; \
         max |dq| first 1 s {:.3e}, whole run {:.3e}; max |dE| first 1 s {:.3e} J",
        out.worst_1s, out.worst_all, out.worst_energy_1s
    );
    // reached: the same step, the stored height to its 8 digits, 4.8e-8 over the run
    assert!(dt_contact == 0.0, "first contact off by {dt_contact} s");
    assert!(
        (z - z_ref).abs() <= 5e-8,
        "resting torso height {z} vs MuJoCo {z_ref}"
    );
    assert!(
        out.worst_all <= 5e-7,
        "ant trajectory off by {}",
        out.worst_all
    );
    // it settles on its four ankles at their limits, like MuJoCo
    for (k, adr) in [8usize, 10, 12, 14].into_iter().enumerate() {
        let a = out.final_qpos[adr];
        let a_ref = r.qpos.last().unwrap()[adr];
        assert!((a - a_ref).abs() <= 5e-7, "ankle {k}: {a} vs {a_ref}");
    }
}

#[test]
fn swimmer_wave_matches_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        swimmer_wave(la);
    }
}

fn swimmer_wave(la: LinearAlgebra) {
    let r = load("e_swimmer_wave");
    let mut sim = r.sim_la(la);
    let mut worst_1s = 0.0f64;
    let mut worst_all = 0.0f64;
    let rows_1s = (1.0 / r.dt).round() as usize;
    let mut last = Vec::new();
    r.replay(sim.as_mut(), |row, s| {
        let dq = max_abs_diff(s.qpos(), &r.qpos[row]);
        worst_all = worst_all.max(dq);
        if row <= rows_1s {
            worst_1s = worst_1s.max(dq);
        }
        last = s.qpos().to_vec();
    });
    let dx = last[0] - r.initial_qpos[0];
    let dx_ref = r.qpos.last().unwrap()[0] - r.initial_qpos[0];
    let rel = (dx - dx_ref).abs() / dx_ref.abs();
    eprintln!(
        "swimmer ({la:?}): dx {dx:.5} vs {dx_ref:.5} (relative error {rel:.3e}); max |dq| first 1 s {worst_1s:.3e}, whole run {worst_all:.3e}"
    );
    // reached: 5.4e-8 over the run (the references' rounding), the displacement to 3.3e-9
    assert!(rel <= 3e-8, "x displacement {dx} vs MuJoCo {dx_ref}");
    assert!(worst_all <= 5e-7, "swimmer trajectory off by {worst_all}");
}
