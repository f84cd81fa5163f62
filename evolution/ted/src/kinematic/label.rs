//! Node labels of the kinematic tree ([`BodyLabel`], [`JointLabel`]) and how they are read
//! from an [`mjcf::Model`].
//!
//! One node per body. Its *limb* is the MJCF crate's limb view ([`mjcf::tree::limb`]): its
//! first capsule or cylinder geom, else its first geom; shape; length (capsule/cylinder: the
//! segment `2·size[1]`, caps excluded; box/ellipsoid `2·size[2]`; sphere 0); radius
//! (`size[0]`; box/ellipsoid the larger of `size[0]`, `size[1]`); direction (from the
//! `fromto` start to its end, i.e. the geom's −z axis; none for spheres); where it attaches
//! (the body's position in its parent's frame, world-aligned). Its *joints* (the
//! edge from the parent, Θ in the paper) carry type, axis, range and the summed motor gear.
//!
//! Directions and axes are expressed in the world frame of the reference pose (each body's
//! orientation composed from the root), so "the leg points down" means the same in every
//! robot whatever local frames the XML uses. A joint axis and its negation describe the same
//! joint with a mirrored range: axes are flipped so their first non-zero component is
//! positive, and the range with them.
//!
//! Continuous values are quantized (1 mm, 1 mrad, 0.001 for unit-vector components, 0.1 for
//! gear) before labels are compared or sorted, so the canonical sibling order is stable
//! under rounding noise; the costs use the quantized values.

use mjcf::{GeomKind, JointKind, Model};

use crate::error::KinematicError;

/// Length quantum (m).
pub const LENGTH_QUANTUM: f64 = 1e-3;
/// Angle quantum (rad).
pub const ANGLE_QUANTUM: f64 = 1e-3;
/// Quantum of unit-vector components.
pub const UNIT_QUANTUM: f64 = 1e-3;
/// Gear quantum.
pub const GEAR_QUANTUM: f64 = 0.1;

/// Limb shape of a body (its limb geom's type), `None` for a body without geoms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Shape {
    /// No geom.
    None,
    /// Sphere.
    Sphere,
    /// Capsule.
    Capsule,
    /// Cylinder.
    Cylinder,
    /// Box.
    Box,
    /// Ellipsoid.
    Ellipsoid,
    /// Plane or height field attached to a body.
    Other,
}

/// Joint type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Kind {
    /// Hinge (1 rotational DoF).
    Hinge,
    /// Slide (1 translational DoF).
    Slide,
    /// Ball (3 rotational DoF).
    Ball,
    /// Free (6 DoF).
    Free,
}

/// The quantized description of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct JointLabel {
    /// Type.
    pub kind: Kind,
    /// Unit axis in the world frame, in units of [`UNIT_QUANTUM`], sign-normalised (zero for
    /// ball and free joints).
    pub axis: [i32; 3],
    /// Range in units of [`ANGLE_QUANTUM`] (hinge) or [`LENGTH_QUANTUM`] (slide); `None` when
    /// unlimited (and for ball and free joints).
    pub range: Option<[i64; 2]>,
    /// Σ |gear| of the motors on the joint, in units of [`GEAR_QUANTUM`] (0 = passive).
    pub gear: i64,
}

/// The quantized description of one body: the label of a kinematic-tree node. Ordered
/// (for the canonical sibling order) by shape, joints, length, radius, direction, offset.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct BodyLabel {
    /// Limb shape.
    pub shape: Shape,
    /// Joints, sorted.
    pub joints: Vec<JointLabel>,
    /// Limb length in units of [`LENGTH_QUANTUM`].
    pub length: i64,
    /// Limb radius in units of [`LENGTH_QUANTUM`].
    pub radius: i64,
    /// Limb direction (world frame) in units of [`UNIT_QUANTUM`]; zero when it has none.
    pub direction: [i32; 3],
    /// Attachment: the body's position in its parent's frame, rotated into the world frame,
    /// in units of [`LENGTH_QUANTUM`].
    pub offset: [i64; 3],
}

