//! The editable design tree: a compiled [`mjcf::Model`] taken apart into one node per body
//! (with its joints, geoms, sites, cameras and the actuators on its joints), edited by the
//! operators, and put back together into a consistent model (indices, addresses and sizes
//! recomputed). Everything that is not a robot body (options, world geoms, height fields,
//! assets, sensors) is carried through untouched.

use std::collections::HashMap;

use mjcf::{Actuator, Body, Geom, GeomKind, Joint, JointKind, Model, RawElement, Site, Vec3};

use crate::geometry::{add_scaled, norm, rotate};

/// One body of a design with everything attached to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The body (its index fields are rebuilt by [`Design::to_model`]).
    pub body: Body,
    /// Joints of this body, in order.
    pub joints: Vec<Joint>,
    /// Geoms of this body, in order.
    pub geoms: Vec<Geom>,
    /// Sites of this body, in order.
    pub sites: Vec<Site>,
    /// Cameras and lights kept for the writer.
    pub extras: Vec<RawElement>,
    /// Actuators on this body's joints: (document-order key, index into `joints`, actuator).
    pub actuators: Vec<(f64, usize, Actuator)>,
    /// Child bodies.
    pub children: Vec<Node>,
}

/// A robot as an editable tree of [`Node`]s plus the untouched rest of its model.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The original model (world body, options, assets, passthrough).
    base: Model,
    /// Bodies attached to the world, in order.
    pub roots: Vec<Node>,
    /// Next order key for new actuators (keeps existing actuators in their place).
    next_key: f64,
}

/// A path to a node: indices into `roots`, then into `children` at each level.
pub type NodePath = Vec<usize>;

impl Design {
    /// Takes a model apart.
    pub fn from_model(model: &Model) -> Design {
        let mut act_by_joint: HashMap<usize, Vec<(f64, Actuator)>> = HashMap::new();
        for (i, a) in model.actuators.iter().enumerate() {
            act_by_joint
                .entry(a.joint)
                .or_default()
                .push((i as f64, a.clone()));
        }
        fn build(model: &Model, b: usize, acts: &HashMap<usize, Vec<(f64, Actuator)>>) -> Node {
            let body = &model.bodies[b];
            let mut actuators = Vec::new();
            for (local, &j) in body.joints.iter().enumerate() {
                for (key, a) in acts.get(&j).into_iter().flatten() {
                    actuators.push((*key, local, a.clone()));
                }
            }
            Node {
                body: body.clone(),
                joints: body
                    .joints
                    .iter()
                    .map(|&j| model.joints[j].clone())
                    .collect(),
                geoms: body.geoms.iter().map(|&g| model.geoms[g].clone()).collect(),
                sites: body.sites.iter().map(|&s| model.sites[s].clone()).collect(),
                extras: model
                    .passthrough
                    .body_extras
                    .get(b)
                    .cloned()
                    .unwrap_or_default(),
                actuators,
                children: body
                    .children
                    .iter()
                    .map(|&c| build(model, c, acts))
                    .collect(),
            }
        }
        let roots = model
            .bodies
            .first()
            .map(|w| {
                w.children
                    .iter()
                    .map(|&c| build(model, c, &act_by_joint))
                    .collect()
            })
            .unwrap_or_default();
        Design {
            base: model.clone(),
            roots,
            next_key: model.actuators.len() as f64,
        }
    }

    /// A fresh order key for an actuator added by an edit (it goes after all existing ones).
    pub fn new_actuator_key(&mut self) -> f64 {
        let k = self.next_key;
        self.next_key += 1.0;
        k
    }

    /// The node at `path`, if it exists.
    pub fn node(&self, path: &[usize]) -> Option<&Node> {
        let (first, rest) = path.split_first()?;
        let mut n = self.roots.get(*first)?;
        for &i in rest {
            n = n.children.get(i)?;
        }
        Some(n)
    }

    /// The node at `path`, mutably.
    pub fn node_mut(&mut self, path: &[usize]) -> Option<&mut Node> {
        let (first, rest) = path.split_first()?;
        let mut n = self.roots.get_mut(*first)?;
        for &i in rest {
            n = n.children.get_mut(i)?;
        }
        Some(n)
    }

    /// Every node's path, depth first (parents before children).
    pub fn paths(&self) -> Vec<NodePath> {
        fn walk(n: &Node, path: &mut NodePath, out: &mut Vec<NodePath>) {
            out.push(path.clone());
            for (i, c) in n.children.iter().enumerate() {
                path.push(i);
                walk(c, path, out);
                path.pop();
            }
        }
        let mut out = Vec::new();
        for (i, r) in self.roots.iter().enumerate() {
            let mut p = vec![i];
            walk(r, &mut p, &mut out);
        }
        out
    }

    /// Removes the subtree at `path` (not a root) and returns it.
    pub fn remove(&mut self, path: &[usize]) -> Option<Node> {
        let (last, parent) = path.split_last()?;
        if parent.is_empty() {
            return None;
        }
        let p = self.node_mut(parent)?;
        (*last < p.children.len()).then(|| p.children.remove(*last))
    }

