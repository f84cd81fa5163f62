//! [`ArticulatedSim`]: the forward pipeline (position stage, velocity stage, acceleration
//! stage, as MuJoCo's `mj_forward`) and the step (Euler or RK4) behind the
//! [`Simulator`] trait.
//!
//! After every step, `set_state` and `reset` the full forward pass is evaluated at the current
//! state with the last controls, so the derived quantities (poses, COM, energy, contacts with
//! their forces) describe the current state, and the next step reuses that evaluation as its
//! first stage when the controls are unchanged (bit for bit the same as recomputing it).
//! The state is checked (finite, every speed within [`SimOptions::max_speed`]) after every step
//! and before every RK4 stage is evaluated, so a runaway is reported with its joint even when it
//! develops within one step.

use std::sync::Arc;

use mjcf::{Integrator, JointKind, Model};

use super::collision::{ContactPoint, PairTable, Scene};
use super::constraint::{self, InvWeights, JacScratch, RowKind, Rows};
use super::data::Data;
use super::forces;
use super::integrator::{RK4_A, RK4_B, integrate_pos, tangent_velocity};
use super::kinematics;
use super::layout::{Layout, NONE};
use super::mass_matrix;
use super::solver::{DenseBufs, DenseLa, Solver, TreeBufs, TreeLa};
use super::spatial::*;
use super::tree::Tree;
use crate::sim::{Backend, Contact, Energy, SimError, SimOptions, Simulator};

/// Rows reserved up front beyond which buffers may grow (a new high-water mark only).
const ROW_RESERVE_CAP: usize = 4096;

/// Models with more DoFs than this use the O(n) tree linear algebra by default (below it the
/// dense path is faster).
pub const TREE_MIN_NV: usize = 16;

/// Which linear algebra the dynamics and the constraint solver use. Both give the same
/// results up to rounding; they differ in cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearAlgebra {
    /// Tree path above [`TREE_MIN_NV`] DoFs, dense below (default).
    Auto,
    /// CRB mass matrix with sparse `LᵀDL`, dense Newton matrix with Cholesky (O(nv³) solver).
    Dense,
    /// Articulated-body recursions, O(n) everywhere; evaluations with rows that couple two
    /// moving bodies (self-collision) or the DoFs of a ball joint fall back to dense.
    Tree,
}

/// The articulated-body simulation of one model.
pub struct ArticulatedSim {
    model: Arc<Model>,
    lay: Layout,
    d: Data,
    pairs: PairTable,
    contacts: Vec<ContactPoint>,
    rows: Rows,
    jac: JacScratch,
    solver: Solver,
    tree: Tree,
    dense_bufs: DenseBufs,
    tree_bufs: TreeBufs,
    /// The requested linear algebra.
    la: LinearAlgebra,
    /// Whether the current evaluation uses the tree path.
    tree_mode: bool,
    /// Whether `tree` holds the factorisation of `M` itself (the solver and the damped Euler
    /// update overwrite it).
    tree_smooth_ok: bool,
    invw: InvWeights,
    options: SimOptions,
    /// Whether `d.qacc` etc. are valid for the current state and `d.ctrl`.
    acc_valid: bool,
    /// Set when a step failed; cleared by `reset`/`set_state`.
    failed: Option<SimError>,
    energy: Energy,
    public_contacts: Vec<Contact>,
    // RK4 buffers
    x0_qpos: Vec<f64>,
    x0_qvel: Vec<f64>,
    /// RKMK tangent velocities of the stages.
    stage_k: [Vec<f64>; 4],
    stage_qacc: [Vec<f64>; 4],
    dx_vel: Vec<f64>,
    dx_acc: Vec<f64>,
}

fn non_finite(time: f64, what: String) -> SimError {
    SimError::NonFinite { time, what }
}

