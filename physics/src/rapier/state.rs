//! Reading and writing MuJoCo-convention state (`qpos`, `qvel`) from and to rapier, and the
//! per-link velocities derived from it.

use nalgebra::{DVector, Vector3};
use rapier3d::prelude::MultibodyIndex;

use mjcf::Model;

use super::math::{Iso, from_pose, from_rv, iso, quat_wxyz, to_pose, to_rv, vec3};
use super::plan::{JointPlace, Plan};
use super::world::{LinkDofs, World};

/// Velocity of a link: linear at its centre of mass, angular, both world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinkVel {
    /// Linear velocity of the link's centre of mass (m/s).
    pub lin: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub ang: Vector3<f64>,
}

/// World pose of every link.
pub(crate) fn link_poses(w: &World) -> Vec<Iso> {
    w.link_body
        .iter()
        .map(|h| {
            w.world
                .bodies
                .get(*h)
                .map(|rb| from_pose(rb.position()))
                .unwrap_or_else(Iso::identity)
        })
        .collect()
}

/// Velocity of every link (body Jacobian times generalized velocity for multibody links).
pub(crate) fn link_velocities(w: &World) -> Vec<LinkVel> {
    let zero = LinkVel {
        lin: Vector3::zeros(),
        ang: Vector3::zeros(),
    };
    w.link_dofs
        .iter()
        .enumerate()
        .map(|(li, d)| match *d {
            LinkDofs::Fixed => zero,
            LinkDofs::LoneBody => match w.world.bodies.get(w.link_body[li]) {
                Some(rb) => LinkVel {
                    lin: from_rv(rb.linvel()),
                    ang: from_rv(rb.angvel()),
                },
                None => zero,
            },
            LinkDofs::Multibody { mb, id, .. } => {
                let Some(m) = w.world.multibody_joints.get_multibody(mb) else {
                    return zero;
                };
                let v = m.generalized_velocity();
                let j = m.body_jacobian(id);
                if j.ncols() != v.len() || v.is_empty() {
                    return zero;
                }
                let s = j * v;
                LinkVel {
                    lin: Vector3::new(s[0] as f64, s[1] as f64, s[2] as f64),
                    ang: Vector3::new(s[3] as f64, s[4] as f64, s[5] as f64),
                }
            }
        })
        .collect()
}

/// Reads qpos and qvel. `prev_qpos` keeps free-joint quaternion signs continuous.
pub(crate) fn read_state(
    model: &Model,
    plan: &Plan,
    w: &World,
    prev_qpos: &[f64],
    qpos: &mut [f64],
    qvel: &mut [f64],
) {
    for (j, jt) in model.joints.iter().enumerate() {
        let qa = jt.qpos_adr;
        let va = jt.dof_adr;
        match plan.joints[j] {
            JointPlace::Axis {
                link,
                axis,
                local_dof,
                sign,
            } => {
                let LinkDofs::Multibody { mb, id, offset } = w.link_dofs[link] else {
                    continue;
                };
                let Some(m) = w.world.multibody_joints.get_multibody(mb) else {
                    continue;
                };
                let coord = m.link(id).map(|l| l.joint().coords()[axis]).unwrap_or(0.0);
                qpos[qa] = jt.reference + sign * coord as f64;
                qvel[va] = sign * m.generalized_velocity()[offset + local_dof] as f64;
            }
            JointPlace::Free { link } => {
                let Some(rb) = w.world.bodies.get(w.link_body[link]) else {
                    continue;
                };
                let link_pose = from_pose(rb.position());
                let body = link_pose * plan.body_in_link[plan.links[link].owner];
                let (lin, ang) = match w.link_dofs[link] {
                    LinkDofs::Multibody { mb, offset, .. } => {
                        match w.world.multibody_joints.get_multibody(mb) {
                            Some(m) => {
                                let v = m.generalized_velocity();
                                (
                                    Vector3::new(
                                        v[offset] as f64,
                                        v[offset + 1] as f64,
                                        v[offset + 2] as f64,
                                    ),
                                    Vector3::new(
                                        v[offset + 3] as f64,
                                        v[offset + 4] as f64,
                                        v[offset + 5] as f64,
                                    ),
                                )
                            }
                            None => (Vector3::zeros(), Vector3::zeros()),
                        }
                    }
                    _ => (from_rv(rb.linvel()), from_rv(rb.angvel())),
                };
                let com = link_pose.translation.vector;
                let origin = body.translation.vector;
                let v_origin = lin + ang.cross(&(origin - com));
                let w_local = body.rotation.inverse() * ang;
                let mut q = quat_wxyz(&body.rotation);
                let prev = &prev_qpos[qa + 3..qa + 7];
                if q[0] * prev[0] + q[1] * prev[1] + q[2] * prev[2] + q[3] * prev[3] < 0.0 {
                    q = [-q[0], -q[1], -q[2], -q[3]];
                }
                qpos[qa..qa + 3].copy_from_slice(&[origin.x, origin.y, origin.z]);
                qpos[qa + 3..qa + 7].copy_from_slice(&q);
                qvel[va..va + 3].copy_from_slice(&[v_origin.x, v_origin.y, v_origin.z]);
                qvel[va + 3..va + 6].copy_from_slice(&[w_local.x, w_local.y, w_local.z]);
            }
        }
    }
}

