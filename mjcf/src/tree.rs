//! The kinematic-tree view of a [`Model`] used by evolution and in LLM prompts: bodies with
//! parent, children and depth, their joints and motors, limb geometry (length, radius,
//! direction), total mass and the actuated-joint list; the structure-tree text rendering; and
//! element paths such as `worldbody/body[torso]/geom[2]` for messages about a model.

use std::fmt::Write as _;

use crate::math;
use crate::model::*;

/// Limb geometry of a body: its first capsule or cylinder geom (else its first geom).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limb {
    /// Geom index.
    pub geom: usize,
    /// Geom type.
    pub kind: GeomKind,
    /// Segment length (m): capsule/cylinder `2·size[1]` (the `fromto` distance, caps not
    /// included); box/ellipsoid `2·size[2]`; 0 for spheres, planes and height fields.
    pub length: f64,
    /// Radius (m): `size[0]` (box/ellipsoid: the larger of `size[0]`, `size[1]`).
    pub radius: f64,
    /// Unit direction from `start` to `end` in the body frame (0 for spheres).
    pub direction: Vec3,
    /// Start point in the body frame (the `fromto` "from").
    pub start: Vec3,
    /// End point in the body frame (the `fromto` "to").
    pub end: Vec3,
}

/// One body of the tree.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TreeBody {
    /// Body index in the model.
    pub index: usize,
    /// Name (`body<index>` when the body has none).
    pub name: String,
    /// Parent body index (`None` for the world).
    pub parent: Option<usize>,
    /// Child body indices.
    pub children: Vec<usize>,
    /// Depth: world 0, top-level bodies 1, ...
    pub depth: usize,
    /// Joint indices.
    pub joints: Vec<usize>,
    /// Actuators acting on this body's joints.
    pub actuators: Vec<usize>,
    /// Limb geometry, if the body has a geom.
    pub limb: Option<Limb>,
    /// Mass (kg).
    pub mass: f64,
}

/// Tree view of a model (owned; build it with [`KinematicTree::new`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KinematicTree {
    /// Bodies in model order (index 0 = world).
    pub bodies: Vec<TreeBody>,
    /// Joints driven by at least one actuator, in joint order.
    pub actuated_joints: Vec<usize>,
    /// Total mass of all bodies (kg).
    pub total_mass: f64,
}

impl KinematicTree {
    /// Builds the view.
    pub fn new(model: &Model) -> Self {
        let mut bodies = Vec::with_capacity(model.bodies.len());
        for (i, b) in model.bodies.iter().enumerate() {
            let depth = if i == 0 {
                0
            } else {
                bodies.get(b.parent).map_or(1, |p: &TreeBody| p.depth + 1)
            };
            let actuators = model
                .actuators
                .iter()
                .enumerate()
                .filter(|(_, a)| b.joints.contains(&a.joint))
                .map(|(k, _)| k)
                .collect();
            bodies.push(TreeBody {
                index: i,
                name: body_label(model, i),
                parent: (i != 0).then_some(b.parent),
                children: b.children.clone(),
                depth,
                joints: b.joints.clone(),
                actuators,
                limb: limb(model, i),
                mass: b.mass,
            });
        }
        let mut actuated_joints: Vec<usize> = model.actuators.iter().map(|a| a.joint).collect();
        actuated_joints.sort_unstable();
        actuated_joints.dedup();
        KinematicTree {
            bodies,
            actuated_joints,
            total_mass: model.total_mass(),
        }
    }

    /// Number of bodies other than the world.
    pub fn num_links(&self) -> usize {
        self.bodies.len().saturating_sub(1)
    }

    /// Largest depth.
    pub fn max_depth(&self) -> usize {
        self.bodies.iter().map(|b| b.depth).max().unwrap_or(0)
    }
}

/// `name`, or `body<i>` for an unnamed body.
pub fn body_label(model: &Model, i: usize) -> String {
    match model.bodies.get(i) {
        Some(b) if !b.name.is_empty() => b.name.clone(),
        _ => format!("body{i}"),
    }
}

