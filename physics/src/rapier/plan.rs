//! How an MJCF body tree becomes rapier multibody links (backend-internal, rapier-free data).
//!
//! Rules:
//! * A body without joints is welded to its parent: it becomes part of the parent's link (its
//!   mass and inertia are merged in, its geoms are attached to the link), or static when the
//!   parent is the world (or itself welded to the world).
//! * A body with a free joint becomes the root link of its own multibody. Its link frame sits
//!   at the link's centre of mass, because rapier integrates a free root's translation with the
//!   centre-of-mass velocity.
//! * A body with hinge/slide joints gets one rapier link with one generic joint when the
//!   chain fits one (mutually orthogonal slides first, then at most one hinge whose axis is
//!   parallel or orthogonal to each slide: hopper `rootx/rootz/rooty`, swimmer `x/y/rot`, every
//!   single hinge or slide). Any other chain gets one massless intermediate link per extra
//!   joint, each with a single-axis joint, which is exactly MuJoCo's sequential composition.
//! * A jointed body whose parent is static hangs from a fixed base link of its own (one
//!   multibody per top-level body).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use mjcf::{JointKind, Model};

use super::math::{
    Iso, any_perpendicular, iso, rotate_inertia, rotation_from_columns, translation, vec3,
};
use crate::sim::{Backend, SimError};

/// Tolerance for "parallel" / "orthogonal" axis tests.
const AXIS_EPS: f64 = 1e-9;

/// Mass properties of a link in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Inertial {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass (link frame).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass (link frame).
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    fn zero() -> Self {
        Inertial {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }
}

/// One rapier joint axis driven by one MuJoCo hinge/slide joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisUse {
    /// MuJoCo joint index.
    pub joint: usize,
    /// rapier spatial axis 0..6 (0..3 linear, 3..6 angular) of the link's joint frame.
    pub axis: usize,
    /// +1 or −1: MuJoCo coordinate = sign · rapier coordinate (+ ref).
    pub sign: f64,
}

/// How a link is attached to its parent.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LinkKind {
    /// A fixed multibody root at the world origin (no DoF, no mass, no collider).
    Base,
    /// A free-floating multibody root (6 DoF).
    FreeRoot {
        /// The MuJoCo free joint.
        joint: usize,
    },
    /// A generic joint to `parent` with the listed free axes.
    Jointed {
        /// Joint frame in the parent link frame.
        frame1: Iso,
        /// Joint frame in this link's frame.
        frame2: Iso,
        /// The free axes, in increasing rapier axis order.
        axes: Vec<AxisUse>,
    },
}

/// One rapier link.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LinkPlan {
    /// MuJoCo body whose frame (up to `link_in_owner`) this link follows.
    pub owner: usize,
    /// Parent link (`None` for multibody roots).
    pub parent: Option<usize>,
    /// Which multibody (tree) this link belongs to.
    pub tree: usize,
    /// Attachment.
    pub kind: LinkKind,
    /// Merged mass properties (zero for bases and intermediate links).
    pub inertial: Inertial,
    /// Pose of the link frame in the owner body frame at the reference configuration.
    pub link_in_owner: Iso,
}

/// Where a MuJoCo joint lives in rapier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum JointPlace {
    /// The free root link.
    Free {
        /// Link index.
        link: usize,
    },
    /// One axis of a link's generic joint.
    Axis {
        /// Link index.
        link: usize,
        /// rapier spatial axis 0..6.
        axis: usize,
        /// Index of this axis among the link's free axes (its generalized velocity slot).
        local_dof: usize,
        /// MuJoCo = sign · rapier.
        sign: f64,
    },
}

/// The whole mapping.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Plan {
    /// rapier links, parents before children.
    pub links: Vec<LinkPlan>,
    /// Number of multibodies.
    pub ntree: usize,
    /// Link of each MuJoCo body (`None` = static: the world or welded to it).
    pub body_link: Vec<Option<usize>>,
    /// Pose of each MuJoCo body frame in its link frame (world frame for static bodies).
    pub body_in_link: Vec<Iso>,
    /// Placement of each MuJoCo joint.
    pub joints: Vec<JointPlace>,
}

fn unsupported(what: String) -> SimError {
    SimError::Unsupported {
        backend: Backend::Rapier,
        what,
    }
}

fn joint_label(model: &Model, j: usize) -> String {
    let name = &model.joints[j].name;
    if name.is_empty() {
        format!("joint {j}")
    } else {
        format!("joint `{name}`")
    }
}

fn body_label(model: &Model, b: usize) -> String {
    let name = &model.bodies[b].name;
    if name.is_empty() {
        format!("body {b}")
    } else {
        format!("body `{name}`")
    }
}

/// A generic-joint frame for a chain of hinge/slide joints on one body, if one exists.
struct GenericFrame {
    /// Joint frame in the body frame.
    frame: Iso,
    /// (joint, rapier axis, sign), in joint order.
    axes: Vec<AxisUse>,
}