impl ArticulatedSim {
    /// Compiles `model` and evaluates the reference configuration.
    pub fn new(model: Arc<Model>, options: &SimOptions) -> Result<ArticulatedSim, SimError> {
        if options.max_speed.is_nan() || options.max_speed <= 0.0 {
            return Err(SimError::BadInput(format!(
                "max_speed must be positive (got {})",
                options.max_speed
            )));
        }
        let lay = Layout::new(&model)?;
        let pairs = PairTable::new(&lay, &model);
        let mut d = Data::new(&lay);
        let (invw, meaninertia) = inverse_weights(&lay, &mut d, &model)?;
        let max_rows = lay.nv
            + 2 * lay.jnt.len()
            + pairs
                .pairs
                .iter()
                .map(|p| p.max_contacts * if p.dim == 1 { 1 } else { 2 * (p.dim - 1) })
                .sum::<usize>();
        let reserve = max_rows.min(ROW_RESERVE_CAP);
        let mut solver = Solver::new(lay.nv, meaninertia);
        solver.reserve(reserve);
        let nv = lay.nv;
        let mut sim = ArticulatedSim {
            contacts: Vec::with_capacity(pairs.capacity.min(ROW_RESERVE_CAP)),
            public_contacts: Vec::with_capacity(pairs.capacity.min(ROW_RESERVE_CAP)),
            rows: Rows::with_capacity(reserve, nv),
            jac: JacScratch::new(nv),
            solver,
            tree: Tree::new(&lay),
            dense_bufs: DenseBufs::new(nv),
            tree_bufs: TreeBufs::new(&lay),
            la: LinearAlgebra::Auto,
            tree_mode: false,
            tree_smooth_ok: false,
            invw,
            options: options.clone(),
            acc_valid: false,
            failed: None,
            energy: Energy::default(),
            x0_qpos: vec![0.0; lay.nq],
            x0_qvel: vec![0.0; nv],
            stage_k: std::array::from_fn(|_| vec![0.0; nv]),
            stage_qacc: std::array::from_fn(|_| vec![0.0; nv]),
            dx_vel: vec![0.0; nv],
            dx_acc: vec![0.0; nv],
            model,
            pairs,
            d,
            lay,
        };
        sim.refresh().map_err(|e| match e {
            SimError::NonFinite { what, .. } => SimError::InvalidModel(format!(
                "the reference configuration cannot be simulated: non-finite {what}"
            )),
            other => other,
        })?;
        Ok(sim)
    }

    fn joint_name(&self, j: usize) -> String {
        let n = &self.model.joints[j].name;
        if n.is_empty() {
            format!("#{j}")
        } else {
            format!("`{n}`")
        }
    }

    fn dof_label(&self, what: &str, dof: usize) -> String {
        format!(
            "{what}[{dof}] (joint {})",
            self.joint_name(self.lay.dof_jnt[dof])
        )
    }

    fn tree_allowed(&self) -> bool {
        match self.la {
            LinearAlgebra::Auto => self.lay.nv > TREE_MIN_NV,
            LinearAlgebra::Dense => false,
            LinearAlgebra::Tree => true,
        }
    }

    /// Position stage: kinematics, collisions, constraint rows, mass matrix (dense path) or
    /// articulated inertias (tree path).
    fn forward_pos(&mut self) -> Result<(), SimError> {
        let tree_allowed = self.tree_allowed();
        let (lay, d) = (&self.lay, &mut self.d);
        kinematics::kinematics(lay, d);
        kinematics::com_pos(lay, d);
        if !self.pairs.pairs.is_empty() {
            let scene = Scene {
                geoms: &lay.geoms,
                xpos: &d.geom_xpos,
                xmat: &d.geom_xmat,
                hfields: &self.model.hfields,
                hfield_zmax: &lay.hfield_zmax,
            };
            self.pairs.detect(&scene, &mut self.contacts);
        } else {
            self.contacts.clear();
        }
        constraint::make_rows(
            lay,
            d,
            &self.invw,
            &mut self.contacts,
            &mut self.rows,
            &mut self.jac,
            tree_allowed,
        );
        self.tree_mode = !self.rows.explicit;
        let ok = if self.tree_mode {
            self.tree.set_inertia(lay, d);
            self.tree_smooth_ok = self.tree.factor(lay, d, None, &lay.dof_armature);
            self.tree_smooth_ok
        } else {
            mass_matrix::crb(lay, d);
            d.qld.copy_from_slice(&d.qm);
            mass_matrix::factor(lay, &mut d.qld, &mut d.qld_diag_inv)
        };
        if !ok {
            return Err(non_finite(
                d.time,
                "mass matrix (not positive definite)".into(),
            ));
        }
        Ok(())
    }

    /// Velocity stage: body velocities, passive forces, constraint references, bias forces.
    fn forward_vel(&mut self) {
        let (lay, d) = (&self.lay, &mut self.d);
        kinematics::com_vel(lay, d);
        forces::passive(lay, d);
        constraint::reference(&mut self.rows, &d.qvel, &d.cvel);
        forces::rne_bias(lay, d);
    }

