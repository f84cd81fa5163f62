//! [`RapierSim`]: the [`Simulator`] implementation of the rapier backend (stepping, forces,
//! derived quantities, stability checks).

use std::sync::Arc;

use nalgebra::{Point3, UnitQuaternion, Vector3};

use mjcf::{JointKind, Model};

use super::RapierConfig;
use super::fluid::{Medium, box_half_sizes, force_torque};
use super::hooks::{ContactRules, MujocoHooks};
use super::math::{Iso, from_pose, quat_wxyz, to_rv, unit_quat, vec3};
use super::plan::{JointPlace, LinkKind, Plan, plan};
use super::state::{LinkVel, link_poses, link_velocities, read_state, write_state};
use super::world::{LinkDofs, World};
use crate::sim::{Backend, Contact, Energy, SimError, SimOptions, Simulator};

/// rapier holds a resting contact at exactly `margin − gap` where MuJoCo's soft contact sinks a
/// fraction of a millimetre below it; a contact counts as active within this distance above
/// the margin (m).
const CONTACT_TOUCH_TOLERANCE: f64 = 1e-4;

/// A body that feels the fluid.
#[derive(Debug, Clone)]
struct FluidBody {
    body: usize,
    link: usize,
    half_sizes: Vector3<f64>,
}

/// A rapier simulation of one model.
pub struct RapierSim {
    model: Arc<Model>,
    options: SimOptions,
    config: RapierConfig,
    plan: Plan,
    hooks: MujocoHooks,
    w: World,
    time: f64,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    prev_qpos: Vec<f64>,
    xpos: Vec<[f64; 3]>,
    xquat: Vec<[f64; 4]>,
    body_world: Vec<Iso>,
    link_pose: Vec<Iso>,
    link_vel: Vec<LinkVel>,
    contacts: Vec<Contact>,
    act_force: Vec<f64>,
    qfrc: Vec<f64>,
    dof_joint: Vec<usize>,
    medium: Medium,
    fluid: Vec<FluidBody>,
    broken: Option<SimError>,
    pipeline_dt: f64,
}

fn joint_name(model: &Model, j: usize) -> String {
    let n = &model.joints[j].name;
    if n.is_empty() {
        format!("joint {j}")
    } else {
        format!("joint `{n}`")
    }
}