fn generic_frame(model: &Model, joints: &[usize]) -> Option<GenericFrame> {
    let hinges: Vec<usize> = joints
        .iter()
        .copied()
        .filter(|&j| model.joints[j].kind == JointKind::Hinge)
        .collect();
    if hinges.len() > 1 || joints.len() > 4 {
        return None;
    }
    if let Some(&h) = hinges.first()
        && joints.last() != Some(&h)
    {
        return None;
    }
    let mut cols: Vec<Vector3<f64>> = Vec::new();
    // (joint, column, sign, is_hinge)
    let mut assign: Vec<(usize, usize, f64, bool)> = Vec::new();
    for &j in joints {
        let jt = &model.joints[j];
        let a = vec3(jt.axis);
        if a.norm() < 1e-12 || !a.norm().is_finite() {
            return None;
        }
        let a = a.normalize();
        let hinge = jt.kind == JointKind::Hinge;
        let mut found = None;
        for (ci, c) in cols.iter().enumerate() {
            let d = a.dot(c);
            if (d.abs() - 1.0).abs() < AXIS_EPS {
                found = Some((ci, d.signum()));
            } else if d.abs() > AXIS_EPS {
                return None; // neither parallel nor orthogonal
            }
        }
        match found {
            // Two parallel slides are redundant; a hinge may share a slide's direction.
            Some(_) if !hinge => return None,
            Some((ci, s)) => assign.push((j, ci, s, hinge)),
            None => {
                cols.push(a);
                assign.push((j, cols.len() - 1, 1.0, hinge));
            }
        }
    }
    let given = cols.len();
    if cols.len() == 1 {
        let p = any_perpendicular(&cols[0]);
        cols.push(p);
    }
    if cols.len() == 2 {
        let c = cols[0].cross(&cols[1]).normalize();
        cols.push(c);
    }
    let mut basis = [cols[0], cols[1], cols[2]];
    if basis[0].cross(&basis[1]).dot(&basis[2]) < 0.0 {
        // Left-handed: flip the last column (a completion column if there is one).
        basis[2] = -basis[2];
        if given == 3 {
            for a in assign.iter_mut() {
                if a.1 == 2 {
                    a.2 = -a.2;
                }
            }
        }
    }
    let rot = rotation_from_columns(&basis);
    let anchor = hinges
        .first()
        .map(|&h| vec3(model.joints[h].pos))
        .unwrap_or_else(Vector3::zeros);
    let mut axes: Vec<AxisUse> = assign
        .into_iter()
        .map(|(joint, col, sign, hinge)| AxisUse {
            joint,
            axis: if hinge { 3 + col } else { col },
            sign,
        })
        .collect();
    axes.sort_by_key(|a| a.axis);
    Some(GenericFrame {
        frame: translation(anchor) * Iso::from_parts(Default::default(), rot),
        axes,
    })
}

