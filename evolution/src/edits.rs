//! Physically meaningful edits of a [`Design`] — the vocabulary of the built-in operator and
//! the building blocks of the blind and random-search baselines. Every edit keeps names
//! unique, moves children with the end of a limb they hang from, and leaves bounds checking
//! to [`check_bounds`], which operators call on the result.

use std::collections::HashSet;

use mjcf::{Actuator, ActuatorKind, GeomKind, Joint, JointKind, Model, Quat, Vec3};

use crate::bounds::DesignBounds;
use crate::design::{
    Design, Node, body_depths, limb_end, limb_length, primary_geom, segment, set_segment,
};
use crate::geometry::{
    add_scaled, axis_angle, norm, quat_mul, reflect_axial, reflect_point, reflect_quat, rotate,
    scale,
};

/// How a task's robots move: the axis limbs swing about and the mirror plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionPlane {
    /// World axis that hinges swing about (planar tasks) or that limbs rotate about.
    pub rotation_axis: Vec3,
    /// Whether limbs hang down in the x–z plane (hopper, gap) rather than spread in x–y.
    pub vertical: bool,
    /// Coordinate whose sign a mirrored limb flips (0 = x, 1 = y).
    pub mirror_axis: usize,
}

impl MotionPlane {
    /// The plane of a task (custom tasks: the ant's 3-D layout).
    pub fn for_task(task: &tasks::TaskId) -> MotionPlane {
        use tasks::TaskKind;
        match task.kind() {
            Some(TaskKind::Hopper | TaskKind::Gap) => MotionPlane {
                rotation_axis: [0.0, 1.0, 0.0],
                vertical: true,
                mirror_axis: 0,
            },
            Some(TaskKind::Swimmer) => MotionPlane {
                rotation_axis: [0.0, 0.0, 1.0],
                vertical: false,
                mirror_axis: 0,
            },
            _ => MotionPlane {
                rotation_axis: [0.0, 0.0, 1.0],
                vertical: false,
                mirror_axis: 1,
            },
        }
    }

    /// A unit limb direction (world frame) at `angle` in the plane: for vertical tasks
    /// measured from straight down towards +x, otherwise from +x towards +y.
    pub fn direction(&self, angle: f64) -> Vec3 {
        if self.vertical {
            [angle.sin(), 0.0, -angle.cos()]
        } else {
            [angle.cos(), angle.sin(), 0.0]
        }
    }

    /// The hinge axis (world frame) for a limb pointing along `dir`.
    pub fn hinge_axis(&self, dir: Vec3) -> Vec3 {
        if self.vertical {
            // planar walkers swing about the plane normal (T2A's hinge axis `0 -1 0`)
            return [0.0, -1.0, 0.0];
        }
        if self.mirror_axis == 0 {
            // planar swimmers swing about the vertical
            return [0.0, 0.0, 1.0];
        }
        // 3-D limbs in the x–y plane swing about the horizontal axis perpendicular to them
        let a = [-dir[1], dir[0], 0.0];
        let n = norm(a);
        if n < 1e-9 {
            [0.0, 0.0, 1.0]
        } else {
            scale(a, 1.0 / n)
        }
    }
}

/// World orientation of the node at `path` (product of the body quaternions from the root).
pub fn world_quat(d: &Design, path: &[usize]) -> Quat {
    let mut q = mjcf::QUAT_IDENTITY;
    for k in 1..=path.len() {
        if let Some(n) = d.node(&path[..k]) {
            q = quat_mul(q, n.body.quat);
        }
    }
    q
}