/// Limb geometry of body `i`.
pub fn limb(model: &Model, i: usize) -> Option<Limb> {
    let b = model.bodies.get(i)?;
    let pick = b
        .geoms
        .iter()
        .copied()
        .find(|&g| {
            matches!(
                model.geoms.get(g).map(|g| g.kind),
                Some(GeomKind::Capsule | GeomKind::Cylinder)
            )
        })
        .or_else(|| b.geoms.first().copied())?;
    let g = model.geoms.get(pick)?;
    let (half, radius) = match g.kind {
        GeomKind::Capsule | GeomKind::Cylinder => (g.size[1], g.size[0]),
        GeomKind::Box | GeomKind::Ellipsoid => (g.size[2], g.size[0].max(g.size[1])),
        GeomKind::Sphere => (0.0, g.size[0]),
        GeomKind::Plane | GeomKind::HField => (0.0, 0.0),
    };
    let (start, end) = match g.fromto {
        Some(ft) => ([ft[0], ft[1], ft[2]], [ft[3], ft[4], ft[5]]),
        None => {
            // fromto's "from" lies along the geom's +z axis.
            let z = math::rotate(&g.quat, &[0.0, 0.0, 1.0]);
            let p = g.pos;
            (
                [p[0] + half * z[0], p[1] + half * z[1], p[2] + half * z[2]],
                [p[0] - half * z[0], p[1] - half * z[1], p[2] - half * z[2]],
            )
        }
    };
    let mut d = [end[0] - start[0], end[1] - start[1], end[2] - start[2]];
    let len = math::dot(&d, &d).sqrt();
    if len > 0.0 {
        for x in d.iter_mut() {
            *x /= len;
        }
    }
    Some(Limb {
        geom: pick,
        kind: g.kind,
        length: 2.0 * half,
        radius,
        direction: d,
        start,
        end,
    })
}

/// An element of a model, for [`element_path`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementRef {
    /// A body.
    Body(usize),
    /// A joint.
    Joint(usize),
    /// A geom.
    Geom(usize),
    /// A site.
    Site(usize),
    /// An actuator.
    Actuator(usize),
    /// A height field.
    HField(usize),
}

/// Path of an element as the canonical writer lays it out, e.g.
/// `worldbody/body[torso]/body[thigh]/geom[0]` (names in brackets where the element has one,
/// else its 0-based index among same-tag siblings).
pub fn element_path(model: &Model, e: ElementRef) -> String {
    fn body_path(model: &Model, b: usize) -> String {
        let mut chain = Vec::new();
        let mut cur = b;
        let mut guard = 0;
        while cur != 0 && cur < model.bodies.len() && guard <= model.bodies.len() {
            chain.push(cur);
            cur = model.bodies[cur].parent;
            guard += 1;
        }
        let mut path = String::from("worldbody");
        for &c in chain.iter().rev() {
            let parent = model.bodies[c].parent.min(model.bodies.len() - 1);
            let idx = model.bodies[parent]
                .children
                .iter()
                .position(|&x| x == c)
                .unwrap_or(0);
            path = crate::xml::join_path(&path, "body", Some(&model.bodies[c].name), idx);
        }
        path
    }
    fn within(model: &Model, body: usize, list: impl Fn(&Body) -> &Vec<usize>, i: usize) -> usize {
        model
            .bodies
            .get(body)
            .and_then(|b| list(b).iter().position(|&x| x == i))
            .unwrap_or(0)
    }
    match e {
        ElementRef::Body(b) => body_path(model, b),
        ElementRef::Joint(j) => {
            let Some(joint) = model.joints.get(j) else {
                return format!("joint[{j}]");
            };
            let idx = within(model, joint.body, |b| &b.joints, j);
            crate::xml::join_path(
                &body_path(model, joint.body),
                "joint",
                Some(&joint.name),
                idx,
            )
        }
        ElementRef::Geom(g) => {
            let Some(geom) = model.geoms.get(g) else {
                return format!("geom[{g}]");
            };
            let idx = within(model, geom.body, |b| &b.geoms, g);
            crate::xml::join_path(&body_path(model, geom.body), "geom", Some(&geom.name), idx)
        }
        ElementRef::Site(s) => {
            let Some(site) = model.sites.get(s) else {
                return format!("site[{s}]");
            };
            let idx = within(model, site.body, |b| &b.sites, s);
            crate::xml::join_path(&body_path(model, site.body), "site", Some(&site.name), idx)
        }
        ElementRef::Actuator(a) => {
            let name = model.actuators.get(a).map(|x| x.name.as_str());
            let tag = match model.actuators.get(a).map(|x| x.kind) {
                Some(ActuatorKind::General) => "general",
                _ => "motor",
            };
            crate::xml::join_path("actuator", tag, name, a)
        }
        ElementRef::HField(h) => {
            let name = model.hfields.get(h).map(|x| x.name.as_str());
            crate::xml::join_path("asset", "hfield", name, h)
        }
    }
}

