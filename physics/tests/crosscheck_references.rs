//! Both backends against every MuJoCo reference rollout in `tests/data/reference/` through the
//! backend-neutral cross-check (`physics::crosscheck`, `morphogen crosscheck --backend B`), with
//! its per-backend tolerance table (`physics::crosscheck::TOLERANCES`; rapier's misses and their
//! causes: `docs/fidelity.md`). `r_double_pendulum_passive` has passive hinges (one motor for
//! three joints). Filter by backend: `--test crosscheck_references articulated`.

use std::path::PathBuf;

use physics::crosscheck::{Reference, run};
use physics::{Backend, SimOptions};

fn check(name: &str, backend: Backend) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/reference")
        .join(format!("{name}.json"));
    let r = match Reference::load(&path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let report = match run(&r, backend, &SimOptions::default()) {
        Ok(rep) => rep,
        Err(e) => panic!("{e}"),
    };
    println!("{}", report.to_text());
    assert!(!report.checks.is_empty(), "{name}: nothing was checked");
    let failed: Vec<_> = report.checks.iter().filter(|c| !c.pass).collect();
    assert!(
        failed.is_empty(),
        "{name} ({backend:?}): failed checks {failed:?}"
    );
}

/// One test per (backend, reference file).
macro_rules! references {
    ($($reference:ident),* $(,)?) => {
        mod articulated {
            $(#[test]
            fn $reference() {
                super::check(stringify!($reference), physics::Backend::Articulated);
            })*
        }
        #[cfg(feature = "rapier")]
        mod rapier {
            $(#[test]
            fn $reference() {
                super::check(stringify!($reference), physics::Backend::Rapier);
            })*
        }
    };
}

references!(
    a_chain3_swing,
    b_chain3_torque,
    c_hopper_zero,
    e_swimmer_wave,
    f_ant_zero,
    g_hopper_sine,
    h_hopper_random,
    i_walker_sine,
    j_walker_random,
    k_ant_gait,
    l_tree15_random,
    m_gap_sine,
    n_capsule_box,
    o_box_box,
    p_cylinder_pairs,
    q_ellipsoid_pairs,
    r_double_pendulum_passive,
);
