//! Forward kinematics (body, joint, inertial and geom frames in the world), the com-based
//! quantities every dynamics pass uses (subtree centres of mass, spatial inertias `cinert` and
//! motion subspaces `cdof` about the centre of mass of each tree), and the velocity pass
//! (`cvel`, `cdof_dot`).
//!
//! Conventions are MuJoCo's: a hinge rotates by `qpos − qpos0` about its axis through its
//! anchor, a slide translates by `qpos − qpos0`, several joints on one body compose in order,
//! a free joint sets the body pose directly, and spatial vectors are `[angular; linear]` in
//! world axes, their linear part taken at the subtree centre of mass of the body's tree root.

use mjcf::JointKind;

use super::data::Data;
use super::layout::Layout;
use super::spatial::*;

/// Body, joint, inertial and geom frames from `d.qpos`.
pub fn kinematics(lay: &Layout, d: &mut Data) {
    d.xpos[0] = [0.0; 3];
    d.xquat[0] = [1.0, 0.0, 0.0, 0.0];
    d.xmat[0] = EYE3;
    d.xipos[0] = [0.0; 3];
    d.ximat[0] = EYE3;
    for i in 1..lay.nbody {
        let js = lay.body_jnt_start[i];
        let jn = lay.body_jnt_num[i];
        let mut xpos;
        let mut xquat;
        if jn == 1 && lay.jnt[js].kind == JointKind::Free {
            let qa = lay.jnt[js].qadr;
            xpos = [d.qpos[qa], d.qpos[qa + 1], d.qpos[qa + 2]];
            xquat = [
                d.qpos[qa + 3],
                d.qpos[qa + 4],
                d.qpos[qa + 5],
                d.qpos[qa + 6],
            ];
            quat_normalize(&mut xquat);
            d.xanchor[js] = xpos;
            d.xaxis[js] = lay.jnt[js].axis;
        } else {
            let p = lay.body_parent[i];
            if p != 0 {
                xpos = add3(mat_vec(&d.xmat[p], lay.body_pos[i]), d.xpos[p]);
                xquat = quat_mul(d.xquat[p], lay.body_quat[i]);
            } else {
                xpos = lay.body_pos[i];
                xquat = lay.body_quat[i];
            }
            for j in js..js + jn {
                let jt = &lay.jnt[j];
                let qa = jt.qadr;
                let xaxis = quat_rot(xquat, jt.axis);
                let xanchor = add3(quat_rot(xquat, jt.pos), xpos);
                match jt.kind {
                    JointKind::Slide => {
                        xpos = add_scl3(xpos, xaxis, d.qpos[qa] - lay.qpos0[qa]);
                    }
                    JointKind::Hinge | JointKind::Ball => {
                        let qloc = if jt.kind == JointKind::Ball {
                            let mut q =
                                [d.qpos[qa], d.qpos[qa + 1], d.qpos[qa + 2], d.qpos[qa + 3]];
                            quat_normalize(&mut q);
                            q
                        } else {
                            quat_axis_angle(jt.axis, d.qpos[qa] - lay.qpos0[qa])
                        };
                        xquat = quat_mul(xquat, qloc);
                        // keep the anchor fixed: off-centre rotation
                        xpos = sub3(xanchor, quat_rot(xquat, jt.pos));
                    }
                    JointKind::Free => unreachable!("validated: free joints stand alone"),
                }
                d.xanchor[j] = xanchor;
                d.xaxis[j] = xaxis;
            }
        }
        quat_normalize(&mut xquat);
        d.xquat[i] = xquat;
        d.xpos[i] = xpos;
        d.xmat[i] = quat_to_mat(xquat);
    }
    for i in 1..lay.nbody {
        d.xipos[i] = add3(d.xpos[i], mat_vec(&d.xmat[i], lay.body_ipos[i]));
        d.ximat[i] = quat_to_mat(quat_mul(d.xquat[i], lay.body_iquat[i]));
    }
    for (g, geom) in lay.geoms.iter().enumerate() {
        let b = geom.body;
        d.geom_xpos[g] = add3(d.xpos[b], mat_vec(&d.xmat[b], geom.pos));
        d.geom_xmat[g] = quat_to_mat(quat_mul(d.xquat[b], geom.quat));
    }
}

