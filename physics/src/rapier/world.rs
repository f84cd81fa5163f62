//! Builds the rapier world (bodies, colliders, multibody joints, solver settings) from a
//! [`Plan`], and knows where each link's degrees of freedom live.

use nalgebra::{SymmetricEigen, UnitQuaternion, Vector3};
use rapier3d::prelude::{
    ActiveHooks, CoefficientCombineRule, ColliderBuilder, GenericJointBuilder, JointAxesMask,
    MassProperties, MultibodyIndex, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
    SpringCoefficients,
};

use mjcf::{JointKind, Model};

use super::RapierConfig;
use super::hooks::ContactRules;
use super::limits::{joint_axis, limit_softness};
use super::math::{Iso, rotation_from_columns, to_pose, to_rrot, to_rv};
use super::plan::{AxisUse, Inertial, LinkKind, Plan};
use super::shapes::geom_shape;
use crate::sim::SimError;

/// Where a link's generalized velocities live.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LinkDofs {
    /// A fixed base (no DoF).
    Fixed,
    /// A free body that is not part of any multibody (a lone free root): its rigid-body
    /// velocity is the state.
    LoneBody,
    /// A multibody link: `offset` is its first slot in the multibody's generalized vectors.
    Multibody {
        /// Which multibody.
        mb: MultibodyIndex,
        /// Link id inside it.
        id: usize,
        /// First generalized-velocity slot.
        offset: usize,
    },
}

/// The rapier side of one simulation.
pub(crate) struct World {
    /// Bodies, colliders, joints, pipeline and parameters.
    pub world: PhysicsWorld,
    /// Rigid body of each plan link.
    pub link_body: Vec<RigidBodyHandle>,
    /// DoF location of each plan link.
    pub link_dofs: Vec<LinkDofs>,
    /// Multibodies, one per tree that has at least one joint (dedup of `link_dofs`).
    pub multibodies: Vec<MultibodyIndex>,
}

fn axis_mask(i: usize) -> JointAxesMask {
    match i {
        0 => JointAxesMask::LIN_X,
        1 => JointAxesMask::LIN_Y,
        2 => JointAxesMask::LIN_Z,
        3 => JointAxesMask::ANG_X,
        4 => JointAxesMask::ANG_Y,
        _ => JointAxesMask::ANG_Z,
    }
}