fn f3(x: f64) -> String {
    let s = format!("{x:.3}");
    if s == "-0.000" { "0.000".into() } else { s }
}

fn v3(v: &Vec3) -> String {
    format!("({}, {}, {})", f3(v[0]), f3(v[1]), f3(v[2]))
}

/// The structure tree: one line per body (world excluded), indented two spaces per depth, with
/// its limb, joints and motors. This is the `{structure_tree}` of the LLM prompts, e.g.
///
/// ```text
/// torso: capsule length 0.400 radius 0.050 dir (0.000, 0.000, -1.000); joints rootx slide axis (1.000, 0.000, 0.000), ...; no motor
///   thigh: capsule length 0.450 radius 0.050 dir (0.000, 0.000, -1.000); joint thigh_joint hinge axis (0.000, -1.000, 0.000) range [-150.0°, 0.0°]; motor gear 200
/// ```
pub fn structure_tree(model: &Model) -> String {
    let tree = KinematicTree::new(model);
    let mut out = String::new();
    // Depth-first order (the model's body order is already depth-first).
    for b in tree.bodies.iter().skip(1) {
        let indent = "  ".repeat(b.depth.saturating_sub(1));
        let limb = match &b.limb {
            Some(l) => match l.kind {
                GeomKind::Sphere => format!("sphere radius {}", f3(l.radius)),
                GeomKind::Plane | GeomKind::HField => l.kind.mjcf_name().to_string(),
                k => format!(
                    "{} length {} radius {} dir {}",
                    k.mjcf_name(),
                    f3(l.length),
                    f3(l.radius),
                    v3(&l.direction)
                ),
            },
            None => "no geom".into(),
        };
        let joints: Vec<String> = b
            .joints
            .iter()
            .filter_map(|&j| model.joints.get(j))
            .map(|j| {
                let name = if j.name.is_empty() {
                    "(unnamed)"
                } else {
                    &j.name
                };
                match j.kind {
                    JointKind::Free => format!("{name} free"),
                    JointKind::Ball => format!("{name} ball"),
                    JointKind::Slide | JointKind::Hinge => {
                        let mut s = format!("{name} {} axis {}", j.kind.mjcf_name(), v3(&j.axis));
                        if j.limited {
                            if j.kind == JointKind::Hinge {
                                let _ = write!(
                                    s,
                                    " range [{:.1}°, {:.1}°]",
                                    j.range[0].to_degrees(),
                                    j.range[1].to_degrees()
                                );
                            } else {
                                let _ =
                                    write!(s, " range [{}, {}]", f3(j.range[0]), f3(j.range[1]));
                            }
                        }
                        s
                    }
                }
            })
            .collect();
        let joints = match joints.len() {
            0 => "fixed to parent".to_string(),
            1 => format!("joint {}", joints[0]),
            _ => format!("joints {}", joints.join(", ")),
        };
        let motors: Vec<String> = b
            .actuators
            .iter()
            .filter_map(|&a| model.actuators.get(a))
            .map(|a| {
                let mut s = format!("gear {}", crate::writer::num(a.gear[0]));
                if b.joints.len() > 1 {
                    let jn = model.joints.get(a.joint).map_or("", |j| j.name.as_str());
                    s = format!("{jn} {s}");
                }
                s
            })
            .collect();
        let motors = match motors.len() {
            0 => "no motor".to_string(),
            1 => format!("motor {}", motors[0]),
            _ => format!("motors {}", motors.join(", ")),
        };
        let _ = writeln!(out, "{indent}{}: {limb}; {joints}; {motors}", b.name);
    }
    out
}