fn conj(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// A name based on `base` that is not in `taken` (and records it).
pub fn unique_name(base: &str, taken: &mut HashSet<String>) -> String {
    if !base.is_empty() && !taken.contains(base) {
        taken.insert(base.to_string());
        return base.to_string();
    }
    let stem = if base.is_empty() { "part" } else { base };
    let mut k = 1;
    loop {
        let name = format!("{stem}_{k}");
        if !taken.contains(&name) {
            taken.insert(name.clone());
            return name;
        }
        k += 1;
    }
}

/// Renames every named element of a subtree to fresh unique names and gives its actuators
/// new order keys (placing them after the existing ones); actuators keep pointing at their
/// joints by position.
pub fn rename_subtree(d: &mut Design, node: &mut Node, taken: &mut HashSet<String>) {
    node.body.name = unique_name(&node.body.name, taken);
    let mut joint_names = Vec::new();
    for j in &mut node.joints {
        if !j.name.is_empty() {
            j.name = unique_name(&j.name, taken);
        }
        joint_names.push(j.name.clone());
    }
    for g in &mut node.geoms {
        if !g.name.is_empty() {
            g.name = unique_name(&g.name, taken);
        }
    }
    for s in &mut node.sites {
        if !s.name.is_empty() {
            s.name = unique_name(&s.name, taken);
        }
    }
    for (key, local, a) in &mut node.actuators {
        *key = d.new_actuator_key();
        if !a.name.is_empty() {
            // actuators named after their joint (the T2A convention) follow the joint
            let base = joint_names
                .get(*local)
                .cloned()
                .unwrap_or_else(|| a.name.clone());
            a.name = unique_name(&base, taken);
        }
    }
    node.extras.clear(); // cameras and lights are not copied with a limb
    for c in &mut node.children {
        rename_subtree(d, c, taken);
    }
}

/// Scales the length of the limb of the node at `path` by `factor` about its start; children
/// hanging from its end move with it. Returns the new length.
pub fn scale_length(
    d: &mut Design,
    path: &[usize],
    factor: f64,
    bounds: &DesignBounds,
) -> Option<f64> {
    let n = d.node_mut(path)?;
    let gi = primary_geom(n)?;
    let (a, b) = segment(&n.geoms[gi])?;
    let (start, end) = if norm(b) >= norm(a) { (a, b) } else { (b, a) };
    let len = norm(add_scaled(end, -1.0, start));
    let new_len = DesignBounds::clamp(len * factor, bounds.limb_length);
    if (new_len - len).abs() < 1e-9 || len < 1e-9 {
        return None;
    }
    let dir = scale(add_scaled(end, -1.0, start), 1.0 / len);
    let new_end = add_scaled(start, new_len, dir);
    let shift = add_scaled(new_end, -1.0, end);
    set_segment(&mut n.geoms[gi], start, new_end);
    for c in &mut n.children {
        if norm(add_scaled(c.body.pos, -1.0, end)) < 0.25 * len.max(0.05) {
            c.body.pos = add_scaled(c.body.pos, 1.0, shift);
        }
    }
    Some(new_len)
}

/// Scales the radius of the primary geom of the node at `path`. Returns the new radius.
pub fn scale_radius(
    d: &mut Design,
    path: &[usize],
    factor: f64,
    bounds: &DesignBounds,
) -> Option<f64> {
    let range = if path.len() == 1 {
        bounds.root_radius
    } else {
        bounds.radius
    };
    let n = d.node_mut(path)?;
    let gi = primary_geom(n)?;
    let g = &mut n.geoms[gi];
    let r = DesignBounds::clamp(g.size[0] * factor, range);
    if (r - g.size[0]).abs() < 1e-9 {
        return None;
    }
    let mut size = g.size;
    size[0] = r;
    crate::design::resize_geom(g, size);
    Some(r)
}

/// Rotates the node at `path` (not a root) about its attachment point by `angle` (rad)
/// around the task's rotation axis.
pub fn rotate_limb(d: &mut Design, path: &[usize], angle: f64, plane: &MotionPlane) -> Option<()> {
    if path.len() < 2 {
        return None;
    }
    let parent_q = world_quat(d, &path[..path.len() - 1]);
    let axis = rotate(conj(parent_q), plane.rotation_axis);
    let n = d.node_mut(path)?;
    n.body.quat = quat_mul(axis_angle(axis, angle), n.body.quat);
    Some(())
}

/// Scales the half-width of every limited hinge of the node at `path` about its centre.
pub fn scale_joint_range(
    d: &mut Design,
    path: &[usize],
    factor: f64,
    bounds: &DesignBounds,
) -> Option<()> {
    let n = d.node_mut(path)?;
    let mut changed = false;
    for j in n
        .joints
        .iter_mut()
        .filter(|j| j.kind == JointKind::Hinge && j.limited)
    {
        let c = 0.5 * (j.range[0] + j.range[1]);
        let h = 0.5 * (j.range[1] - j.range[0]);
        let h2 = DesignBounds::clamp(h * factor, bounds.joint_half_range);
        if (h2 - h).abs() > 1e-9 {
            j.range = [c - h2, c + h2];
            changed = true;
        }
    }
    changed.then_some(())
}

/// Scales the gear of every actuator on the node at `path`.
pub fn scale_gear(
    d: &mut Design,
    path: &[usize],
    factor: f64,
    bounds: &DesignBounds,
) -> Option<()> {
    let n = d.node_mut(path)?;
    let mut changed = false;
    for (_, _, a) in &mut n.actuators {
        let g = DesignBounds::clamp(a.gear[0] * factor, bounds.gear);
        if (g - a.gear[0]).abs() > 1e-9 {
            a.gear[0] = g;
            changed = true;
        }
    }
    changed.then_some(())
}

/// A hinge joint template: the first hinge in the design, or MuJoCo's defaults.
fn hinge_template(d: &Design) -> Joint {
    for p in d.paths() {
        if let Some(j) = d.node(&p).and_then(|n| {
            n.joints
                .iter()
                .find(|j| j.kind == JointKind::Hinge && j.limited)
        }) {
            return j.clone();
        }
    }
    Joint {
        name: String::new(),
        kind: JointKind::Hinge,
        body: 0,
        pos: [0.0; 3],
        axis: [0.0, 0.0, 1.0],
        limited: true,
        range: [-0.5, 0.5],
        reference: 0.0,
        springref: 0.0,
        stiffness: 0.0,
        damping: 1.0,
        armature: 1.0,
        frictionloss: 0.0,
        margin: 0.0,
        solref_limit: mjcf::DEFAULT_SOLREF,
        solimp_limit: mjcf::DEFAULT_SOLIMP,
        qpos_adr: 0,
        dof_adr: 0,
    }
}

/// An actuator template: the first actuator in the design, or a unit motor.
fn actuator_template(d: &Design) -> Actuator {
    for p in d.paths() {
        if let Some((_, _, a)) = d.node(&p).and_then(|n| n.actuators.first()) {
            return a.clone();
        }
    }
    Actuator {
        name: String::new(),
        kind: ActuatorKind::Motor,
        joint: 0,
        gear: [100.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ctrllimited: true,
        ctrlrange: [-1.0, 1.0],
        forcelimited: false,
        forcerange: [0.0, 0.0],
    }
}

/// A capsule geom template: the first limb capsule below the root, or the root's.
fn capsule_template(d: &Design) -> Option<mjcf::Geom> {
    let paths = d.paths();
    let pick = |deep: bool| {
        paths.iter().filter(|p| !deep || p.len() > 1).find_map(|p| {
            let n = d.node(p)?;
            n.geoms
                .iter()
                .find(|g| g.kind == GeomKind::Capsule)
                .cloned()
        })
    };
    pick(true).or_else(|| pick(false))
}

/// Adds a new limb (body + hinge + motor + capsule) under the node at `parent`, pointing
/// along `dir_world` with `length`, `radius`, hinge half-range `half_range` and `gear`.
/// Attaches at the parent's limb end (or its origin for the root). Returns its path.
#[allow(clippy::too_many_arguments)]
pub fn add_limb(
    d: &mut Design,
    parent: &[usize],
    dir_world: Vec3,
    length: f64,
    radius: f64,
    half_range: f64,
    gear: f64,
    plane: &MotionPlane,
) -> Option<Vec<usize>> {
    let parent_node = d.node(parent)?;
    let attach = if parent.len() == 1 {
        [0.0; 3]
    } else {
        limb_end(parent_node).unwrap_or([0.0; 3])
    };
    let parent_q = world_quat(d, parent);
    let dir = rotate(conj(parent_q), dir_world);
    let axis = rotate(conj(parent_q), plane.hinge_axis(dir_world));
    let mut geom = capsule_template(d)?;
    geom.name = String::new();
    geom.size = [radius, geom.size[1].max(0.01), 0.0];
    set_segment(&mut geom, [0.0; 3], scale(dir, length));
    let mut joint = hinge_template(d);
    joint.name = "joint".into();
    joint.axis = axis;
    joint.pos = [0.0; 3];
    joint.limited = true;
    joint.range = [-half_range, half_range];
    joint.reference = 0.0;
    let mut act = actuator_template(d);
    act.gear = [gear, 0.0, 0.0, 0.0, 0.0, 0.0];
    act.name = "joint".into();
    let mut body = parent_node.body.clone();
    body.pos = attach;
    body.quat = mjcf::QUAT_IDENTITY;
    body.explicit_inertial = false;
    body.mass = geom.mass;
    let base_name = format!("{}_limb", parent_node.body.name);
    body.name = base_name;
    let mut node = Node {
        body,
        joints: vec![joint],
        geoms: vec![geom],
        sites: vec![],
        extras: vec![],
        actuators: vec![(0.0, 0, act)],
        children: vec![],
    };
    let mut taken = d.names();
    rename_subtree(d, &mut node, &mut taken);
    let p = d.node_mut(parent)?;
    p.children.push(node);
    let mut path = parent.to_vec();
    path.push(p.children.len() - 1);
    Some(path)
}

/// Adds a segment below the node at `path` that continues its limb: a copy of the node's
/// body, hinges, motors and main capsule (without its children), attached at its limb end.
/// For a root, the root's first child limb is copied instead. Returns the new path.
pub fn add_segment(d: &mut Design, path: &[usize]) -> Option<Vec<usize>> {
    let src_path: Vec<usize> = if path.len() == 1 {
        let mut p = path.to_vec();
        p.push(0);
        p
    } else {
        path.to_vec()
    };
    let src = d.node(&src_path)?.clone();
    let gi = primary_geom(&src)?;
    let (a, b) = segment(&src.geoms[gi])?;
    let (start, end) = if norm(b) >= norm(a) { (a, b) } else { (b, a) };
    let mut geom = src.geoms[gi].clone();
    geom.name = String::new();
    set_segment(&mut geom, [0.0; 3], add_scaled(end, -1.0, start));
    let joints: Vec<Joint> = src
        .joints
        .iter()
        .filter(|j| j.kind == JointKind::Hinge)
        .cloned()
        .collect();
    if joints.is_empty() {
        return None;
    }
    let kept: Vec<usize> = src
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind == JointKind::Hinge)
        .map(|(i, _)| i)
        .collect();
    let actuators = src
        .actuators
        .iter()
        .filter_map(|(k, local, act)| {
            kept.iter()
                .position(|&i| i == *local)
                .map(|new| (*k, new, act.clone()))
        })
        .collect();
    let parent = d.node(path)?;
    let attach = if path.len() == 1 {
        src.body.pos
    } else {
        limb_end(parent)?
    };
    let mut body = src.body.clone();
    body.pos = attach;
    if path.len() > 1 {
        body.quat = mjcf::QUAT_IDENTITY;
    }
    body.explicit_inertial = false;
    let mut node = Node {
        body,
        joints,
        geoms: vec![geom],
        sites: vec![],
        extras: vec![],
        actuators,
        children: vec![],
    };
    let mut taken = d.names();
    rename_subtree(d, &mut node, &mut taken);
    let p = d.node_mut(path)?;
    p.children.push(node);
    let mut out = path.to_vec();
    out.push(p.children.len() - 1);
    Some(out)
}

/// Mirrors a subtree across the task's mirror plane (in its parent's frame).
pub fn mirror_subtree(node: &Node, axis: usize) -> Node {
    let mut n = node.clone();
    n.body.pos = reflect_point(n.body.pos, axis);
    n.body.quat = reflect_quat(n.body.quat, axis);
    n.body.ipos = reflect_point(n.body.ipos, axis);
    n.body.iquat = reflect_quat(n.body.iquat, axis);
    for j in &mut n.joints {
        j.pos = reflect_point(j.pos, axis);
        j.axis = reflect_axial(j.axis, axis);
    }
    for g in &mut n.geoms {
        g.pos = reflect_point(g.pos, axis);
        g.quat = reflect_quat(g.quat, axis);
        g.fromto = segment(g).map(|(a, b)| [a[0], a[1], a[2], b[0], b[1], b[2]]);
    }
    for s in &mut n.sites {
        s.pos = reflect_point(s.pos, axis);
        s.quat = reflect_quat(s.quat, axis);
    }
    n.children = n.children.iter().map(|c| mirror_subtree(c, axis)).collect();
    n
}

/// Adds a mirrored pair of limbs to the root: a copy of the root's child limb `limb`
/// rotated by `angle` about the task axis, and its mirror image. Returns the two new paths.
pub fn add_mirrored_pair(
    d: &mut Design,
    limb: usize,
    angle: f64,
    plane: &MotionPlane,
) -> Option<[Vec<usize>; 2]> {
    let root = d.roots.first()?;
    let mut a = root.children.get(limb)?.clone();
    let axis = rotate(conj(root.body.quat), plane.rotation_axis);
    let r = axis_angle(axis, angle);
    a.body.quat = quat_mul(r, a.body.quat);
    a.body.pos = rotate(r, a.body.pos);
    let mut b = mirror_subtree(&a, plane.mirror_axis);
    let mut taken = d.names();
    rename_subtree(d, &mut a, &mut taken);
    rename_subtree(d, &mut b, &mut taken);
    let root = d.roots.first_mut()?;
    root.children.push(a);
    root.children.push(b);
    let k = root.children.len();
    Some([vec![0, k - 2], vec![0, k - 1]])
}

/// Replaces the root's child limb `target` of `d` (or appends when `target` is `None`) with
/// a copy of `donor`, renamed to be unique.
pub fn graft(d: &mut Design, donor: &Node, target: Option<usize>) -> Option<()> {
    let mut node = donor.clone();
    if let Some(t) = target {
        // free the names of the limb being replaced
        d.roots.first_mut()?.children.get(t)?;
        d.roots.first_mut()?.children.remove(t);
    }
    let mut taken = d.names();
    rename_subtree(d, &mut node, &mut taken);
    let root = d.roots.first_mut()?;
    match target {
        Some(t) => root.children.insert(t.min(root.children.len()), node),
        None => root.children.push(node),
    }
    Some(())
}

/// Checks a model against the bounds and the structural rules every design must obey: at
/// least one robot body, unique names, every hinge actuated, sizes, gears and ranges within
/// bounds, body count, depth and branching within bounds. Returns every violation.
pub fn check_bounds(model: &Model, bounds: &DesignBounds) -> Result<(), String> {
    let mut problems = Vec::new();
    let nb = model.nbody().saturating_sub(1);
    if nb < bounds.bodies[0] || nb > bounds.bodies[1] {
        problems.push(format!(
            "{nb} bodies (allowed {}..={})",
            bounds.bodies[0], bounds.bodies[1]
        ));
    }
    let depths = body_depths(model);
    if let Some(&d) = depths.iter().max()
        && d > bounds.max_depth
    {
        problems.push(format!("tree depth {d} exceeds {}", bounds.max_depth));
    }
    for body in model.bodies.iter().skip(1) {
        if body.children.len() > bounds.max_children {
            problems.push(format!(
                "body `{}` has {} children (max {})",
                body.name,
                body.children.len(),
                bounds.max_children
            ));
        }
        let range = if body.parent == 0 {
            bounds.root_radius
        } else {
            bounds.radius
        };
        for &g in &body.geoms {
            let geom = &model.geoms[g];
            let r = geom.size[0];
            let tol = 1e-6;
            if matches!(
                geom.kind,
                GeomKind::Capsule | GeomKind::Cylinder | GeomKind::Sphere
            ) && (r < range[0] - tol || r > range[1] + tol)
            {
                problems.push(format!(
                    "geom of body `{}` has radius {r:.4} outside [{}, {}]",
                    body.name, range[0], range[1]
                ));
            }
            if body.parent != 0
                && let Some(l) = limb_length(geom)
                && (l < bounds.limb_length[0] - tol || l > bounds.limb_length[1] + tol)
            {
                problems.push(format!(
                    "limb of body `{}` is {l:.3} m long, outside [{}, {}]",
                    body.name, bounds.limb_length[0], bounds.limb_length[1]
                ));
            }
        }
    }
    let mut names: HashSet<(&'static str, String)> = HashSet::new();
    let mut dup = |kind: &'static str, name: &str, problems: &mut Vec<String>| {
        if !name.is_empty() && !names.insert((kind, name.to_string())) {
            problems.push(format!("{kind} name `{name}` is used twice"));
        }
    };
    for b in &model.bodies {
        dup("body", &b.name, &mut problems);
    }
    for j in &model.joints {
        dup("joint", &j.name, &mut problems);
    }
    for a in &model.actuators {
        dup("actuator", &a.name, &mut problems);
    }
    for (i, j) in model.joints.iter().enumerate() {
        if j.kind == JointKind::Hinge {
            let acts: Vec<&Actuator> = model.actuators.iter().filter(|a| a.joint == i).collect();
            if acts.is_empty() && model.bodies[j.body].parent != 0 {
                problems.push(format!("hinge `{}` has no motor", j.name));
            }
            for a in acts {
                let g = a.gear[0].abs();
                if g < bounds.gear[0] - 1e-6 || g > bounds.gear[1] + 1e-6 {
                    problems.push(format!(
                        "motor on `{}` has gear {g:.1} outside [{}, {}]",
                        j.name, bounds.gear[0], bounds.gear[1]
                    ));
                }
            }
            if j.limited {
                let h = 0.5 * (j.range[1] - j.range[0]);
                if h < bounds.joint_half_range[0] - 1e-6 || h > bounds.joint_half_range[1] + 1e-6 {
                    problems.push(format!(
                        "hinge `{}` range [{:.3}, {:.3}] rad has half-width outside [{:.3}, {:.3}]",
                        j.name,
                        j.range[0],
                        j.range[1],
                        bounds.joint_half_range[0],
                        bounds.joint_half_range[1]
                    ));
                }
            }
        }
    }
    if model.nu == 0 {
        problems.push("the robot has no actuators".into());
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("; "))
    }
}