/// rapier mass properties of an inertial (principal axes from an f64 eigen-decomposition).
fn mass_properties(i: &Inertial) -> MassProperties {
    if i.mass <= 0.0 {
        return MassProperties::with_principal_inertia_frame(
            rapier3d::math::Vector::ZERO,
            0.0,
            rapier3d::math::Vector::ZERO,
            rapier3d::math::Rotation::IDENTITY,
        );
    }
    let sym = (i.inertia + i.inertia.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let mut cols = [
        eig.eigenvectors.column(0).into_owned(),
        eig.eigenvectors.column(1).into_owned(),
        eig.eigenvectors.column(2).into_owned(),
    ];
    if cols[0].cross(&cols[1]).dot(&cols[2]) < 0.0 {
        cols[2] = -cols[2];
    }
    let rot: UnitQuaternion<f64> = rotation_from_columns(&cols);
    let principal = Vector3::new(
        eig.eigenvalues[0].max(0.0),
        eig.eigenvalues[1].max(0.0),
        eig.eigenvalues[2].max(0.0),
    );
    MassProperties::with_principal_inertia_frame(
        to_rv(&i.com),
        i.mass as f32,
        to_rv(&principal),
        to_rrot(&rot),
    )
}

/// World pose of every link at the reference configuration (all joint coordinates zero).
pub(crate) fn reference_link_poses(model: &Model, plan: &Plan) -> Vec<Iso> {
    // World pose of every body at the reference configuration.
    let mut body_world = vec![Iso::identity(); model.bodies.len()];
    for b in 1..model.bodies.len() {
        let body = &model.bodies[b];
        body_world[b] = body_world[body.parent] * super::math::iso(body.pos, body.quat);
    }
    plan.links
        .iter()
        .map(|l| match l.kind {
            LinkKind::Base => Iso::identity(),
            _ => body_world[l.owner] * l.link_in_owner,
        })
        .collect()
}

impl World {
    /// Builds the world with every joint at its reference configuration (free roots at their
    /// model pose) and zero velocity.
    pub(crate) fn new(
        model: &Model,
        plan: &Plan,
        rules: &ContactRules,
        config: &RapierConfig,
    ) -> Result<World, SimError> {
        let mut world = physics_world(model, rules, config);
        let link_body = insert_link_bodies(&mut world, model, plan);
        if !model.option.disable_contact {
            insert_colliders(&mut world, model, plan, rules, &link_body)?;
        }
        insert_multibody_joints(&mut world, model, plan, config, &link_body)?;
        let (link_dofs, multibodies) = locate_link_dofs(&mut world, plan, &link_body)?;
        set_dof_parameters(&mut world, model, plan, &link_dofs, &multibodies);
        Ok(World {
            world,
            link_body,
            link_dofs,
            multibodies,
        })
    }
}

/// An empty rapier world with the model's gravity and the configured solver settings.
fn physics_world(model: &Model, rules: &ContactRules, config: &RapierConfig) -> PhysicsWorld {
    let opt = &model.option;
    let mut world = PhysicsWorld::new();
    world.gravity = if opt.disable_gravity {
        rapier3d::math::Vector::ZERO
    } else {
        to_rv(&super::math::vec3(opt.gravity))
    };
    let ip = &mut world.integration_parameters;
    ip.dt = (opt.timestep / config.pipeline_steps(opt.timestep) as f64) as f32;
    ip.num_solver_iterations = config.substeps(opt.timestep);
    ip.num_internal_pgs_iterations = config.pgs_iterations.max(1);
    ip.num_internal_stabilization_iterations = config.stabilization_iterations;
    ip.max_ccd_substeps = 0;
    ip.normalized_prediction_distance = (0.02f32).max(2.0 * rules.max_margin() + 0.01);
    if let Some(f) = config.contact_frequency {
        ip.contact_softness =
            SpringCoefficients::new(f as f32, config.contact_damping_ratio as f32);
        ip.static_contact_softness = ip.contact_softness;
    }
    world
}

/// Inserts one rigid body per plan link at its reference pose; returns their handles.
fn insert_link_bodies(
    world: &mut PhysicsWorld,
    model: &Model,
    plan: &Plan,
) -> Vec<RigidBodyHandle> {
    let ref_poses = reference_link_poses(model, plan);
    let mut link_body = Vec::with_capacity(plan.links.len());
    for (li, link) in plan.links.iter().enumerate() {
        let builder = match link.kind {
            LinkKind::Base => RigidBodyBuilder::fixed(),
            _ => RigidBodyBuilder::dynamic()
                .additional_mass_properties(mass_properties(&link.inertial))
                .can_sleep(false),
        };
        let mut builder = builder.pose(to_pose(&ref_poses[li]));
        if !matches!(link.kind, LinkKind::Base) {
            let gc = link_gravcomp(model, plan, li);
            if gc != 0.0 {
                builder = builder.gravity_scale((1.0 - gc) as f32);
            }
        }
        link_body.push(world.bodies.insert(builder.build()));
    }
    link_body
}

/// Inserts a collider for every geom that can collide, attached to its link's body (or to
/// the world for geoms of the world body).
fn insert_colliders(
    world: &mut PhysicsWorld,
    model: &Model,
    plan: &Plan,
    rules: &ContactRules,
    link_body: &[RigidBodyHandle],
) -> Result<(), SimError> {
    for (g, geom) in model.geoms.iter().enumerate() {
        if !rules.geom_collides(g) {
            continue;
        }
        let gs = geom_shape(model, g)?;
        let geom_pose = super::math::iso(geom.pos, geom.quat) * gs.in_geom;
        let pose = plan.body_in_link[geom.body] * geom_pose;
        let collider = ColliderBuilder::new(gs.shape)
            .position(to_pose(&pose))
            .density(0.0)
            .friction(geom.friction[0] as f32)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .restitution(0.0)
            .user_data(g as u128)
            .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS | ActiveHooks::MODIFY_SOLVER_CONTACTS)
            .build();
        match plan.body_link[geom.body] {
            Some(l) => {
                world
                    .colliders
                    .insert_with_parent(collider, link_body[l], &mut world.bodies);
            }
            None => {
                world.colliders.insert(collider);
            }
        }
    }
    Ok(())
}

/// Joins every jointed link to its parent with a multibody joint that frees its axes.
fn insert_multibody_joints(
    world: &mut PhysicsWorld,
    model: &Model,
    plan: &Plan,
    config: &RapierConfig,
    link_body: &[RigidBodyHandle],
) -> Result<(), SimError> {
    for (li, link) in plan.links.iter().enumerate() {
        let LinkKind::Jointed {
            frame1,
            frame2,
            axes,
        } = &link.kind
        else {
            continue;
        };
        let parent = link.parent.ok_or_else(|| {
            SimError::InvalidModel("internal: jointed link without parent".into())
        })?;
        let mut free = JointAxesMask::empty();
        for a in axes {
            free |= axis_mask(a.axis);
        }
        let mut b = GenericJointBuilder::new(JointAxesMask::all() - free)
            .local_frame1(to_pose(frame1))
            .local_frame2(to_pose(frame2))
            .contacts_enabled(false);
        if !model.option.disable_limit {
            b = with_joint_limits(b, model, config, axes);
        }
        world
            .multibody_joints
            .insert(link_body[parent], link_body[li], b.build(), true)
            .ok_or_else(|| {
                SimError::InvalidModel("internal: rapier rejected a multibody joint".into())
            })?;
    }
    Ok(())
}

