//! The articulated backend against MuJoCo 4.0.1 on small models for the features the
//! gymnasium files do not exercise (`tests/data/articulated/`, written by
//! `tests/mujoco/references.py --set features`): ball and slide joints, welded
//! bodies, joint offsets and `ref`, springs, dry friction, ball limits, force ranges, Euler and
//! RK4; cylinders, ellipsoids, boxes, spheres and capsules on a plane with condim 1/3/4/6,
//! priority, solmix, margin and gap; self-collision inside one tree; height-field and box
//! terrain.

use std::path::PathBuf;
use std::sync::Arc;

use physics::articulated::{ArticulatedSim, LinearAlgebra};
use physics::{SimOptions, Simulator};
use serde_json::Value;

struct Run {
    /// max |Δqpos| per recorded row.
    err: Vec<f64>,
    /// max |ΔE| per recorded row.
    energy_err: Vec<f64>,
    final_qpos: Vec<f64>,
    ref_final: Vec<f64>,
    /// Whether any contact between two moving bodies was seen.
    self_contact: bool,
    contacts: Vec<usize>,
    ref_contacts: Vec<usize>,
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn run(name: &str, la: LinearAlgebra) -> Run {
    let path = if name.starts_with("/") {
        PathBuf::from(name)
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../tests/data/articulated/{name}.json"))
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let r: Value = serde_json::from_str(&text).unwrap();
    let model = Arc::new(mjcf::parse_str(r["xml"].as_str().unwrap(), ".", name).expect("parses"));
    let mut sim = ArticulatedSim::new(model.clone(), &SimOptions::default()).expect("builds");
    sim.set_linear_algebra(la).unwrap();
    sim.set_state(&nums(&r["initial_qpos"]), &nums(&r["initial_qvel"]))
        .unwrap();
    let ctrl = nums(&r["ctrl"]);
    let steps: Vec<usize> = r["step"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let qpos: Vec<Vec<f64>> = r["qpos"].as_array().unwrap().iter().map(nums).collect();
    let energy: Vec<Vec<f64>> = r["energy"].as_array().unwrap().iter().map(nums).collect();
    let ref_contacts: Vec<usize> = r["ncon"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let mut out = Run {
        err: Vec::new(),
        energy_err: Vec::new(),
        final_qpos: Vec::new(),
        ref_final: qpos.last().unwrap().clone(),
        self_contact: false,
        contacts: Vec::new(),
        ref_contacts,
    };
    let mut k = 0;
    for (row, &step) in steps.iter().enumerate() {
        while k < step {
            sim.step(&ctrl)
                .unwrap_or_else(|e| panic!("{name}: step {k}: {e}"));
            k += 1;
            for c in sim.contacts() {
                let b1 = model.geoms[c.geom1].body;
                let b2 = model.geoms[c.geom2].body;
                if b1 != 0 && b2 != 0 {
                    out.self_contact = true;
                }
            }
        }
        let e = sim
            .qpos()
            .iter()
            .zip(&qpos[row])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        out.err.push(e);
        let en = sim.energy();
        out.energy_err
            .push((en.potential + en.kinetic - energy[row][0] - energy[row][1]).abs());
        out.contacts.push(sim.contacts().len());
    }
    out.final_qpos = sim.qpos().to_vec();
    out
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(0.0, f64::max)
}

fn report(name: &str, la: LinearAlgebra, r: &Run, rows: usize) {
    eprintln!(
        "{name} ({la:?}): max |dq| first {rows} rows {:.3e}, whole {:.3e}; max |dE| {:.3e}; contacts ours/ref at end {}/{}; final dq {:.3e}",
        max(&r.err[..rows.min(r.err.len())]),
        max(&r.err),
        max(&r.energy_err),
        r.contacts.last().unwrap(),
        r.ref_contacts.last().unwrap(),
        r.final_qpos
            .iter()
            .zip(&r.ref_final)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    );
}

#[test]
fn joints_follow_mujoco() {
    for name in ["joints_euler", "joints_rk4"] {
        for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
            let r = run(name, la);
            report(name, la, &r, 100);
            // reached: 1.2e-14 (Euler) and 4.0e-9 (RK4); energy 1.4e-13 and 8.8e-9 J
            let (dq, de) = if name == "joints_euler" {
                (1.5e-13, 1.5e-12)
            } else {
                (4e-8, 9e-8)
            };
            assert!(
                max(&r.err) <= dq,
                "{name} ({la:?}): trajectory off by {:e}",
                max(&r.err)
            );
            assert!(
                max(&r.energy_err) <= de,
                "{name}: energy off by {:e}",
                max(&r.energy_err)
            );
        }
    }
}

#[test]
fn primitives_on_a_plane_follow_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        let r = run("primitives_plane", la);
        report("primitives_plane", la, &r, 60);
        // reached: 5.2e-7
        assert!(
            max(&r.err) <= 5e-6,
            "primitives: trajectory off by {:e}",
            max(&r.err)
        );
        assert_eq!(
            r.contacts.last(),
            r.ref_contacts.last(),
            "resting contact count"
        );
    }
}

#[test]
fn self_collision_follows_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        let r = run("self_collision", la);
        report("self_collision", la, &r, 60);
        assert!(r.self_contact, "the chain never touched itself");
        // reached: 5.0e-14
        assert!(
            max(&r.err) <= 5e-13,
            "self collision: trajectory off by {:e}",
            max(&r.err)
        );
    }
}

#[test]
fn hfield_drop_follows_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        let r = run("hfield_drop", la);
        report("hfield_drop", la, &r, 40);
        // identical until the first contact; then our triangle colliders differ from MuJoCo's
        // prism colliders (contact count and placement), so compare where the bodies come to
        // rest: sphere, capsule and box positions (qpos 0..3, 7..10, 14..17)
        assert!(
            max(&r.err[..20]) <= 1e-12,
            "before contact the fall must be exact"
        );
        for (body, adr) in [("sphere", 0usize), ("capsule", 7), ("box", 14)] {
            for k in 0..3 {
                let (a, b) = (r.final_qpos[adr + k], r.ref_final[adr + k]);
                eprintln!(
                    "hfield_drop ({la:?}): {body} rest coordinate {k} off by {:.3e} m",
                    (a - b).abs()
                );
                let tol = if k == 2 { 0.002 } else { 0.005 };
                assert!(
                    (a - b).abs() <= tol,
                    "{body} coordinate {k}: {a} vs MuJoCo {b}"
                );
            }
        }
    }
}

#[test]
fn box_terrain_follows_mujoco() {
    for la in [LinearAlgebra::Dense, LinearAlgebra::Tree] {
        let r = run("box_terrain", la);
        report("box_terrain", la, &r, 40);
        // reached: 3.7e-13
        assert!(
            max(&r.err) <= 4e-12,
            "box terrain: trajectory off by {:e}",
            max(&r.err)
        );
    }
}