    /// Acceleration stage: motors, unconstrained acceleration, constraint solve.
    fn forward_acc(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        let (lay, d) = (&self.lay, &mut self.d);
        forces::actuation(lay, d, ctrl);
        for i in 0..lay.nv {
            d.qfrc_smooth[i] = d.qfrc_passive[i] - d.qfrc_bias[i] + d.qfrc_actuator[i];
        }
        if self.tree_mode {
            if !self.tree_smooth_ok {
                self.tree_smooth_ok = self.tree.factor(lay, d, None, &lay.dof_armature);
                if !self.tree_smooth_ok {
                    return Err(non_finite(
                        d.time,
                        "mass matrix (not positive definite)".into(),
                    ));
                }
            }
            let mut out = std::mem::take(&mut d.qacc_smooth);
            self.tree.solve(lay, d, &d.qfrc_smooth, &mut out);
            d.qacc_smooth = out;
        } else {
            d.qacc_smooth.copy_from_slice(&d.qfrc_smooth);
            mass_matrix::solve(lay, &d.qld, &d.qld_diag_inv, &mut d.qacc_smooth);
        }
        if self.rows.n == 0 {
            d.qacc.copy_from_slice(&d.qacc_smooth);
            d.qfrc_constraint.fill(0.0);
            self.rows.force.clear();
        } else {
            let (it, tol) = (lay.iterations, lay.tolerance);
            let ok = if self.tree_mode {
                self.tree_smooth_ok = false;
                let mut la = TreeLa::new(lay, d, &mut self.tree, &mut self.tree_bufs);
                self.solver.solve(&mut la, d, &mut self.rows, it, tol)
            } else {
                let mut la = DenseLa::new(lay, &d.qm, &mut self.dense_bufs);
                self.solver.solve(&mut la, d, &mut self.rows, it, tol)
            };
            if !ok {
                d.qacc_warmstart.fill(0.0);
                return Err(non_finite(d.time, "constraint solution".into()));
            }
            d.qacc.copy_from_slice(&self.solver.x);
            d.qfrc_constraint.copy_from_slice(&self.solver.qfrc);
        }
        d.qacc_warmstart.copy_from_slice(&d.qacc);
        if let Some(i) = d.qacc.iter().position(|v| !v.is_finite()) {
            d.qacc_warmstart.fill(0.0);
            let t = d.time;
            return Err(non_finite(t, self.dof_label("qacc", i)));
        }
        // contact normal forces
        for c in self.contacts.iter_mut() {
            c.force = 0.0;
            if c.efc_adr == usize::MAX {
                continue;
            }
            let a = c.efc_adr;
            c.force = match self.rows.kind[a] {
                RowKind::Frictionless => self.rows.force[a],
                _ => self.rows.force[a..a + 2 * (c.dim - 1)].iter().sum(),
            };
        }
        self.acc_valid = true;
        Ok(())
    }

    /// Full forward pass at the current state with the current controls, plus the derived
    /// quantities.
    fn refresh(&mut self) -> Result<(), SimError> {
        self.acc_valid = false;
        self.forward_pos()?;
        self.forward_vel();
        let ctrl = std::mem::take(&mut self.d.ctrl);
        let r = self.forward_acc(&ctrl);
        self.d.ctrl = ctrl;
        r?;
        self.energy = Energy {
            potential: forces::potential_energy(&self.lay, &self.d),
            kinetic: self.kinetic_energy(),
        };
        self.public_contacts.clear();
        for c in &self.contacts {
            self.public_contacts.push(Contact {
                geom1: c.geom[0],
                geom2: c.geom[1],
                pos: c.pos,
                normal: c.frame[0],
                dist: c.dist,
                force: c.force,
            });
        }
        Ok(())
    }

    /// The state is finite and no velocity exceeds [`SimOptions::max_speed`] (checked after
    /// every step and before every RK4 stage is evaluated).
    fn check_state(&self) -> Result<(), SimError> {
        let t = self.d.time;
        if let Some(i) = self.d.qpos.iter().position(|v| !v.is_finite()) {
            let jt = self
                .lay
                .jnt
                .iter()
                .position(|j| i >= j.qadr && i < j.qadr + j.kind.nq())
                .unwrap_or(0);
            return Err(non_finite(
                t,
                format!("qpos[{i}] (joint {})", self.joint_name(jt)),
            ));
        }
        if let Some(i) = self.d.qvel.iter().position(|v| !v.is_finite()) {
            return Err(non_finite(t, self.dof_label("qvel", i)));
        }
        let limit = self.options.max_speed;
        if let Some((i, &v)) = self
            .d
            .qvel
            .iter()
            .enumerate()
            .find(|(_, v)| v.abs() > limit)
        {
            return Err(SimError::Runaway {
                time: t,
                what: self.dof_label("qvel", i),
                value: v.abs(),
                limit,
            });
        }
        Ok(())
    }