    /// All names used by bodies, joints, geoms, sites and actuators.
    pub fn names(&self) -> std::collections::HashSet<String> {
        let mut out = std::collections::HashSet::new();
        for p in self.paths() {
            if let Some(n) = self.node(&p) {
                out.insert(n.body.name.clone());
                out.extend(n.joints.iter().map(|j| j.name.clone()));
                out.extend(n.geoms.iter().map(|g| g.name.clone()));
                out.extend(n.sites.iter().map(|s| s.name.clone()));
                out.extend(n.actuators.iter().map(|a| a.2.name.clone()));
            }
        }
        out.extend(
            self.base
                .geoms
                .iter()
                .filter(|g| g.body == 0)
                .map(|g| g.name.clone()),
        );
        out.remove("");
        out
    }

    /// Number of bodies (world excluded).
    pub fn body_count(&self) -> usize {
        self.paths().len()
    }

    /// Puts the tree back together into a consistent model: bodies depth first, joints,
    /// geoms and sites in body order, actuators in their original order with new ones last,
    /// qpos/dof addresses, sizes, `qpos0`, body masses of geom-derived bodies, camera/light
    /// lists and contact excludes (kept when both bodies still exist, matched by name).
    pub fn to_model(&self) -> Model {
        let base = &self.base;
        let mut m = base.clone();
        let mut world = base.bodies.first().cloned().unwrap_or_else(|| Body {
            name: "world".into(),
            parent: 0,
            pos: [0.0; 3],
            quat: mjcf::QUAT_IDENTITY,
            mass: 0.0,
            ipos: [0.0; 3],
            iquat: mjcf::QUAT_IDENTITY,
            inertia: [0.0; 3],
            explicit_inertial: false,
            joints: vec![],
            geoms: vec![],
            sites: vec![],
            children: vec![],
            gravcomp: 0.0,
        });
        world.children.clear();
        world.geoms.clear();
        world.sites.clear();
        world.joints.clear();
        m.bodies = vec![world];
        m.joints.clear();
        m.geoms.clear();
        m.sites.clear();
        m.actuators.clear();
        m.qpos0.clear();
        m.passthrough.body_extras = vec![
            base.passthrough
                .body_extras
                .first()
                .cloned()
                .unwrap_or_default(),
        ];
        for g in base.geoms.iter().filter(|g| g.body == 0) {
            m.bodies[0].geoms.push(m.geoms.len());
            m.geoms.push(g.clone());
        }
        for s in base.sites.iter().filter(|s| s.body == 0) {
            m.bodies[0].sites.push(m.sites.len());
            m.sites.push(s.clone());
        }
        let mut acts: Vec<(f64, Actuator)> = Vec::new();
        let (mut nq, mut nv) = (0usize, 0usize);
        #[allow(clippy::too_many_arguments)]
        fn push(
            n: &Node,
            parent: usize,
            parent_pos: Vec3,
            parent_quat: mjcf::Quat,
            m: &mut Model,
            acts: &mut Vec<(f64, Actuator)>,
            nq: &mut usize,
            nv: &mut usize,
        ) {
            let b = m.bodies.len();
            let mut body = n.body.clone();
            body.parent = parent;
            body.joints.clear();
            body.geoms.clear();
            body.sites.clear();
            body.children.clear();
            let world_quat = crate::geometry::quat_mul(parent_quat, body.quat);
            let world_pos = add_scaled(parent_pos, 1.0, rotate(parent_quat, body.pos));
            m.bodies.push(body);
            m.bodies[parent].children.push(b);
            m.passthrough.body_extras.push(n.extras.clone());
            let mut joint_index = Vec::new();
            for j in &n.joints {
                let mut j = j.clone();
                j.body = b;
                j.qpos_adr = *nq;
                j.dof_adr = *nv;
                *nq += j.kind.nq();
                *nv += j.kind.nv();
                match j.kind {
                    JointKind::Hinge | JointKind::Slide => m.qpos0.push(j.reference),
                    JointKind::Ball => m.qpos0.extend([1.0, 0.0, 0.0, 0.0]),
                    JointKind::Free => {
                        m.qpos0.extend(world_pos);
                        m.qpos0.extend(world_quat);
                    }
                }
                joint_index.push(m.joints.len());
                m.bodies[b].joints.push(m.joints.len());
                m.joints.push(j);
            }
            let mut mass = 0.0;
            for g in &n.geoms {
                let mut g = g.clone();
                g.body = b;
                mass += g.mass;
                m.bodies[b].geoms.push(m.geoms.len());
                m.geoms.push(g);
            }
            if !m.bodies[b].explicit_inertial && !n.geoms.is_empty() {
                m.bodies[b].mass = mass;
            }
            for s in &n.sites {
                let mut s = s.clone();
                s.body = b;
                m.bodies[b].sites.push(m.sites.len());
                m.sites.push(s);
            }
            for (key, local, a) in &n.actuators {
                if let Some(&j) = joint_index.get(*local) {
                    let mut a = a.clone();
                    a.joint = j;
                    acts.push((*key, a));
                }
            }
            for c in &n.children {
                push(c, b, world_pos, world_quat, m, acts, nq, nv);
            }
        }
        for r in &self.roots {
            push(
                r,
                0,
                [0.0; 3],
                mjcf::QUAT_IDENTITY,
                &mut m,
                &mut acts,
                &mut nq,
                &mut nv,
            );
        }
        acts.sort_by(|a, b| a.0.total_cmp(&b.0));
        m.actuators = acts.into_iter().map(|(_, a)| a).collect();
        m.nq = nq;
        m.nv = nv;
        m.nu = m.actuators.len();
        let name_of = |i: usize| base.bodies.get(i).map(|b| b.name.as_str());
        m.contact_excludes = base
            .contact_excludes
            .iter()
            .filter_map(|&(a, b)| {
                let (na, nb) = (name_of(a)?, name_of(b)?);
                Some((m.body_id(na)?, m.body_id(nb)?))
            })
            .collect();
        m
    }
}