/// The lowest point of the robot's geoms in the reference configuration (world z), and the
/// height of the highest ground plane; used to refuse edits that push a limb into the floor.
pub fn clearance(model: &Model) -> Option<f64> {
    let collides = |g: &mjcf::Geom| g.contype != 0 || g.conaffinity != 0;
    let ground = model
        .geoms
        .iter()
        .filter(|g| g.body == 0 && g.kind == GeomKind::Plane && collides(g))
        .map(|g| g.pos[2])
        .fold(f64::NEG_INFINITY, f64::max);
    if !ground.is_finite() {
        return None;
    }
    let mut pos = vec![[0.0; 3]; model.nbody()];
    let mut quat = vec![mjcf::QUAT_IDENTITY; model.nbody()];
    let mut lowest = f64::INFINITY;
    for b in 1..model.nbody() {
        let body = &model.bodies[b];
        let p = body.parent;
        pos[b] = add_scaled(pos[p], 1.0, rotate(quat[p], body.pos));
        quat[b] = quat_mul(quat[p], body.quat);
        for &g in &body.geoms {
            let geom = &model.geoms[g];
            if !collides(geom) {
                continue;
            }
            let pts: Vec<Vec3> = match segment(geom) {
                Some((a, c)) => vec![a, c],
                None => vec![geom.pos],
            };
            for q in pts {
                let w = add_scaled(pos[b], 1.0, rotate(quat[b], q));
                lowest = lowest.min(w[2] - geom.size[0]);
            }
        }
    }
    lowest.is_finite().then_some(lowest - ground)
}

/// Raises the whole robot by `dz` (m): the root body moves up and a vertical root slide's
/// reference moves with it, so the robot's reference height and the task's height measure
/// stay consistent.
pub fn lift(d: &mut Design, dz: f64) {
    for r in &mut d.roots {
        r.body.pos[2] += dz;
        for j in &mut r.joints {
            if j.kind == JointKind::Slide && (j.axis[2].abs() - 1.0).abs() < 1e-9 {
                j.reference += dz * j.axis[2].signum();
            }
        }
    }
}