/// Builds the plan for a model.
pub(crate) fn plan(model: &Model) -> Result<Plan, SimError> {
    let nbody = model.bodies.len();
    if nbody == 0 {
        return Err(SimError::InvalidModel("the model has no world body".into()));
    }
    // Pass 1: weld groups. group[b] = the jointed body (or 0 = static) whose link b rides on;
    // body_in_owner[b] = pose of b in that body's frame (world frame for static bodies).
    let mut group = vec![0usize; nbody];
    let mut body_in_owner = vec![Iso::identity(); nbody];
    for b in 1..nbody {
        let body = &model.bodies[b];
        let p = body.parent;
        if p >= b {
            return Err(SimError::InvalidModel(format!(
                "{} has parent {p}, which does not precede it",
                body_label(model, b)
            )));
        }
        let rel = iso(body.pos, body.quat);
        if body.joints.is_empty() {
            group[b] = group[p];
            body_in_owner[b] = body_in_owner[p] * rel;
        } else {
            group[b] = b;
            body_in_owner[b] = Iso::identity();
        }
        for &j in &body.joints {
            let jt = model.joints.get(j).ok_or_else(|| {
                SimError::InvalidModel(format!("{} lists missing joint {j}", body_label(model, b)))
            })?;
            match jt.kind {
                JointKind::Ball => {
                    return Err(unsupported(format!(
                        "ball joint ({}): the rapier backend simulates free, hinge and slide joints",
                        joint_label(model, j)
                    )));
                }
                JointKind::Free => {
                    if body.joints.len() != 1 {
                        return Err(SimError::InvalidModel(format!(
                            "{} combines a free joint with other joints",
                            body_label(model, b)
                        )));
                    }
                    if group[p] != 0 {
                        return Err(SimError::InvalidModel(format!(
                            "free {} is on {}, which is not a top-level body",
                            joint_label(model, j),
                            body_label(model, b)
                        )));
                    }
                }
                JointKind::Hinge | JointKind::Slide => {}
            }
        }
    }
    // Pass 2: merged mass properties per group, in the owner body frame.
    let mut group_inertial = vec![Inertial::zero(); nbody];
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); nbody];
    for b in 1..nbody {
        members[group[b]].push(b);
    }
    for (g, list) in members.iter().enumerate() {
        if g == 0 {
            continue;
        }
        group_inertial[g] = merge_inertials(model, list, &body_in_owner)?;
    }
    // Pass 3: links.
    let mut links: Vec<LinkPlan> = Vec::new();
    let mut body_link: Vec<Option<usize>> = vec![None; nbody];
    let mut body_in_link = vec![Iso::identity(); nbody];
    let mut joints = vec![JointPlace::Free { link: 0 }; model.joints.len()];
    let mut ntree = 0usize;
    for b in 1..nbody {
        let body = &model.bodies[b];
        let p = body.parent;
        if group[b] != b {
            // Welded: rides on its group's link (or is static).
            body_link[b] = body_link[p];
            body_in_link[b] = body_in_link[p] * iso(body.pos, body.quat);
            continue;
        }
        let inertial = group_inertial[b].clone();
        let parent_link = body_link[p];
        // Pose of b's reference frame in the parent link frame (world frame if static).
        let b_in_parent_link = body_in_link[p] * iso(body.pos, body.quat);
        let first = body.joints[0];
        if model.joints[first].kind == JointKind::Free {
            // Free root: link frame at the COM, same orientation as the body.
            let shift = translation(inertial.com);
            let li = links.len();
            links.push(LinkPlan {
                owner: b,
                parent: None,
                tree: ntree,
                kind: LinkKind::FreeRoot { joint: first },
                inertial: Inertial {
                    mass: inertial.mass,
                    com: Vector3::zeros(),
                    inertia: inertial.inertia,
                },
                link_in_owner: shift,
            });
            ntree += 1;
            joints[first] = JointPlace::Free { link: li };
            body_link[b] = Some(li);
            body_in_link[b] = shift.inverse();
            continue;
        }
        // Hinge/slide chain: parent link, or a new fixed base.
        let (mut prev, tree) = match parent_link {
            Some(l) => (l, links[l].tree),
            None => {
                let li = links.len();
                links.push(LinkPlan {
                    owner: 0,
                    parent: None,
                    tree: ntree,
                    kind: LinkKind::Base,
                    inertial: Inertial::zero(),
                    link_in_owner: Iso::identity(),
                });
                ntree += 1;
                (li, ntree - 1)
            }
        };
        let segments: Vec<(GenericFrame, bool)> = match generic_frame(model, &body.joints) {
            Some(g) => vec![(g, true)],
            None => {
                let mut v = Vec::new();
                for &j in &body.joints {
                    let g = generic_frame(model, &[j]).ok_or_else(|| {
                        SimError::InvalidModel(format!("{} has a zero axis", joint_label(model, j)))
                    })?;
                    v.push((g, false));
                }
                v
            }
        };
        let nseg = segments.len();
        for (si, (seg, _)) in segments.into_iter().enumerate() {
            let last = si + 1 == nseg;
            let frame1 = if si == 0 {
                b_in_parent_link * seg.frame
            } else {
                seg.frame
            };
            let li = links.len();
            for (k, a) in seg.axes.iter().enumerate() {
                joints[a.joint] = JointPlace::Axis {
                    link: li,
                    axis: a.axis,
                    local_dof: k,
                    sign: a.sign,
                };
            }
            links.push(LinkPlan {
                owner: b,
                parent: Some(prev),
                tree,
                kind: LinkKind::Jointed {
                    frame1,
                    frame2: seg.frame,
                    axes: seg.axes,
                },
                inertial: if last {
                    inertial.clone()
                } else {
                    Inertial::zero()
                },
                link_in_owner: Iso::identity(),
            });
            prev = li;
        }
        body_link[b] = Some(prev);
        body_in_link[b] = Iso::identity();
    }
    Ok(Plan {
        links,
        ntree,
        body_link,
        body_in_link,
        joints,
    })
}

/// Mass, COM and inertia of a weld group in its owner frame.
fn merge_inertials(
    model: &Model,
    list: &[usize],
    body_in_owner: &[Iso],
) -> Result<Inertial, SimError> {
    let mut mass = 0.0;
    let mut moment = Vector3::zeros();
    for &b in list {
        let body = &model.bodies[b];
        if !(body.mass >= 0.0 && body.mass.is_finite()) {
            return Err(SimError::InvalidModel(format!(
                "{} has mass {}",
                body_label(model, b),
                body.mass
            )));
        }
        mass += body.mass;
        moment += body.mass * (body_in_owner[b] * nalgebra::Point3::from(vec3(body.ipos))).coords;
    }
    let com = if mass > 0.0 {
        moment / mass
    } else {
        Vector3::zeros()
    };
    let mut inertia = Matrix3::zeros();
    for &b in list {
        let body = &model.bodies[b];
        let diag = vec3(body.inertia);
        if diag.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(SimError::InvalidModel(format!(
                "{} has inertia {:?}",
                body_label(model, b),
                body.inertia
            )));
        }
        let rot: UnitQuaternion<f64> =
            body_in_owner[b].rotation * super::math::unit_quat(body.iquat);
        let c = (body_in_owner[b] * nalgebra::Point3::from(vec3(body.ipos))).coords;
        let d = c - com;
        inertia += rotate_inertia(&rot, &diag)
            + body.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
    }
    Ok(Inertial { mass, com, inertia })
}