/// Writes qpos and qvel into a freshly built world (all joint coordinates at zero).
pub(crate) fn write_state(model: &Model, plan: &Plan, w: &mut World, qpos: &[f64], qvel: &[f64]) {
    let World {
        world,
        link_body,
        link_dofs,
        multibodies,
    } = w;
    let mut disp: Vec<(MultibodyIndex, DVector<f32>)> = multibodies
        .iter()
        .map(|&mb| {
            let n = world
                .multibody_joints
                .get_multibody(mb)
                .map(|m| m.ndofs())
                .unwrap_or(0);
            (mb, DVector::zeros(n))
        })
        .collect();
    let mut vel = disp.clone();
    let slot =
        |list: &mut Vec<(MultibodyIndex, DVector<f32>)>, mb: MultibodyIndex, i: usize, x: f64| {
            if let Some((_, v)) = list.iter_mut().find(|(m, _)| *m == mb)
                && i < v.len()
            {
                v[i] = x as f32;
            }
        };
    for (j, jt) in model.joints.iter().enumerate() {
        let qa = jt.qpos_adr;
        let va = jt.dof_adr;
        match plan.joints[j] {
            JointPlace::Axis {
                link,
                local_dof,
                sign,
                ..
            } => {
                if let LinkDofs::Multibody { mb, offset, .. } = link_dofs[link] {
                    slot(
                        &mut disp,
                        mb,
                        offset + local_dof,
                        sign * (qpos[qa] - jt.reference),
                    );
                    slot(&mut vel, mb, offset + local_dof, sign * qvel[va]);
                }
            }
            JointPlace::Free { link } => {
                let body = iso(
                    [qpos[qa], qpos[qa + 1], qpos[qa + 2]],
                    [qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]],
                );
                let link_pose = body * plan.links[link].link_in_owner;
                let ang = body.rotation * vec3([qvel[va + 3], qvel[va + 4], qvel[va + 5]]);
                let v_origin = vec3([qvel[va], qvel[va + 1], qvel[va + 2]]);
                let com = link_pose.translation.vector;
                let lin = v_origin + ang.cross(&(com - body.translation.vector));
                if let Some(rb) = world.bodies.get_mut(link_body[link]) {
                    rb.set_position(to_pose(&link_pose), true);
                    if matches!(link_dofs[link], LinkDofs::LoneBody) {
                        rb.set_linvel(to_rv(&lin), true);
                        rb.set_angvel(to_rv(&ang), true);
                    }
                }
                if let LinkDofs::Multibody { mb, offset, .. } = link_dofs[link] {
                    for k in 0..3 {
                        slot(&mut vel, mb, offset + k, lin[k]);
                        slot(&mut vel, mb, offset + 3 + k, ang[k]);
                    }
                }
            }
        }
    }
    for ((mb, d), (_, v)) in disp.iter().zip(vel.iter()) {
        if let Some(m) = world.multibody_joints.get_multibody_mut(*mb) {
            m.apply_displacements(d.as_slice());
            m.forward_kinematics(&world.bodies, true);
            m.update_rigid_bodies(&mut world.bodies, true);
            m.generalized_velocity_mut().copy_from(v);
        }
    }
}
