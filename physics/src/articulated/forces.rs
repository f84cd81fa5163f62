//! Smooth joint-space forces: bias forces by recursive Newton–Euler (Coriolis, centrifugal,
//! gravity), passive forces (joint springs, DoF damping, gravity compensation, the fluid model
//! from [`super::fluid`]), motor forces, the mapping of a world force/torque on a body point
//! to joint space, and the energies.

use mjcf::JointKind;

use super::data::Data;
use super::fluid;
use super::layout::{JointInfo, Layout, NONE};
use super::spatial::*;

/// `d.qfrc_bias = C(q, q̇) + g(q)` by RNE without acceleration (needs [`super::kinematics`]
/// com_pos and com_vel).
pub fn rne_bias(lay: &Layout, d: &mut Data) {
    let g = lay.gravity;
    d.scratch_cacc[0] = [0.0, 0.0, 0.0, -g[0], -g[1], -g[2]];
    for i in 1..lay.nbody {
        let mut cacc = d.scratch_cacc[lay.body_parent[i]];
        let ds = lay.body_dof_start[i];
        for dof in ds..ds + lay.body_dof_num[i] {
            add_to_scl6(&mut cacc, &d.cdof_dot[dof], d.qvel[dof]);
        }
        d.scratch_cacc[i] = cacc;
        let f = inert_mul(&d.cinert[i], &cacc);
        let mv = inert_mul(&d.cinert[i], &d.cvel[i]);
        let c = cross_force(&d.cvel[i], &mv);
        let mut out = [0.0; 6];
        for k in 0..6 {
            out[k] = f[k] + c[k];
        }
        d.scratch_cfrc[i] = out;
    }
    d.scratch_cfrc[0] = [0.0; 6];
    for i in (1..lay.nbody).rev() {
        let p = lay.body_parent[i];
        if p > 0 {
            let c = d.scratch_cfrc[i];
            add_to_scl6(&mut d.scratch_cfrc[p], &c, 1.0);
        }
    }
    for dof in 0..lay.nv {
        d.qfrc_bias[dof] = dot6(&d.cdof[dof], &d.scratch_cfrc[lay.dof_body[dof]]);
    }
}

/// Adds the joint-space image of a world `force` and `torque` acting at `point` on `body`.
pub fn apply_ft(
    lay: &Layout,
    d: &Data,
    force: V3,
    torque: V3,
    point: V3,
    body: usize,
    qfrc: &mut [f64],
) {
    let mut j = lay.body_last_dof[body];
    if j == NONE {
        return;
    }
    let com = d.subtree_com[lay.body_root[body]];
    let r = sub3(point, com);
    while j != NONE {
        let c = &d.cdof[j];
        let ang = [c[0], c[1], c[2]];
        let lin = add3([c[3], c[4], c[5]], cross3(ang, r));
        qfrc[j] += dot3(lin, force) + dot3(ang, torque);
        j = lay.dof_parent[j];
    }
}

/// Rotation difference `a ⊖ b` as a rotation vector: `b ⊗ exp(res) = a`.
fn quat_sub(a: Q4, b: Q4) -> V3 {
    quat_to_rotvec(quat_mul(quat_conj(b), a))
}

/// Spring displacement of a joint from its rest position, per DoF (hinge/slide: 1 value;
/// ball: the rotation vector; free: translation then rotation vector), and its length.
fn spring_displacement(lay: &Layout, qpos: &[f64], jt: &JointInfo) -> ([f64; 6], usize) {
    let qa = jt.qadr;
    let mut dif = [0.0; 6];
    let rot_at = |qr: usize| {
        let mut q = [qpos[qr], qpos[qr + 1], qpos[qr + 2], qpos[qr + 3]];
        quat_normalize(&mut q);
        let s = [
            lay.qpos_spring[qr],
            lay.qpos_spring[qr + 1],
            lay.qpos_spring[qr + 2],
            lay.qpos_spring[qr + 3],
        ];
        quat_sub(q, s)
    };
    match jt.kind {
        JointKind::Hinge | JointKind::Slide => {
            dif[0] = qpos[qa] - lay.qpos_spring[qa];
            (dif, 1)
        }
        JointKind::Ball => {
            dif[..3].copy_from_slice(&rot_at(qa));
            (dif, 3)
        }
        JointKind::Free => {
            for k in 0..3 {
                dif[k] = qpos[qa + k] - lay.qpos_spring[qa + k];
            }
            dif[3..].copy_from_slice(&rot_at(qa + 3));
            (dif, 6)
        }
    }
}

/// `d.qfrc_passive`: springs, dampers, gravity compensation and fluid forces.
pub fn passive(lay: &Layout, d: &mut Data) {
    let qfrc = &mut d.qfrc_passive;
    for (v, out) in qfrc.iter_mut().enumerate() {
        *out = -lay.dof_damping[v] * d.qvel[v];
    }
    if lay.any_stiffness {
        for jt in &lay.jnt {
            if jt.stiffness != 0.0 {
                let (dif, n) = spring_displacement(lay, &d.qpos, jt);
                for k in 0..n {
                    qfrc[jt.dadr + k] -= jt.stiffness * dif[k];
                }
            }
        }
    }
    if lay.has_gravcomp {
        let mut acc = std::mem::take(&mut d.qfrc_passive);
        for b in 1..lay.nbody {
            let gc = lay.body_gravcomp[b];
            if gc != 0.0 {
                let f = scl3(lay.gravity, -lay.body_mass[b] * gc);
                apply_ft(lay, d, f, [0.0; 3], d.xipos[b], b, &mut acc);
            }
        }
        d.qfrc_passive = acc;
    }
    if lay.density > 0.0 || lay.viscosity > 0.0 {
        let mut acc = std::mem::take(&mut d.qfrc_passive);
        fluid::inertia_box(lay, d, &mut acc);
        d.qfrc_passive = acc;
    }
}

/// Motor forces from `ctrl`: `d.actuator_force` (per actuator, gear applied) and
/// `d.qfrc_actuator`. Follows MuJoCo: the control is clamped to ctrlrange, the actuator force
/// (gain 1) to forcerange, and the joint receives gear × actuator force.
pub fn actuation(lay: &Layout, d: &mut Data, ctrl: &[f64]) {
    d.qfrc_actuator.fill(0.0);
    for (a, act) in lay.actuators.iter().enumerate() {
        let mut u = ctrl[a];
        if act.ctrllimited {
            u = u.clamp(
                act.ctrlrange[0].min(act.ctrlrange[1]),
                act.ctrlrange[1].max(act.ctrlrange[0]),
            );
        }
        let mut force = u;
        if act.forcelimited {
            force = force.clamp(
                act.forcerange[0].min(act.forcerange[1]),
                act.forcerange[1].max(act.forcerange[0]),
            );
        }
        let tau = act.gear * force;
        d.actuator_force[a] = tau;
        d.qfrc_actuator[act.dof] += tau;
    }
}

/// Potential energy (gravity and springs) of the current kinematics.
pub fn potential_energy(lay: &Layout, d: &Data) -> f64 {
    let mut e = 0.0;
    for b in 1..lay.nbody {
        e -= lay.body_mass[b] * dot3(lay.gravity, d.xipos[b]);
    }
    if lay.any_stiffness {
        for jt in &lay.jnt {
            if jt.stiffness != 0.0 {
                let (dif, n) = spring_displacement(lay, &d.qpos, jt);
                e += 0.5 * jt.stiffness * dif[..n].iter().map(|x| x * x).sum::<f64>();
            }
        }
    }
    e
}
