//! The articulated backend against every MuJoCo reference rollout in `tests/data/reference/`
//! through the backend-neutral cross-check (`physics::crosscheck`, `morphogen crosscheck
//! --backend articulated`), with its tolerance table (`physics::crosscheck::TOLERANCES`).

use std::path::PathBuf;

use physics::crosscheck::{Reference, run};
use physics::{Backend, SimOptions};

fn check(name: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/reference")
        .join(format!("{name}.json"));
    let r = match Reference::load(&path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let report = match run(&r, Backend::Articulated, &SimOptions::default()) {
        Ok(rep) => rep,
        Err(e) => panic!("{e}"),
    };
    println!("{}", report.to_text());
    assert!(!report.checks.is_empty(), "{name}: nothing was checked");
    let failed: Vec<_> = report.checks.iter().filter(|c| !c.pass).collect();
    assert!(failed.is_empty(), "{name}: failed checks {failed:?}");
}

#[test]
fn a_chain3_swing() {
    check("a_chain3_swing");
}

#[test]
fn b_chain3_torque() {
    check("b_chain3_torque");
}

#[test]
fn c_hopper_zero() {
    check("c_hopper_zero");
}

#[test]
fn e_swimmer_wave() {
    check("e_swimmer_wave");
}

#[test]
fn f_ant_zero() {
    check("f_ant_zero");
}