impl RapierSim {
    /// Builds the simulation at `qpos0` with zero velocity.
    pub fn new(
        model: Arc<Model>,
        options: &SimOptions,
        config: &RapierConfig,
    ) -> Result<RapierSim, SimError> {
        validate_model(&model)?;
        let plan = plan(&model)?;
        let weld: Vec<usize> = (0..model.bodies.len())
            .map(|b| match plan.body_link[b] {
                None => 0,
                Some(l) => plan.links[l].owner,
            })
            .collect();
        let rules = ContactRules::new(&model, &weld);
        let w = World::new(&model, &plan, &rules, config)?;
        let mut dof_joint = vec![0usize; model.nv];
        for (j, jt) in model.joints.iter().enumerate() {
            for k in 0..jt.kind.nv() {
                if let Some(slot) = dof_joint.get_mut(jt.dof_adr + k) {
                    *slot = j;
                }
            }
        }
        let medium = Medium {
            density: model.option.density,
            viscosity: model.option.viscosity,
        };
        let fluid = if medium.active() {
            (1..model.bodies.len())
                .filter_map(|b| {
                    let body = &model.bodies[b];
                    let link = plan.body_link[b]?;
                    (body.mass > 0.0).then(|| FluidBody {
                        body: b,
                        link,
                        half_sizes: box_half_sizes(body.mass, &vec3(body.inertia)),
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let nbody = model.bodies.len();
        let steps = config.pipeline_steps(model.option.timestep);
        let mut sim = RapierSim {
            options: options.clone(),
            config: config.clone(),
            hooks: MujocoHooks { rules },
            w,
            time: 0.0,
            qpos: model.qpos0.clone(),
            qvel: vec![0.0; model.nv],
            prev_qpos: model.qpos0.clone(),
            xpos: vec![[0.0; 3]; nbody],
            xquat: vec![[1.0, 0.0, 0.0, 0.0]; nbody],
            body_world: vec![Iso::identity(); nbody],
            link_pose: Vec::new(),
            link_vel: Vec::new(),
            contacts: Vec::new(),
            act_force: vec![0.0; model.nu],
            qfrc: vec![0.0; model.nv],
            dof_joint,
            medium,
            fluid,
            broken: None,
            pipeline_dt: model.option.timestep / steps as f64,
            plan,
            model,
        };
        let q0 = sim.model.qpos0.clone();
        let v0 = vec![0.0; sim.model.nv];
        sim.load_state(&q0, &v0)?;
        Ok(sim)
    }

    /// The solver settings this simulation runs with.
    pub fn config(&self) -> &RapierConfig {
        &self.config
    }

    /// Rebuilds the rapier world (clearing contact caches) and loads the given state.
    fn load_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SimError> {
        self.w = World::new(&self.model, &self.plan, &self.hooks.rules, &self.config)?;
        write_state(&self.model, &self.plan, &mut self.w, qpos, qvel);
        // A zero-length step syncs colliders and runs collision detection at this state.
        let dt = self.w.world.integration_parameters.dt;
        self.w.world.integration_parameters.dt = 0.0;
        self.w.world.step_with_events(&self.hooks, &());
        self.w.world.integration_parameters.dt = dt;
        // Rejects singular mass matrices (checked on every rebuild so that a reset world is
        // prepared exactly like a fresh one).
        check_mass_matrices(&self.model, &self.plan, &mut self.w)?;
        self.prev_qpos.copy_from_slice(qpos);
        self.broken = None;
        self.act_force.fill(0.0);
        self.refresh();
        // Keep the caller's exact numbers (rapier stores f32).
        self.qpos.copy_from_slice(qpos);
        self.qvel.copy_from_slice(qvel);
        Ok(())
    }

    /// Re-reads state and derived quantities after rapier moved.
    fn refresh(&mut self) {
        std::mem::swap(&mut self.prev_qpos, &mut self.qpos);
        read_state(
            &self.model,
            &self.plan,
            &self.w,
            &self.prev_qpos,
            &mut self.qpos,
            &mut self.qvel,
        );
        self.link_pose = link_poses(&self.w);
        self.link_vel = link_velocities(&self.w);
        for b in 0..self.model.bodies.len() {
            let pose = match self.plan.body_link[b] {
                Some(l) => self.link_pose[l] * self.plan.body_in_link[b],
                None => self.plan.body_in_link[b],
            };
            let t = pose.translation.vector;
            self.xpos[b] = [t.x, t.y, t.z];
            self.xquat[b] = quat_wxyz(&pose.rotation);
            self.body_world[b] = pose;
        }
        self.collect_contacts();
    }

    fn collect_contacts(&mut self) {
        self.contacts.clear();
        let colliders = &self.w.world.colliders;
        let bodies = &self.w.world.bodies;
        let pose_of = |h| -> Option<Iso> {
            let c = colliders.get(h)?;
            Some(match (c.parent(), c.position_wrt_parent()) {
                (Some(p), Some(rel)) => from_pose(bodies.get(p)?.position()) * from_pose(rel),
                _ => from_pose(c.position()),
            })
        };
        for pair in self.w.world.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) =
                (colliders.get(pair.collider1), colliders.get(pair.collider2))
            else {
                continue;
            };
            let (g1, g2) = (c1.user_data as usize, c2.user_data as usize);
            if g1 >= self.model.geoms.len() || g2 >= self.model.geoms.len() {
                continue;
            }
            let rule = self.hooks.rules.rule(g1, g2);
            if !rule.allowed {
                continue;
            }
            let (Some(p1), Some(p2)) = (pose_of(pair.collider1), pose_of(pair.collider2)) else {
                continue;
            };
            for m in pair.manifolds() {
                let n = p1.rotation * super::math::from_rv(m.local_n1);
                for pt in &m.points {
                    let a = p1 * Point3::from(super::math::from_rv(pt.local_p1));
                    let b = p2 * Point3::from(super::math::from_rv(pt.local_p2));
                    let dist = (b - a).dot(&n);
                    if dist < rule.margin as f64 + CONTACT_TOUCH_TOLERANCE {
                        let mid = (a.coords + b.coords) * 0.5;
                        self.contacts.push(Contact {
                            geom1: g1,
                            geom2: g2,
                            pos: [mid.x, mid.y, mid.z],
                            normal: [n.x, n.y, n.z],
                            dist,
                            force: pt.data.impulse as f64 / self.pipeline_dt,
                        });
                    }
                }
            }
        }
    }

    /// Generalized forces from the controls (MuJoCo motors).
    fn actuate(&mut self, ctrl: &[f64]) {
        self.qfrc.fill(0.0);
        for (a, act) in self.model.actuators.iter().enumerate() {
            let mut c = ctrl[a];
            if act.ctrllimited {
                c = c.clamp(
                    act.ctrlrange[0].min(act.ctrlrange[1]),
                    act.ctrlrange[1].max(act.ctrlrange[0]),
                );
            }
            // MuJoCo's order: forcerange bounds the actuator force (gain 1) before the gear
            // maps it onto the joint.
            if act.forcelimited {
                c = c.clamp(
                    act.forcerange[0].min(act.forcerange[1]),
                    act.forcerange[1].max(act.forcerange[0]),
                );
            }
            let f = act.gear[0] * c;
            self.act_force[a] = f;
            let dof = self.model.joints[act.joint].dof_adr;
            self.qfrc[dof] += f;
        }
    }

    /// Applies joint forces and fluid forces to the rapier bodies for the next pipeline step.
    fn apply_forces(&mut self) {
        let poses = link_poses(&self.w);
        let World {
            world, link_body, ..
        } = &mut self.w;
        for (li, h) in link_body.iter().enumerate() {
            if matches!(self.plan.links[li].kind, LinkKind::Base) {
                continue;
            }
            if let Some(rb) = world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for (dof, &f) in self.qfrc.iter().enumerate() {
            if f == 0.0 {
                continue;
            }
            let j = self.dof_joint[dof];
            let JointPlace::Axis {
                link, axis, sign, ..
            } = self.plan.joints[j]
            else {
                continue;
            };
            let l = &self.plan.links[link];
            let (Some(parent), LinkKind::Jointed { frame1, .. }) = (l.parent, &l.kind) else {
                continue;
            };
            let jf = poses[parent] * frame1;
            let local = match axis % 3 {
                0 => Vector3::x(),
                1 => Vector3::y(),
                _ => Vector3::z(),
            };
            let a = jf.rotation * local * sign;
            let parent_dynamic = !matches!(self.plan.links[parent].kind, LinkKind::Base);
            if axis >= 3 {
                let t = to_rv(&(a * f));
                if let Some(rb) = world.bodies.get_mut(link_body[link]) {
                    rb.add_torque(t, false);
                }
                if parent_dynamic && let Some(rb) = world.bodies.get_mut(link_body[parent]) {
                    rb.add_torque(-t, false);
                }
            } else {
                let force = to_rv(&(a * f));
                let p = to_rv(&jf.translation.vector);
                if let Some(rb) = world.bodies.get_mut(link_body[link]) {
                    rb.add_force_at_point(force, p, false);
                }
                if parent_dynamic && let Some(rb) = world.bodies.get_mut(link_body[parent]) {
                    rb.add_force_at_point(-force, p, false);
                }
            }
        }
        if !self.fluid.is_empty() {
            let vels = link_velocities(&self.w);
            let wind = vec3(self.model.option.wind);
            let World {
                world, link_body, ..
            } = &mut self.w;
            for fb in &self.fluid {
                let body = &self.model.bodies[fb.body];
                let l = &self.plan.links[fb.link];
                let lp = poses[fb.link];
                let bw = lp * self.plan.body_in_link[fb.body];
                let c = (bw * Point3::from(vec3(body.ipos))).coords;
                let link_com = (lp * Point3::from(l.inertial.com)).coords;
                let v = vels[fb.link];
                let vc = v.lin + v.ang.cross(&(c - link_com));
                let rot: UnitQuaternion<f64> = bw.rotation * unit_quat(body.iquat);
                let vl = rot.inverse() * (vc - wind);
                let wl = rot.inverse() * v.ang;
                let (fl, gl) = force_torque(&self.medium, &fb.half_sizes, &vl, &wl);
                let (fw, gw) = (rot * fl, rot * gl);
                if let Some(rb) = world.bodies.get_mut(link_body[fb.link]) {
                    rb.add_force_at_point(to_rv(&fw), to_rv(&c), false);
                    rb.add_torque(to_rv(&gw), false);
                }
            }
        }
    }

    /// NaN / runaway detection on the state just read.
    fn check(&self) -> Result<(), SimError> {
        let model = &self.model;
        let label = |dof_or_q: usize, is_q: bool| -> String {
            let j = if is_q {
                model
                    .joints
                    .iter()
                    .position(|jt| dof_or_q >= jt.qpos_adr && dof_or_q < jt.qpos_adr + jt.kind.nq())
            } else {
                self.dof_joint.get(dof_or_q).copied()
            };
            match j {
                Some(j) => format!(" ({})", joint_name(model, j)),
                None => String::new(),
            }
        };
        if !self.w.world.quarantine().is_empty() {
            return Err(SimError::NonFinite {
                time: self.time,
                what: "rapier body state (quarantined by rapier)".into(),
            });
        }
        for (i, q) in self.qpos.iter().enumerate() {
            if !q.is_finite() {
                return Err(SimError::NonFinite {
                    time: self.time,
                    what: format!("qpos[{i}]{}", label(i, true)),
                });
            }
        }
        for (i, v) in self.qvel.iter().enumerate() {
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    time: self.time,
                    what: format!("qvel[{i}]{}", label(i, false)),
                });
            }
            if v.abs() > self.options.max_speed {
                return Err(SimError::Runaway {
                    time: self.time,
                    what: format!("|qvel[{i}]|{}", label(i, false)),
                    value: v.abs(),
                    limit: self.options.max_speed,
                });
            }
        }
        for (i, p) in self.link_pose.iter().enumerate() {
            if !p.translation.vector.iter().all(|x| x.is_finite()) {
                return Err(SimError::NonFinite {
                    time: self.time,
                    what: format!("pose of rapier link {i}"),
                });
            }
        }
        Ok(())
    }
}

/// Rejects models the backend cannot simulate, with a specific message.
fn validate_model(model: &Model) -> Result<(), SimError> {
    let unsupported = |what: String| SimError::Unsupported {
        backend: Backend::Rapier,
        what,
    };
    if !(model.option.timestep.is_finite() && model.option.timestep > 0.0) {
        return Err(SimError::InvalidModel(format!(
            "option timestep must be positive, got {}",
            model.option.timestep
        )));
    }
    if model.qpos0.len() != model.nq {
        return Err(SimError::InvalidModel(format!(
            "qpos0 has {} entries but nq = {}",
            model.qpos0.len(),
            model.nq
        )));
    }
    let mut nq = 0;
    let mut nv = 0;
    for (j, jt) in model.joints.iter().enumerate() {
        if jt.qpos_adr != nq || jt.dof_adr != nv || jt.body == 0 || jt.body >= model.bodies.len() {
            return Err(SimError::InvalidModel(format!(
                "{} has inconsistent addresses (qpos {}, dof {}, body {})",
                joint_name(model, j),
                jt.qpos_adr,
                jt.dof_adr,
                jt.body
            )));
        }
        nq += jt.kind.nq();
        nv += jt.kind.nv();
    }
    if nq != model.nq || nv != model.nv || model.actuators.len() != model.nu {
        return Err(SimError::InvalidModel(format!(
            "sizes do not add up: joints give nq {nq}, nv {nv}; model says nq {}, nv {}, nu {} with {} actuators",
            model.nq,
            model.nv,
            model.nu,
            model.actuators.len()
        )));
    }
    for (a, act) in model.actuators.iter().enumerate() {
        let jt = model.joints.get(act.joint).ok_or_else(|| {
            SimError::InvalidModel(format!("actuator {a} drives missing joint {}", act.joint))
        })?;
        if !matches!(jt.kind, JointKind::Hinge | JointKind::Slide) {
            return Err(unsupported(format!(
                "actuator {a} on a {:?} joint ({}): only hinge and slide joints can be actuated",
                jt.kind,
                joint_name(model, act.joint)
            )));
        }
        if !act.gear[0].is_finite() {
            return Err(SimError::InvalidModel(format!(
                "actuator {a} has gear {}",
                act.gear[0]
            )));
        }
    }
    for (g, geom) in model.geoms.iter().enumerate() {
        if geom.body >= model.bodies.len() {
            return Err(SimError::InvalidModel(format!(
                "geom {g} is on missing body {}",
                geom.body
            )));
        }
    }
    Ok(())
}

/// Every degree of freedom must carry inertia (e.g. not a massless leaf body on a hinge).
fn check_mass_matrices(model: &Model, plan: &Plan, w: &mut World) -> Result<(), SimError> {
    for &mbi in &w.multibodies {
        let Some(mb) = w.world.multibody_joints.get_multibody_mut(mbi) else {
            continue;
        };
        let inv = mb.dof_inverse_inertia(&w.world.bodies);
        let ok = mb.inv_augmented_mass().is_invertible()
            && inv.iter().all(|x| x.is_finite() && *x > 0.0);
        if !ok {
            // Name a joint of this multibody for the message.
            let joint = model
                .joints
                .iter()
                .enumerate()
                .find(|(j, _)| match plan.joints[*j] {
                    JointPlace::Axis { link, .. } | JointPlace::Free { link } => {
                        matches!(w.link_dofs[link], LinkDofs::Multibody { mb, .. } if mb == mbi)
                    }
                })
                .map(|(j, _)| joint_name(model, j))
                .unwrap_or_else(|| "a joint".into());
            return Err(SimError::InvalidModel(format!(
                "singular mass matrix in the tree of {joint}: some degree of freedom moves no mass \
                 (a body with zero mass and inertia on a joint, and no armature?)"
            )));
        }
    }
    for (li, l) in plan.links.iter().enumerate() {
        if matches!(w.link_dofs[li], LinkDofs::LoneBody) {
            let ok = l.inertial.mass > 0.0
                && l.inertial.inertia.iter().all(|x| x.is_finite())
                && l.inertial.inertia.diagonal().iter().all(|x| *x > 0.0);
            if !ok {
                return Err(SimError::InvalidModel(format!(
                    "free body `{}` has no mass or inertia",
                    model.bodies[l.owner].name
                )));
            }
        }
    }
    Ok(())
}

impl Simulator for RapierSim {
    fn model(&self) -> &Arc<Model> {
        &self.model
    }