impl BodyLabel {
    /// The label of a virtual root that joins several top-level bodies.
    pub fn world() -> Self {
        BodyLabel {
            shape: Shape::None,
            joints: Vec::new(),
            length: 0,
            radius: 0,
            direction: [0; 3],
            offset: [0; 3],
        }
    }

    /// Limb length (m).
    pub fn length_m(&self) -> f64 {
        self.length as f64 * LENGTH_QUANTUM
    }

    /// Limb radius (m).
    pub fn radius_m(&self) -> f64 {
        self.radius as f64 * LENGTH_QUANTUM
    }

    /// Attachment offset (m, world-aligned).
    pub fn offset_m(&self) -> [f64; 3] {
        self.offset.map(|c| c as f64 * LENGTH_QUANTUM)
    }

    /// Limb direction as a unit vector, `None` when it has none.
    pub fn direction_unit(&self) -> Option<[f64; 3]> {
        unit(self.direction)
    }
}

impl JointLabel {
    /// The axis as a unit vector, `None` for ball and free joints.
    pub fn axis_unit(&self) -> Option<[f64; 3]> {
        unit(self.axis)
    }

    /// The range in radians (hinge) or metres (slide).
    pub fn range_value(&self) -> Option<[f64; 2]> {
        let q = if self.kind == Kind::Slide {
            LENGTH_QUANTUM
        } else {
            ANGLE_QUANTUM
        };
        self.range.map(|[lo, hi]| [lo as f64 * q, hi as f64 * q])
    }

    /// Σ |gear|.
    pub fn gear_value(&self) -> f64 {
        self.gear as f64 * GEAR_QUANTUM
    }
}

/// A quantized vector back as a unit vector (`None` for zero).
fn unit(q: [i32; 3]) -> Option<[f64; 3]> {
    let v = q.map(|c| f64::from(c) * UNIT_QUANTUM);
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 0.0).then(|| v.map(|c| c / n))
}

/// Rounds `x / quantum` (saturating; callers check finiteness).
fn quantize(x: f64, quantum: f64) -> i64 {
    (x / quantum).round() as i64
}

fn quantize_unit(v: [f64; 3]) -> [i32; 3] {
    v.map(|c| (c / UNIT_QUANTUM).round() as i32)
}

/// Everything read per body: its label and its raw limb length (m, for length
/// distributions; `None` unless the limb is a capsule, cylinder, box or ellipsoid).
pub(crate) struct BodyInfo {
    pub label: BodyLabel,
    pub limb_length: Option<f64>,
}

/// Reads one [`BodyInfo`] per body (index 0, the world, gets the world label).
pub(crate) fn read_bodies(model: &Model) -> Result<Vec<BodyInfo>, KinematicError> {
    let nb = model.bodies.len();
    // world orientation of every body at the reference pose; parents precede children
    let mut world = vec![mjcf::QUAT_IDENTITY; nb];
    let mut out = Vec::with_capacity(nb);
    out.push(BodyInfo {
        label: BodyLabel::world(),
        limb_length: None,
    });
    // gear per joint
    let mut gear = vec![0.0f64; model.joints.len()];
    for (k, a) in model.actuators.iter().enumerate() {
        let slot = gear.get_mut(a.joint).ok_or(KinematicError::BadReference {
            body: 0,
            what: "actuator joint",
            index: k,
        })?;
        *slot += a.gear[0].abs();
    }
    for b in 1..nb {
        let body = &model.bodies[b];
        let parent = body.parent;
        if parent >= b {
            return Err(KinematicError::NotATree { body: b });
        }
        if !body
            .quat
            .iter()
            .chain(body.pos.iter())
            .all(|c| c.is_finite())
        {
            return Err(KinematicError::NonFinite {
                body: b,
                what: "body position or orientation",
            });
        }
        let offset = mjcf::math::rotate(&world[parent], &body.pos);
        world[b] = mjcf::math::mul_quat(&world[parent], &body.quat);
        let (shape, length, radius, direction) = limb(model, b, &world[b])?;
        let mut joints = Vec::with_capacity(body.joints.len());
        for &j in &body.joints {
            let joint = model.joints.get(j).ok_or(KinematicError::BadReference {
                body: b,
                what: "joint",
                index: j,
            })?;
            joints.push(joint_label(joint, &world[b], gear[j], b)?);
        }
        joints.sort_unstable();
        let label = BodyLabel {
            shape,
            joints,
            length: quantize(length, LENGTH_QUANTUM),
            radius: quantize(radius, LENGTH_QUANTUM),
            direction: direction.map(quantize_unit).unwrap_or([0; 3]),
            offset: offset.map(|c| quantize(c, LENGTH_QUANTUM)),
        };
        let segment = matches!(
            shape,
            Shape::Capsule | Shape::Cylinder | Shape::Box | Shape::Ellipsoid
        );
        let limb_length = segment.then_some(length);
        out.push(BodyInfo { label, limb_length });
    }
    Ok(out)
}