    fn euler(&mut self) -> Result<(), SimError> {
        let lay = &self.lay;
        let d = &mut self.d;
        let h = lay.timestep;
        let mut acc = std::mem::take(&mut d.scratch_nv2);
        if lay.any_damping {
            for i in 0..lay.nv {
                acc[i] = d.qfrc_smooth[i] + d.qfrc_constraint[i];
            }
            let ok = if self.tree_mode {
                // (M + h·diag(damping)) by the tree recursion
                for i in 0..lay.nv {
                    d.scratch_nv[i] = lay.dof_armature[i] + h * lay.dof_damping[i];
                }
                self.tree_smooth_ok = false;
                let ok = self.tree.factor(lay, d, None, &d.scratch_nv);
                if ok {
                    let mut out = std::mem::take(&mut d.scratch_nv);
                    self.tree.solve(lay, d, &acc, &mut out);
                    acc.copy_from_slice(&out);
                    d.scratch_nv = out;
                }
                ok
            } else {
                d.qh.copy_from_slice(&d.qm);
                for i in 0..lay.nv {
                    let diag = lay.m_rowadr[i] + lay.m_rownnz[i] - 1;
                    d.qh[diag] += h * lay.dof_damping[i];
                }
                let mut qh = std::mem::take(&mut d.qh);
                let ok = mass_matrix::factor(lay, &mut qh, &mut d.qh_diag_inv);
                if ok {
                    mass_matrix::solve(lay, &qh, &d.qh_diag_inv, &mut acc);
                }
                d.qh = qh;
                ok
            };
            if !ok {
                d.scratch_nv2 = acc;
                return Err(non_finite(d.time, "damped mass matrix".into()));
            }
        } else {
            acc.copy_from_slice(&d.qacc);
        }
        for i in 0..lay.nv {
            d.qvel[i] += h * acc[i];
        }
        integrate_pos(lay, &mut d.qpos, &d.qvel, h);
        d.time += h;
        d.scratch_nv2 = acc;
        Ok(())
    }

    fn rk4(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        let h = self.lay.timestep;
        let nv = self.lay.nv;
        let t0 = self.d.time;
        self.x0_qpos.copy_from_slice(&self.d.qpos);
        self.x0_qvel.copy_from_slice(&self.d.qvel);
        self.stage_k[0].copy_from_slice(&self.d.qvel);
        self.stage_qacc[0].copy_from_slice(&self.d.qacc);
        for i in 1..4 {
            let a = RK4_A[i - 1];
            for k in 0..nv {
                self.dx_vel[k] = a * self.stage_k[i - 1][k];
                self.dx_acc[k] = a * self.stage_qacc[i - 1][k];
            }
            self.d.qpos.copy_from_slice(&self.x0_qpos);
            integrate_pos(&self.lay, &mut self.d.qpos, &self.dx_vel, h);
            for k in 0..nv {
                self.d.qvel[k] = self.x0_qvel[k] + h * self.dx_acc[k];
            }
            self.d.time = t0 + h * a;
            // A runaway can develop within one step (a huge force makes the stage velocities
            // explode before the end-of-step check sees them); evaluating such a stage fails
            // in the solver with an error that names nothing, so each stage state is checked
            // first and the failure is reported with the joint and the stage time.
            self.check_state()?;
            self.forward_pos()?;
            self.forward_vel();
            self.forward_acc(ctrl)?;
            let (dx, k_i) = (&self.dx_vel, &mut self.stage_k[i]);
            tangent_velocity(&self.lay, dx, h, &self.d.qvel, k_i);
            self.stage_qacc[i].copy_from_slice(&self.d.qacc);
        }
        for k in 0..nv {
            let mut v = 0.0;
            let mut a = 0.0;
            for (j, b) in RK4_B.iter().enumerate() {
                v += b * self.stage_k[j][k];
                a += b * self.stage_qacc[j][k];
            }
            self.dx_vel[k] = v;
            self.dx_acc[k] = a;
        }
        self.d.time = t0;
        self.d.qpos.copy_from_slice(&self.x0_qpos);
        for k in 0..nv {
            self.d.qvel[k] = self.x0_qvel[k] + h * self.dx_acc[k];
        }
        integrate_pos(&self.lay, &mut self.d.qpos, &self.dx_vel, h);
        self.d.time = t0 + h;
        Ok(())
    }