    fn backend(&self) -> Backend {
        Backend::Rapier
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn qpos(&self) -> &[f64] {
        &self.qpos
    }

    fn qvel(&self) -> &[f64] {
        &self.qvel
    }

    fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SimError> {
        if qpos.len() != self.model.nq || qvel.len() != self.model.nv {
            return Err(SimError::BadInput(format!(
                "set_state needs qpos of length {} and qvel of length {}, got {} and {}",
                self.model.nq,
                self.model.nv,
                qpos.len(),
                qvel.len()
            )));
        }
        if let Some(i) = qpos.iter().position(|x| !x.is_finite()) {
            return Err(SimError::BadInput(format!(
                "qpos[{i}] = {} is not finite",
                qpos[i]
            )));
        }
        if let Some(i) = qvel.iter().position(|x| !x.is_finite()) {
            return Err(SimError::BadInput(format!(
                "qvel[{i}] = {} is not finite",
                qvel[i]
            )));
        }
        self.load_state(qpos, qvel)
    }

    fn reset(&mut self) {
        let q0 = self.model.qpos0.clone();
        let v0 = vec![0.0; self.model.nv];
        self.time = 0.0;
        if let Err(e) = self.load_state(&q0, &v0) {
            // The model built once, so rebuilding cannot fail; keep the error visible anyway.
            self.broken = Some(e);
        }
    }

    fn step(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        if ctrl.len() != self.model.nu {
            return Err(SimError::BadInput(format!(
                "step needs {} controls, got {}",
                self.model.nu,
                ctrl.len()
            )));
        }
        if let Some(i) = ctrl.iter().position(|x| !x.is_finite()) {
            return Err(SimError::BadInput(format!(
                "ctrl[{i}] = {} is not finite",
                ctrl[i]
            )));
        }
        self.actuate(ctrl);
        let n = self.config.pipeline_steps(self.model.option.timestep);
        for _ in 0..n {
            self.apply_forces();
            self.w.world.step_with_events(&self.hooks, &());
        }
        self.time += self.model.option.timestep;
        self.refresh();
        if let Err(e) = self.check() {
            self.broken = Some(e.clone());
            return Err(e);
        }
        Ok(())
    }

    fn xpos(&self) -> &[[f64; 3]] {
        &self.xpos
    }

    fn xquat(&self) -> &[[f64; 4]] {
        &self.xquat
    }

    fn com(&self) -> [f64; 3] {
        let mut m = 0.0;
        let mut c = Vector3::zeros();
        for b in 1..self.model.bodies.len() {
            let body = &self.model.bodies[b];
            m += body.mass;
            c += body.mass * (self.body_world[b] * Point3::from(vec3(body.ipos))).coords;
        }
        if m > 0.0 {
            c /= m;
        }
        [c.x, c.y, c.z]
    }

    fn energy(&self) -> Energy {
        let model = &self.model;
        let g = if model.option.disable_gravity {
            Vector3::zeros()
        } else {
            vec3(model.option.gravity)
        };
        let mut potential = 0.0;
        for b in 1..model.bodies.len() {
            let body = &model.bodies[b];
            let c = (self.body_world[b] * Point3::from(vec3(body.ipos))).coords;
            potential -= body.mass * g.dot(&c);
        }
        for jt in &model.joints {
            if matches!(jt.kind, JointKind::Hinge | JointKind::Slide) && jt.stiffness != 0.0 {
                let d = self.qpos[jt.qpos_adr] - jt.springref;
                potential += 0.5 * jt.stiffness * d * d;
            }
        }
        let mut kinetic = 0.0;
        for (li, l) in self.plan.links.iter().enumerate() {
            if l.inertial.mass <= 0.0 || li >= self.link_vel.len() {
                continue;
            }
            let v = self.link_vel[li];
            let r = self.link_pose[li].rotation.to_rotation_matrix();
            let iw = r.matrix() * l.inertial.inertia * r.matrix().transpose();
            kinetic +=
                0.5 * l.inertial.mass * v.lin.norm_squared() + 0.5 * v.ang.dot(&(iw * v.ang));
        }
        for jt in &model.joints {
            for k in 0..jt.kind.nv() {
                let v = self.qvel[jt.dof_adr + k];
                kinetic += 0.5 * jt.armature * v * v;
            }
        }
        Energy { potential, kinetic }
    }

    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    fn actuator_force(&self) -> &[f64] {
        &self.act_force
    }
}