/// A limb: shape, length, radius and world direction.
type LimbGeometry = (Shape, f64, f64, Option<[f64; 3]>);

/// Shape, length, radius and world direction of body `b`'s limb ([`mjcf::tree::limb`]).
fn limb(model: &Model, b: usize, world: &mjcf::Quat) -> Result<LimbGeometry, KinematicError> {
    let Some(l) = mjcf::tree::limb(model, b) else {
        return Ok((Shape::None, 0.0, 0.0, None));
    };
    if !(l.length.is_finite() && l.radius.is_finite() && l.direction.iter().all(|c| c.is_finite()))
    {
        return Err(KinematicError::NonFinite {
            body: b,
            what: "limb geometry",
        });
    }
    let shape = match l.kind {
        GeomKind::Capsule => Shape::Capsule,
        GeomKind::Cylinder => Shape::Cylinder,
        GeomKind::Box => Shape::Box,
        GeomKind::Ellipsoid => Shape::Ellipsoid,
        GeomKind::Sphere => Shape::Sphere,
        GeomKind::Plane | GeomKind::HField => Shape::Other,
    };
    let direction = match shape {
        Shape::Sphere | Shape::Other | Shape::None => None,
        _ => {
            let w = mjcf::math::rotate(world, &l.direction);
            let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            (n > 0.0).then(|| w.map(|c| c / n))
        }
    };
    Ok((shape, l.length.max(0.0), l.radius.max(0.0), direction))
}

/// The quantized label of one joint of body `b`.
fn joint_label(
    joint: &mjcf::Joint,
    world: &mjcf::Quat,
    gear: f64,
    b: usize,
) -> Result<JointLabel, KinematicError> {
    let finite = joint
        .axis
        .iter()
        .chain(joint.range.iter())
        .all(|c| c.is_finite())
        && gear.is_finite();
    if !finite {
        return Err(KinematicError::NonFinite {
            body: b,
            what: "joint axis, range or gear",
        });
    }
    let kind = match joint.kind {
        JointKind::Hinge => Kind::Hinge,
        JointKind::Slide => Kind::Slide,
        JointKind::Ball => Kind::Ball,
        JointKind::Free => Kind::Free,
    };
    let (axis, range) = match kind {
        Kind::Hinge | Kind::Slide => {
            let mut a = mjcf::math::rotate(world, &joint.axis);
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if n > 0.0 {
                a = a.map(|c| c / n);
            }
            let mut range = joint.limited.then_some(joint.range);
            // sign-normalise: first component that survives quantization positive
            let first = a
                .iter()
                .copied()
                .find(|c| (c / UNIT_QUANTUM).round() != 0.0);
            if first.is_some_and(|c| c < 0.0) {
                a = a.map(|c| -c);
                range = range.map(|[lo, hi]| [-hi, -lo]);
            }
            let q = if kind == Kind::Slide {
                LENGTH_QUANTUM
            } else {
                ANGLE_QUANTUM
            };
            (quantize_unit(a), range.map(|r| r.map(|x| quantize(x, q))))
        }
        Kind::Ball | Kind::Free => ([0; 3], None),
    };
    Ok(JointLabel {
        kind,
        axis,
        range,
        gear: quantize(gear, GEAR_QUANTUM),
    })
}