    fn try_step(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        if !(self.acc_valid && self.d.ctrl.as_slice() == ctrl) {
            self.forward_acc(ctrl)?;
        }
        self.d.ctrl.copy_from_slice(ctrl);
        match self.lay.integrator {
            Integrator::Rk4 => self.rk4(ctrl)?,
            _ => self.euler()?,
        }
        self.acc_valid = false;
        self.check_state()?;
        self.refresh()
    }

    /// Joint-space mass matrix at the current state (dense, row-major, nv × nv).
    pub fn mass_matrix_dense(&mut self) -> Vec<f64> {
        mass_matrix::crb(&self.lay, &mut self.d);
        let mut m = vec![0.0; self.lay.nv * self.lay.nv];
        mass_matrix::to_dense(&self.lay, &self.d.qm, &mut m);
        m
    }

    /// Chooses the linear algebra (default [`LinearAlgebra::Auto`]) and re-evaluates the
    /// current state with it.
    pub fn set_linear_algebra(&mut self, la: LinearAlgebra) -> Result<(), SimError> {
        self.la = la;
        self.refresh()
    }

    /// Whether the last evaluation used the tree path.
    pub fn uses_tree(&self) -> bool {
        self.tree_mode
    }

    /// Kinetic energy `½ q̇ᵀ M q̇` of the current evaluation.
    fn kinetic_energy(&mut self) -> f64 {
        let (lay, d) = (&self.lay, &mut self.d);
        let mut mv = std::mem::take(&mut d.scratch_nv);
        if self.tree_mode {
            self.tree.mul_m(lay, d, &d.qvel, &mut mv);
        } else {
            mass_matrix::mul_m(lay, &d.qm, &d.qvel, &mut mv);
        }
        let e = 0.5 * mv.iter().zip(&d.qvel).map(|(a, b)| a * b).sum::<f64>();
        d.scratch_nv = mv;
        e
    }

    /// Newton iterations of the last constraint solve.
    pub fn solver_iterations(&self) -> usize {
        self.solver.iterations
    }
}