/// Subtree centres of mass, spatial inertias and DoF motion subspaces (needs [`kinematics`]).
pub fn com_pos(lay: &Layout, d: &mut Data) {
    for i in 0..lay.nbody {
        d.subtree_com[i] = scl3(d.xipos[i], lay.body_mass[i]);
    }
    for i in (1..lay.nbody).rev() {
        let p = lay.body_parent[i];
        let c = d.subtree_com[i];
        d.subtree_com[p] = add3(d.subtree_com[p], c);
    }
    for i in 0..lay.nbody {
        let m = lay.body_subtree_mass[i];
        d.subtree_com[i] = if m < MINVAL {
            d.xipos[i]
        } else {
            scl3(d.subtree_com[i], 1.0 / m)
        };
    }
    d.cinert[0] = [0.0; 10];
    for i in 1..lay.nbody {
        let offset = sub3(d.xipos[i], d.subtree_com[lay.body_root[i]]);
        d.cinert[i] = inert_com(lay.body_inertia[i], &d.ximat[i], offset, lay.body_mass[i]);
    }
    for i in 1..lay.nbody {
        let js = lay.body_jnt_start[i];
        let com = d.subtree_com[lay.body_root[i]];
        for j in js..js + lay.body_jnt_num[i] {
            let jt = &lay.jnt[j];
            let da = jt.dadr;
            let offset = sub3(com, d.xanchor[j]);
            match jt.kind {
                JointKind::Free => {
                    for k in 0..3 {
                        let mut v = [0.0; 6];
                        v[3 + k] = 1.0;
                        d.cdof[da + k] = v;
                        d.cdof[da + 3 + k] = dof_rot(mat_col(&d.xmat[i], k), offset);
                    }
                }
                JointKind::Ball => {
                    for k in 0..3 {
                        d.cdof[da + k] = dof_rot(mat_col(&d.xmat[i], k), offset);
                    }
                }
                JointKind::Slide => d.cdof[da] = dof_slide(d.xaxis[j]),
                JointKind::Hinge => d.cdof[da] = dof_rot(d.xaxis[j], offset),
            }
        }
    }
}

/// Body spatial velocities `cvel` and the DoF subspace derivatives `cdof_dot` (needs
/// [`com_pos`] and `d.qvel`).
pub fn com_vel(lay: &Layout, d: &mut Data) {
    d.cvel[0] = [0.0; 6];
    for i in 1..lay.nbody {
        let mut cvel = d.cvel[lay.body_parent[i]];
        let ds = lay.body_dof_start[i];
        let dn = lay.body_dof_num[i];
        let mut k = 0;
        while k < dn {
            let dof = ds + k;
            let kind = lay.jnt[lay.dof_jnt[dof]].kind;
            match kind {
                JointKind::Free => {
                    // translations: cdof_dot = 0
                    for t in 0..3 {
                        d.cdof_dot[dof + t] = [0.0; 6];
                        add_to_scl6(&mut cvel, &d.cdof[dof + t], d.qvel[dof + t]);
                    }
                    for r in 3..6 {
                        d.cdof_dot[dof + r] = cross_motion(&cvel, &d.cdof[dof + r]);
                    }
                    for r in 3..6 {
                        add_to_scl6(&mut cvel, &d.cdof[dof + r], d.qvel[dof + r]);
                    }
                    k += 6;
                }
                JointKind::Ball => {
                    for r in 0..3 {
                        d.cdof_dot[dof + r] = cross_motion(&cvel, &d.cdof[dof + r]);
                    }
                    for r in 0..3 {
                        add_to_scl6(&mut cvel, &d.cdof[dof + r], d.qvel[dof + r]);
                    }
                    k += 3;
                }
                JointKind::Hinge | JointKind::Slide => {
                    d.cdof_dot[dof] = cross_motion(&cvel, &d.cdof[dof]);
                    add_to_scl6(&mut cvel, &d.cdof[dof], d.qvel[dof]);
                    k += 1;
                }
            }
        }
        d.cvel[i] = cvel;
    }
}