/// The main shape of a body: its first capsule or cylinder geom (or its first geom).
pub fn primary_geom(n: &Node) -> Option<usize> {
    n.geoms
        .iter()
        .position(|g| matches!(g.kind, GeomKind::Capsule | GeomKind::Cylinder))
        .or(if n.geoms.is_empty() { None } else { Some(0) })
}

/// The two end points (body frame) of a capsule or cylinder's axis segment.
pub fn segment(g: &Geom) -> Option<(Vec3, Vec3)> {
    if !matches!(g.kind, GeomKind::Capsule | GeomKind::Cylinder) {
        return None;
    }
    let z = rotate(g.quat, [0.0, 0.0, 1.0]);
    Some((
        add_scaled(g.pos, -g.size[1], z),
        add_scaled(g.pos, g.size[1], z),
    ))
}

/// Length of a capsule or cylinder's axis segment (m).
pub fn limb_length(g: &Geom) -> Option<f64> {
    matches!(g.kind, GeomKind::Capsule | GeomKind::Cylinder).then_some(2.0 * g.size[1])
}

/// The end point of a body's limb: the end of its primary segment farther from the body
/// origin (where children attach), in the body frame.
pub fn limb_end(n: &Node) -> Option<Vec3> {
    let g = &n.geoms[primary_geom(n)?];
    let (a, b) = segment(g)?;
    Some(if norm(b) >= norm(a) { b } else { a })
}

/// Volume of a geom (m³), for the primitive shapes operators edit.
pub fn geom_volume(g: &Geom) -> Option<f64> {
    use std::f64::consts::PI;
    let s = g.size;
    Some(match g.kind {
        GeomKind::Sphere => 4.0 / 3.0 * PI * s[0].powi(3),
        GeomKind::Capsule => PI * s[0] * s[0] * 2.0 * s[1] + 4.0 / 3.0 * PI * s[0].powi(3),
        GeomKind::Cylinder => PI * s[0] * s[0] * 2.0 * s[1],
        GeomKind::Ellipsoid => 4.0 / 3.0 * PI * s[0] * s[1] * s[2],
        GeomKind::Box => 8.0 * s[0] * s[1] * s[2],
        GeomKind::Plane | GeomKind::HField => return None,
    })
}

/// Sets a geom's size and keeps its mass consistent: mass scales with volume (so a geom
/// whose mass came from its density keeps that density). Also keeps `fromto` in step.
pub fn resize_geom(g: &mut Geom, size: Vec3) {
    let before = geom_volume(g);
    g.size = size;
    if let (Some(v0), Some(v1)) = (before, geom_volume(g))
        && v0 > 0.0
    {
        g.mass *= v1 / v0;
    }
    g.fromto = segment(g).map(|(a, b)| [a[0], a[1], a[2], b[0], b[1], b[2]]);
}

/// Sets a capsule's segment from two end points (body frame), keeping radius and density.
pub fn set_segment(g: &mut Geom, a: Vec3, b: Vec3) {
    let d = add_scaled(b, -1.0, a);
    let len = norm(d);
    if len < 1e-9 {
        return;
    }
    let z = crate::geometry::scale(d, 1.0 / len);
    // shortest rotation taking +z to z
    let c = z[2];
    g.quat = if c < -1.0 + 1e-12 {
        [0.0, 1.0, 0.0, 0.0]
    } else {
        let axis = [-z[1], z[0], 0.0];
        let w = ((1.0 + c) / 2.0).sqrt();
        let s = 1.0 / (2.0 * w);
        [w, axis[0] * s, axis[1] * s, axis[2] * s]
    };
    g.pos = crate::geometry::scale(add_scaled(a, 1.0, b), 0.5);
    let r = g.size[0];
    resize_geom(g, [r, len / 2.0, 0.0]);
}

/// Depth of every body (world excluded, root 0), in model body order starting at body 1.
pub fn body_depths(model: &Model) -> Vec<usize> {
    let mut depth = vec![0usize; model.nbody()];
    for b in 1..model.nbody() {
        let p = model.bodies[b].parent;
        depth[b] = if p == 0 { 0 } else { depth[p] + 1 };
    }
    depth.into_iter().skip(1).collect()
}