/// MuJoCo's `body_invweight0`/`dof_invweight0` (diagonal of `J M⁻¹ Jᵀ` at `qpos0`, averaged
/// per translation and rotation) and the mean diagonal inertia.
fn inverse_weights(
    lay: &Layout,
    d: &mut Data,
    model: &Model,
) -> Result<(InvWeights, f64), SimError> {
    kinematics::kinematics(lay, d);
    kinematics::com_pos(lay, d);
    mass_matrix::crb(lay, d);
    d.qld.copy_from_slice(&d.qm);
    let nv = lay.nv;
    if !mass_matrix::factor(lay, &mut d.qld, &mut d.qld_diag_inv) {
        // name the first DoF whose pivot fails
        let mut what = "a joint".to_string();
        for i in 0..nv {
            let diag = d.qm[lay.m_rowadr[i] + lay.m_rownnz[i] - 1];
            if diag.is_nan() || diag <= 1e-300 {
                let j = lay.dof_jnt[i];
                what = format!("joint `{}`", model.joints[j].name);
                break;
            }
        }
        return Err(SimError::InvalidModel(format!(
            "the mass matrix is singular at qpos0: {what} moves no mass or inertia (add mass, inertia or armature)"
        )));
    }
    let mut meaninertia = 0.0;
    for i in 0..nv {
        meaninertia += d.qm[lay.m_rowadr[i] + lay.m_rownnz[i] - 1];
    }
    meaninertia = if nv > 0 { meaninertia / nv as f64 } else { 1.0 };
    let mut body = vec![[0.0; 2]; lay.nbody];
    let mut col = vec![0.0; nv];
    let mut jac = vec![[0.0; 6]; nv];
    for b in 1..lay.nbody {
        if lay.body_dof_num[lay.body_weld[b]] == 0 {
            continue;
        }
        // Jacobian rows (3 translational, 3 rotational) at the body COM
        for r in jac.iter_mut() {
            *r = [0.0; 6];
        }
        let com = d.subtree_com[lay.body_root[b]];
        let off = sub3(d.xipos[b], com);
        let mut j = lay.body_last_dof[b];
        while j != NONE {
            let c = d.cdof[j];
            let ang = [c[0], c[1], c[2]];
            let lin = add3([c[3], c[4], c[5]], cross3(ang, off));
            jac[j] = [lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]];
            j = lay.dof_parent[j];
        }
        let mut diag = [0.0; 6];
        for k in 0..6 {
            for i in 0..nv {
                col[i] = jac[i][k];
            }
            mass_matrix::solve(lay, &d.qld, &d.qld_diag_inv, &mut col);
            diag[k] = (0..nv).map(|i| jac[i][k] * col[i]).sum();
        }
        body[b] = [
            (diag[0] + diag[1] + diag[2]) / 3.0,
            (diag[3] + diag[4] + diag[5]) / 3.0,
        ];
    }
    let mut dof = vec![0.0; nv];
    let minv_diag = |i: usize, col: &mut Vec<f64>| {
        col.fill(0.0);
        col[i] = 1.0;
        mass_matrix::solve(lay, &d.qld, &d.qld_diag_inv, col);
        col[i]
    };
    for jt in &lay.jnt {
        let da = jt.dadr;
        match jt.kind {
            JointKind::Hinge | JointKind::Slide => dof[da] = minv_diag(da, &mut col),
            JointKind::Ball => {
                let w = (0..3).map(|k| minv_diag(da + k, &mut col)).sum::<f64>() / 3.0;
                dof[da..da + 3].fill(w);
            }
            JointKind::Free => {
                let t = (0..3).map(|k| minv_diag(da + k, &mut col)).sum::<f64>() / 3.0;
                let r = (3..6).map(|k| minv_diag(da + k, &mut col)).sum::<f64>() / 3.0;
                dof[da..da + 3].fill(t);
                dof[da + 3..da + 6].fill(r);
            }
        }
    }
    Ok((InvWeights { body, dof }, meaninertia))
}

impl Simulator for ArticulatedSim {
    fn model(&self) -> &Arc<Model> {
        &self.model
    }

    fn backend(&self) -> Backend {
        Backend::Articulated
    }

    fn time(&self) -> f64 {
        self.d.time
    }

    fn qpos(&self) -> &[f64] {
        &self.d.qpos
    }

    fn qvel(&self) -> &[f64] {
        &self.d.qvel
    }

    fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SimError> {
        if qpos.len() != self.lay.nq || qvel.len() != self.lay.nv {
            return Err(SimError::BadInput(format!(
                "set_state needs qpos of length {} and qvel of length {} (got {} and {})",
                self.lay.nq,
                self.lay.nv,
                qpos.len(),
                qvel.len()
            )));
        }
        if let Some(i) = qpos.iter().position(|v| !v.is_finite()) {
            return Err(SimError::BadInput(format!("qpos[{i}] is not finite")));
        }
        if let Some(i) = qvel.iter().position(|v| !v.is_finite()) {
            return Err(SimError::BadInput(format!("qvel[{i}] is not finite")));
        }
        self.d.qpos.copy_from_slice(qpos);
        self.d.qvel.copy_from_slice(qvel);
        self.failed = None;
        let r = self.refresh();
        if let Err(e) = &r {
            self.failed = Some(e.clone());
        }
        r
    }

    fn reset(&mut self) {
        self.d.qpos.copy_from_slice(&self.lay.qpos0);
        self.d.qvel.fill(0.0);
        self.d.ctrl.fill(0.0);
        self.d.qacc_warmstart.fill(0.0);
        self.d.time = 0.0;
        self.failed = None;
        if let Err(e) = self.refresh() {
            self.failed = Some(e);
        }
    }

    fn step(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        if ctrl.len() != self.lay.nu {
            return Err(SimError::BadInput(format!(
                "step needs {} controls (got {})",
                self.lay.nu,
                ctrl.len()
            )));
        }
        if let Some(i) = ctrl.iter().position(|v| !v.is_finite()) {
            return Err(SimError::BadInput(format!("ctrl[{i}] is not finite")));
        }
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        let r = self.try_step(ctrl);
        if let Err(e) = &r {
            self.failed = Some(e.clone());
        }
        r
    }

    fn xpos(&self) -> &[[f64; 3]] {
        &self.d.xpos
    }