/// Adds the limits of the limited joints on `axes` (and the first one's softness) to `b`.
fn with_joint_limits(
    mut b: GenericJointBuilder,
    model: &Model,
    config: &RapierConfig,
    axes: &[AxisUse],
) -> GenericJointBuilder {
    let mut softened = false;
    for a in axes {
        let jt = &model.joints[a.joint];
        if jt.limited {
            if !softened {
                // One softness per rapier joint: the first limited axis's.
                b = b.softness(limit_softness(
                    jt.solref_limit,
                    jt.solimp_limit,
                    model.option.timestep,
                    config.limit_frequency_scale,
                ));
                softened = true;
            }
            let lo = jt.range[0] - jt.reference;
            let hi = jt.range[1] - jt.reference;
            let (lo, hi) = if a.sign > 0.0 { (lo, hi) } else { (-hi, -lo) };
            b = b.limits(joint_axis(a.axis), [lo as f32, hi as f32]);
        }
    }
    b
}

/// Resolves fixed roots (rapier counts a fixed root as 6 DoF until its first kinematics
/// pass), then locates every link's DoFs; returns them and the multibodies.
fn locate_link_dofs(
    world: &mut PhysicsWorld,
    plan: &Plan,
    link_body: &[RigidBodyHandle],
) -> Result<(Vec<LinkDofs>, Vec<MultibodyIndex>), SimError> {
    let mut link_dofs = vec![LinkDofs::Fixed; plan.links.len()];
    let mut multibodies: Vec<MultibodyIndex> = Vec::new();
    for (li, link) in plan.links.iter().enumerate() {
        let Some(id) = world
            .multibody_joints
            .rigid_body_link(link_body[li])
            .copied()
        else {
            link_dofs[li] = match link.kind {
                LinkKind::FreeRoot { .. } => LinkDofs::LoneBody,
                _ => LinkDofs::Fixed,
            };
            continue;
        };
        if !multibodies.contains(&id.multibody) {
            multibodies.push(id.multibody);
            if let Some(mb) = world.multibody_joints.get_multibody_mut(id.multibody) {
                mb.forward_kinematics(&world.bodies, true);
            }
        }
        let mb = world
            .multibody_joints
            .get_multibody(id.multibody)
            .ok_or_else(|| SimError::InvalidModel("internal: missing multibody".into()))?;
        let offset: usize = mb.links().take(id.id).map(|l| l.joint().ndofs()).sum();
        link_dofs[li] = LinkDofs::Multibody {
            mb: id.multibody,
            id: id.id,
            offset,
        };
    }
    Ok((link_dofs, multibodies))
}

/// Per-DoF damping, armature, friction loss and springs (rapier's 0.1 default damping
/// on angular DoFs is overwritten with MuJoCo's values, 0 when unset).
fn set_dof_parameters(
    world: &mut PhysicsWorld,
    model: &Model,
    plan: &Plan,
    link_dofs: &[LinkDofs],
    multibodies: &[MultibodyIndex],
) {
    for &mbi in multibodies {
        if let Some(mb) = world.multibody_joints.get_multibody_mut(mbi) {
            mb.damping_mut().fill(0.0);
            mb.armature_mut().fill(0.0);
            mb.frictions_mut().fill(0.0);
        }
    }
    for (j, jt) in model.joints.iter().enumerate() {
        let place = plan.joints[j];
        let (link, slots): (usize, Vec<(usize, usize)>) = match place {
            super::plan::JointPlace::Free { link } => (link, (0..6).map(|k| (k, k)).collect()),
            super::plan::JointPlace::Axis {
                link,
                axis,
                local_dof,
                ..
            } => (link, vec![(local_dof, axis)]),
        };
        let LinkDofs::Multibody { mb, id, offset } = link_dofs[link] else {
            continue;
        };
        let Some(m) = world.multibody_joints.get_multibody_mut(mb) else {
            continue;
        };
        for &(local, _) in &slots {
            m.damping_mut()[offset + local] = jt.damping as f32;
            m.armature_mut()[offset + local] = jt.armature as f32;
            m.frictions_mut()[offset + local] = jt.frictionloss as f32;
        }
        if let super::plan::JointPlace::Axis { axis, sign, .. } = place
            && jt.stiffness != 0.0
            && matches!(jt.kind, JointKind::Hinge | JointKind::Slide)
            && let Some(l) = m.link_mut(id)
        {
            let rest = sign * (jt.springref - jt.reference);
            l.joint.set_spring(axis, jt.stiffness as f32, rest as f32);
        }
    }
}

/// Mass-weighted gravity compensation of the bodies merged into link `li`.
fn link_gravcomp(model: &Model, plan: &Plan, li: usize) -> f64 {
    let mut m = 0.0;
    let mut mg = 0.0;
    for (b, l) in plan.body_link.iter().enumerate() {
        if *l == Some(li) {
            m += model.bodies[b].mass;
            mg += model.bodies[b].mass * model.bodies[b].gravcomp;
        }
    }
    if m > 0.0 { mg / m } else { 0.0 }
}
