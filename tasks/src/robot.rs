//! What a task needs to know about a robot, read once from the [`Model`]: which root it has
//! (and whether the task can run it), the graph layout (nodes, parents, depths, joint slots,
//! actuator slots), the joints of the flat observation and the per-body design features.
//!
//! Rules (also in `docs/tasks.md`):
//! * exactly one body is attached to the world; it is the root (node 0) and its joints are the
//!   root joints, which must match the task: planar x–z (slides along ±x and ±z, then a hinge
//!   about ±y) for hopper and gap, planar x–y (slides along ±x and ±y, then a hinge about ±z) for
//!   the swimmer, a single free joint for the ant; slide axes are measured in the world frame;
//! * every other joint is a hinge or a slide, at most [`MAX_ACTUATORS_PER_NODE`] per body;
//! * every actuator drives one of those joints, at most one actuator per joint; the robot has at
//!   least one actuator.

use mjcf::{GeomKind, JointKind, Model};

use crate::spec::{GraphSpec, MAX_ACTUATORS_PER_NODE};

use crate::geometry::{norm, rotate};

/// The root a task requires.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RootKind {
    /// Slides along x and z and a hinge about y (hopper, gap).
    PlanarXZ,
    /// Slides along x and y and a hinge about z (swimmer).
    PlanarXY,
    /// One free joint (ant).
    Free,
}

impl RootKind {
    /// How the requirement reads in error messages and docs.
    pub fn describe(self) -> &'static str {
        match self {
            RootKind::PlanarXZ => {
                "a planar x–z root: slide along x, slide along z, then a hinge about y (any order of the slides)"
            }
            RootKind::PlanarXY => {
                "a planar x–y root: slide along x, slide along y, then a hinge about z (any order of the slides)"
            }
            RootKind::Free => "a free-jointed root (<freejoint/> or <joint type=\"free\"/>)",
        }
    }
}

/// One root degree of freedom of a planar root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootDof {
    /// Joint index.
    pub joint: usize,
    /// qpos address.
    pub qpos_adr: usize,
    /// qvel address.
    pub dof_adr: usize,
    /// +1 if the joint axis points along the positive world axis, −1 if against it.
    pub sign: f64,
}

/// The root's degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RootDofs {
    /// Planar root: `a` slides along x, `b` along the second in-plane axis (z for x–z, y for
    /// x–y), `rot` is the hinge about the normal (y for x–z, z for x–y).
    Planar {
        /// The x slide.
        a: RootDof,
        /// The second slide (z or y).
        b: RootDof,
        /// The hinge.
        rot: RootDof,
    },
    /// Free root.
    Free {
        /// qpos address of the free joint (position, then quaternion).
        qpos_adr: usize,
        /// qvel address (linear velocity in the world frame, then angular in the body frame).
        dof_adr: usize,
    },
}

/// A joint observed in a node's slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotJoint {
    /// Joint index.
    pub joint: usize,
    /// qpos address.
    pub qpos_adr: usize,
    /// qvel address.
    pub dof_adr: usize,
    /// qpos in the reference configuration.
    pub q0: f64,
    /// Gear of its actuator (0 if passive).
    pub gear: f64,
    /// Axis in the body frame.
    pub axis: [f64; 3],
    /// Whether it is a slide (else a hinge).
    pub is_slide: bool,
    /// Whether its range is enforced.
    pub limited: bool,
    /// Its range (rad or m), meaningful when `limited`.
    pub range: [f64; 2],
}

/// Design features of one body: its limb and its share of the mass.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DesignFeatures {
    /// From the body origin to the far end of the body's first geom, in the body frame (m).
    pub limb: [f64; 3],
    /// Radius of the first geom (capsule, cylinder, sphere) or its smallest half-size (m).
    pub radius: f64,
    /// Body mass over the robot's total mass.
    pub mass_frac: f64,
}

/// The robot as a task sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLayout {
    /// Body index of the root (node 0 is body `root_body`; node i is body i + 1).
    pub root_body: usize,
    /// The root's degrees of freedom.
    pub root: RootDofs,
    /// Graph layout (node_dim is filled in by the observation layout).
    pub graph: GraphSpec,
    /// Per node: its hinge/slide joints in slot order.
    pub slots: Vec<Vec<SlotJoint>>,
    /// Non-root hinge/slide joints in joint order (the flat observation's joints).
    pub flat_joints: Vec<SlotJoint>,
    /// Per node: design features.
    pub design: Vec<DesignFeatures>,
    /// Robot geoms that can collide (contype or conaffinity nonzero).
    pub collidable_geoms: Vec<usize>,
}