    fn xquat(&self) -> &[[f64; 4]] {
        &self.d.xquat
    }

    fn com(&self) -> [f64; 3] {
        self.d.subtree_com[0]
    }

    fn energy(&self) -> Energy {
        self.energy
    }

    fn contacts(&self) -> &[Contact] {
        &self.public_contacts
    }

    fn actuator_force(&self) -> &[f64] {
        &self.d.actuator_force
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::solver::LinearAlgebra as _;

    fn model(name: &str) -> (mjcf::Model, serde_json::Value) {
        let path = format!(
            "{}/../tests/data/reference/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        (
            mjcf::parse_str(json["xml"].as_str().unwrap(), ".", name).unwrap(),
            json,
        )
    }

    /// On a state with contacts, the body-level Jacobian products equal the explicit ones.
    #[test]
    fn body_level_jacobians_match_explicit_rows() {
        for (name, row) in [("c_hopper_zero", 60usize), ("f_ant_zero", 400)] {
            let (m, json) = model(name);
            let mut sim = ArticulatedSim::new(Arc::new(m), &SimOptions::default()).unwrap();
            let q: Vec<f64> = json["qpos"][row]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let v: Vec<f64> = json["qvel"][row]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            sim.set_linear_algebra(LinearAlgebra::Dense).unwrap();
            sim.set_state(&q, &v).unwrap();
            assert!(
                sim.rows.n > 0 && sim.rows.explicit,
                "{name}: rows {}",
                sim.rows.n
            );
            let nv = sim.lay.nv;
            let x: Vec<f64> = (0..nv).map(|k| ((k as f64) * 1.3 + 0.2).sin()).collect();
            let mut j1 = vec![0.0; sim.rows.n];
            sim.rows.mul_j(&x, &mut j1);
            let mut tree = Tree::new(&sim.lay);
            tree.motion(&sim.lay, &sim.d, &x);
            let mut j2 = vec![0.0; sim.rows.n];
            // contact rows through their sides only (explicit entries would double count)
            let mut rows = sim.rows.clone();
            for i in 0..rows.n {
                if rows.side_body[i] != [NONE; 2] {
                    rows.jnnz[i] = 0;
                }
            }
            rows.mul_j_tree(&tree.body6, &x, &mut j2);
            for i in 0..rows.n {
                assert!(
                    (j1[i] - j2[i]).abs() < 1e-10,
                    "{name} row {i} ({:?}): {} vs {}",
                    rows.kind[i],
                    j1[i],
                    j2[i]
                );
            }
            // transposes
            let f: Vec<f64> = (0..rows.n)
                .map(|k| ((k as f64) * 0.7 + 0.1).cos())
                .collect();
            let mut t1 = vec![0.0; nv];
            sim.rows.mul_jt(&f, &mut t1);
            let mut t2 = vec![0.0; nv];
            let mut tb = TreeBufs::new(&sim.lay);
            tree.set_inertia(&sim.lay, &sim.d);
            {
                let mut la = TreeLa::new(&sim.lay, &sim.d, &mut tree, &mut tb);
                la.mul_jt(&rows, &f, &mut t2);
            }
            for k in 0..nv {
                assert!(
                    (t1[k] - t2[k]).abs() < 1e-10,
                    "{name} Jᵀf dof {k}: {} vs {}",
                    t1[k],
                    t2[k]
                );
            }
            // Newton matrix solves with every row quadratic
            let quad = vec![true; rows.n];
            let prev = vec![false; rows.n];
            mass_matrix::crb(&sim.lay, &mut sim.d);
            let mut db = DenseBufs::new(nv);
            let mut p1 = vec![0.0; nv];
            {
                let mut la = DenseLa::new(&sim.lay, &sim.d.qm, &mut db);
                assert!(la.factor_newton(&sim.rows, &quad, &prev, true));
                la.solve_newton(&x, &mut p1);
            }
            let mut p2 = vec![0.0; nv];
            {
                let mut la = TreeLa::new(&sim.lay, &sim.d, &mut tree, &mut tb);
                assert!(la.factor_newton(&rows, &quad, &prev, true));
                la.solve_newton(&x, &mut p2);
            }
            for k in 0..nv {
                assert!(
                    (p1[k] - p2[k]).abs() < 1e-8 * (1.0 + p1[k].abs()),
                    "{name} Newton dof {k}: {} vs {}",
                    p1[k],
                    p2[k]
                );
            }
        }
    }
}
