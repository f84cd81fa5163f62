//! The mutable state of one simulation (MuJoCo's `mjData`, for what this backend computes):
//! the state itself, the kinematic and dynamic intermediates of one forward evaluation, and
//! every scratch buffer. Everything is allocated once, at build, from the [`Layout`] sizes, so
//! a step never touches the heap.

use super::layout::Layout;
use super::spatial::{EYE3, Inert, M3, Q4, V3, V6};

/// Per-simulation arrays.
#[derive(Debug, Clone)]
pub struct Data {
    // ---- state
    pub time: f64,
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
    /// Controls applied in the last evaluation (nu).
    pub ctrl: Vec<f64>,

    // ---- position-dependent
    pub xpos: Vec<V3>,
    pub xquat: Vec<Q4>,
    pub xmat: Vec<M3>,
    pub xipos: Vec<V3>,
    pub ximat: Vec<M3>,
    pub xanchor: Vec<V3>,
    pub xaxis: Vec<V3>,
    pub geom_xpos: Vec<V3>,
    pub geom_xmat: Vec<M3>,
    pub subtree_com: Vec<V3>,
    pub cinert: Vec<Inert>,
    /// Motion subspace of each DoF in the com-based world frame.
    pub cdof: Vec<V6>,
    pub crb: Vec<Inert>,
    /// Mass matrix (tree-sparse rows, armature included).
    pub qm: Vec<f64>,
    /// Its `LᵀDL` factor (in the same storage) and the inverse diagonal.
    pub qld: Vec<f64>,
    pub qld_diag_inv: Vec<f64>,

    // ---- velocity-dependent
    pub cvel: Vec<V6>,
    pub cdof_dot: Vec<V6>,
    pub qfrc_bias: Vec<f64>,
    pub qfrc_passive: Vec<f64>,

    // ---- acceleration-dependent
    pub actuator_force: Vec<f64>,
    pub qfrc_actuator: Vec<f64>,
    pub qfrc_smooth: Vec<f64>,
    pub qacc_smooth: Vec<f64>,
    pub qfrc_constraint: Vec<f64>,
    pub qacc: Vec<f64>,
    /// The last constraint solution (the solver's warm start: the previous RK4 stage or step).
    pub qacc_warmstart: Vec<f64>,

    // ---- scratch (RNE, integrators)
    pub scratch_cacc: Vec<V6>,
    pub scratch_cfrc: Vec<V6>,
    pub scratch_nv: Vec<f64>,
    pub scratch_nv2: Vec<f64>,
    /// Mass matrix + h·diag(damping), factorised (implicit Euler damping).
    pub qh: Vec<f64>,
    pub qh_diag_inv: Vec<f64>,
}

impl Data {
    /// Zeroed arrays for `lay`, in the reference configuration.
    pub fn new(lay: &Layout) -> Data {
        let (nb, nv, nj, ng) = (lay.nbody, lay.nv, lay.jnt.len(), lay.geoms.len());
        Data {
            time: 0.0,
            qpos: lay.qpos0.clone(),
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; lay.nu],
            xpos: vec![[0.0; 3]; nb],
            xquat: vec![[1.0, 0.0, 0.0, 0.0]; nb],
            xmat: vec![EYE3; nb],
            xipos: vec![[0.0; 3]; nb],
            ximat: vec![EYE3; nb],
            xanchor: vec![[0.0; 3]; nj],
            xaxis: vec![[0.0; 3]; nj],
            geom_xpos: vec![[0.0; 3]; ng],
            geom_xmat: vec![EYE3; ng],
            subtree_com: vec![[0.0; 3]; nb],
            cinert: vec![[0.0; 10]; nb],
            cdof: vec![[0.0; 6]; nv],
            crb: vec![[0.0; 10]; nb],
            qm: vec![0.0; lay.nc],
            qld: vec![0.0; lay.nc],
            qld_diag_inv: vec![0.0; nv],
            cvel: vec![[0.0; 6]; nb],
            cdof_dot: vec![[0.0; 6]; nv],
            qfrc_bias: vec![0.0; nv],
            qfrc_passive: vec![0.0; nv],
            actuator_force: vec![0.0; lay.nu],
            qfrc_actuator: vec![0.0; nv],
            qfrc_smooth: vec![0.0; nv],
            qacc_smooth: vec![0.0; nv],
            qfrc_constraint: vec![0.0; nv],
            qacc: vec![0.0; nv],
            qacc_warmstart: vec![0.0; nv],
            scratch_cacc: vec![[0.0; 6]; nb],
            scratch_cfrc: vec![[0.0; 6]; nb],
            scratch_nv: vec![0.0; nv],
            scratch_nv2: vec![0.0; nv],
            qh: vec![0.0; lay.nc],
            qh_diag_inv: vec![0.0; nv],
        }
    }
}