/// Reads and checks the robot in `model` for a task that needs `root`.
pub fn analyze(model: &Model, root: RootKind) -> Result<RobotLayout, String> {
    let nbody = model.nbody();
    if nbody < 2 {
        return Err("the model has no bodies besides the world".into());
    }
    let world_children: Vec<usize> = (1..nbody)
        .filter(|&b| model.bodies[b].parent == 0)
        .collect();
    if world_children.len() != 1 {
        let names: Vec<&str> = world_children
            .iter()
            .map(|&b| model.bodies[b].name.as_str())
            .collect();
        return Err(format!(
            "a task needs exactly one body attached to the world (the robot's root), found {} ({})",
            names.len(),
            names.join(", ")
        ));
    }
    let root_body = world_children[0];
    if root_body != 1 {
        return Err(format!(
            "the root body must be the first body (index 1), found it at {root_body}"
        ));
    }
    let root_dofs = root_dofs(model, root_body, root)?;

    let n_nodes = nbody - 1;
    let mut parent = Vec::with_capacity(n_nodes);
    let mut depth = Vec::with_capacity(n_nodes);
    for b in 1..nbody {
        let p = model.bodies[b].parent;
        if p == 0 {
            parent.push(None);
            depth.push(0);
        } else {
            if p >= b {
                return Err(format!(
                    "body `{}` comes before its parent (bodies must be in depth-first order)",
                    model.bodies[b].name
                ));
            }
            parent.push(Some(p - 1));
            depth.push(depth[p - 1] + 1);
        }
    }

    let mut gear_of = vec![None::<f64>; model.joints.len()];
    for (i, a) in model.actuators.iter().enumerate() {
        let Some(j) = model.joints.get(a.joint) else {
            return Err(format!(
                "actuator {} drives joint index {} which does not exist",
                label(&a.name, i),
                a.joint
            ));
        };
        if j.body == root_body {
            return Err(format!(
                "actuator {} drives the root joint `{}`; root joints cannot be actuated",
                label(&a.name, i),
                j.name
            ));
        }
        if gear_of[a.joint].is_some() {
            return Err(format!("joint `{}` has more than one actuator", j.name));
        }
        gear_of[a.joint] = Some(a.gear[0]);
    }

    let mut slots: Vec<Vec<SlotJoint>> = vec![Vec::new(); n_nodes];
    let mut flat_joints = Vec::new();
    let mut slot_of_joint = vec![None::<(usize, usize)>; model.joints.len()];
    for (ji, j) in model.joints.iter().enumerate() {
        if j.body == root_body {
            continue;
        }
        let is_slide = match j.kind {
            JointKind::Hinge => false,
            JointKind::Slide => true,
            JointKind::Ball | JointKind::Free => {
                return Err(format!(
                    "joint `{}` is a {} joint; below the root only hinges and slides are supported",
                    j.name,
                    if j.kind == JointKind::Ball {
                        "ball"
                    } else {
                        "free"
                    }
                ));
            }
        };
        let node = j.body - 1;
        if slots[node].len() == MAX_ACTUATORS_PER_NODE {
            return Err(format!(
                "body `{}` has more than {MAX_ACTUATORS_PER_NODE} joints",
                model.bodies[j.body].name
            ));
        }
        let sj = SlotJoint {
            joint: ji,
            qpos_adr: j.qpos_adr,
            dof_adr: j.dof_adr,
            q0: model.qpos0[j.qpos_adr],
            gear: gear_of[ji].unwrap_or(0.0),
            axis: j.axis,
            is_slide,
            limited: j.limited,
            range: j.range,
        };
        slot_of_joint[ji] = Some((node, slots[node].len()));
        slots[node].push(sj);
        flat_joints.push(sj);
    }
    if model.actuators.is_empty() {
        return Err("the robot has no actuators: there is nothing to control".into());
    }
    let actuator_slot = model
        .actuators
        .iter()
        .map(|a| {
            slot_of_joint[a.joint].ok_or_else(|| {
                format!(
                    "actuator on joint `{}` has no slot",
                    model.joints[a.joint].name
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let max_actuators_per_node = {
        let mut count = vec![0usize; n_nodes];
        for &(n, _) in &actuator_slot {
            count[n] += 1;
        }
        count.into_iter().max().unwrap_or(0)
    };

    let total_mass = model.total_mass();
    let design = (1..nbody)
        .map(|b| design_features(model, b, total_mass))
        .collect();
    let collidable_geoms = (0..model.geoms.len())
        .filter(|&g| {
            let geom = &model.geoms[g];
            geom.body != 0 && (geom.contype != 0 || geom.conaffinity != 0)
        })
        .collect();

    Ok(RobotLayout {
        root_body,
        root: root_dofs,
        graph: GraphSpec {
            n_nodes,
            node_dim: 0,
            parent,
            depth,
            max_actuators_per_node,
            actuator_slot,
        },
        slots,
        flat_joints,
        design,
        collidable_geoms,
    })
}

fn label(name: &str, index: usize) -> String {
    if name.is_empty() {
        format!("#{index}")
    } else {
        format!("`{name}`")
    }
}

/// Finds the root joints the task needs, or says what is wrong.
fn root_dofs(model: &Model, root_body: usize, kind: RootKind) -> Result<RootDofs, String> {
    let body = &model.bodies[root_body];
    let joints: Vec<usize> = body.joints.clone();
    let found = || {
        let list: Vec<String> = joints
            .iter()
            .map(|&j| {
                let jt = &model.joints[j];
                format!("{} `{}` axis {:?}", jt.kind.mjcf_name(), jt.name, jt.axis)
            })
            .collect();
        if list.is_empty() {
            "no joints (welded to the world)".to_string()
        } else {
            list.join(", ")
        }
    };
    let wrong = || {
        format!(
            "task needs {}; root body `{}` has {}",
            kind.describe(),
            body.name,
            found()
        )
    };
    match kind {
        RootKind::Free => {
            if joints.len() != 1 || model.joints[joints[0]].kind != JointKind::Free {
                return Err(wrong());
            }
            let j = &model.joints[joints[0]];
            Ok(RootDofs::Free {
                qpos_adr: j.qpos_adr,
                dof_adr: j.dof_adr,
            })
        }
        RootKind::PlanarXZ | RootKind::PlanarXY => {
            if joints.len() != 3 {
                return Err(wrong());
            }
            let (second, normal) = match kind {
                RootKind::PlanarXZ => (2usize, 1usize),
                _ => (1usize, 2usize),
            };
            let hinge = joints[2];
            if model.joints[hinge].kind != JointKind::Hinge
                || joints[..2]
                    .iter()
                    .any(|&j| model.joints[j].kind != JointKind::Slide)
            {
                return Err(format!(
                    "{} (the two slides must come before the hinge)",
                    wrong()
                ));
            }
            let world_axis = |j: usize| rotate(body.quat, model.joints[j].axis);
            let along = |j: usize, axis: usize| -> Option<f64> {
                let a = world_axis(j);
                let n = norm(a);
                if n == 0.0 {
                    return None;
                }
                let c = a[axis] / n;
                (c.abs() > 1.0 - 1e-6).then_some(c.signum())
            };
            let dof = |j: usize, sign: f64| RootDof {
                joint: j,
                qpos_adr: model.joints[j].qpos_adr,
                dof_adr: model.joints[j].dof_adr,
                sign,
            };
            let (s0, s1) = (joints[0], joints[1]);
            let (a, b) = match (
                along(s0, 0),
                along(s1, second),
                along(s1, 0),
                along(s0, second),
            ) {
                (Some(sa), Some(sb), _, _) => (dof(s0, sa), dof(s1, sb)),
                (_, _, Some(sa), Some(sb)) => (dof(s1, sa), dof(s0, sb)),
                _ => return Err(wrong()),
            };
            let Some(sr) = along(hinge, normal) else {
                return Err(wrong());
            };
            Ok(RootDofs::Planar {
                a,
                b,
                rot: dof(hinge, sr),
            })
        }
    }
}

/// The limb of body `b`: its first geom's far end, radius and the body's mass share.
fn design_features(model: &Model, b: usize, total_mass: f64) -> DesignFeatures {
    let body = &model.bodies[b];
    let mass_frac = if total_mass > 0.0 {
        body.mass / total_mass
    } else {
        0.0
    };
    let Some(&g) = body.geoms.first() else {
        return DesignFeatures {
            mass_frac,
            ..DesignFeatures::default()
        };
    };
    let geom = &model.geoms[g];
    let (limb, radius) = match geom.kind {
        GeomKind::Capsule | GeomKind::Cylinder => {
            let half = rotate(geom.quat, [0.0, 0.0, geom.size[1]]);
            let p = geom.pos;
            let e1 = [p[0] + half[0], p[1] + half[1], p[2] + half[2]];
            let e2 = [p[0] - half[0], p[1] - half[1], p[2] - half[2]];
            (if norm(e1) >= norm(e2) { e1 } else { e2 }, geom.size[0])
        }
        GeomKind::Sphere => (geom.pos, geom.size[0]),
        GeomKind::Box | GeomKind::Ellipsoid => (
            geom.pos,
            geom.size.iter().copied().fold(f64::INFINITY, f64::min),
        ),
        GeomKind::Plane | GeomKind::HField => ([0.0; 3], 0.0),
    };
    DesignFeatures {
        limb,
        radius,
        mass_frac,
    }
}
