//! Validation of a model. Always: structure consistent (indices, addresses), names unique,
//! sizes positive, no NaN or infinity, moving bodies with mass — what every model must satisfy
//! to be simulated, passive joints included. With [`ValidateOptions::design`] also the rules
//! for evolvable designs: every hinge/slide joint below the root driven by a motor. Every
//! problem names the element (see [`element_path`]) and, for a model loaded from a file or
//! text, its file, line and column ([`crate::SourceLocations`]); all problems are reported
//! together.

use crate::error::{Diagnostic, MjcfError};
use crate::model::*;
use crate::tree::{ElementRef, element_path};

/// Options of [`validate`]. The default checks the rules every model must satisfy;
/// [`ValidateOptions::design`] adds the rules for designs that evolution varies.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ValidateOptions {
    /// Every hinge and slide joint of a non-root body (one whose parent is not the world) must
    /// be driven by an actuator (default: false; true in [`ValidateOptions::design`]). Root
    /// joints (the free or planar root) may be passive.
    pub require_motors: bool,
    /// Every actuator must have the name of its joint, as in the Transform2Act files
    /// (default: false).
    pub require_motor_names_match: bool,
}

impl ValidateOptions {
    /// The rules for an evolvable design: every hinge/slide below the root has a motor (a
    /// passive joint would be a part the controller cannot use and the operators cannot
    /// reason about).
    pub fn design() -> Self {
        ValidateOptions {
            require_motors: true,
            ..Default::default()
        }
    }
}

struct Problems<'m> {
    model: &'m Model,
    list: Vec<Diagnostic>,
}

impl Problems<'_> {
    fn add(&mut self, e: ElementRef, message: impl Into<String>) {
        let path = element_path(self.model, e);
        let (file, line, column) = match self.model.source.get(self.model, e) {
            Some(l) => (l.file.to_string(), l.line, l.column),
            None => (String::new(), 0, 0),
        };
        self.list.push(Diagnostic {
            file,
            line,
            column,
            path,
            message: message.into(),
        });
    }
    fn push(&mut self, path: String, message: impl Into<String>) {
        self.list.push(Diagnostic {
            file: String::new(),
            line: 0,
            column: 0,
            path,
            message: message.into(),
        });
    }
}

fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// Checks a model; `Ok(())` or every problem found.
pub fn validate(model: &Model, opts: &ValidateOptions) -> Result<(), MjcfError> {
    let mut p = Problems {
        model,
        list: Vec::new(),
    };
    if !structure(model, &mut p) {
        // Indices are broken: the remaining checks would only produce noise.
        return Err(MjcfError::Invalid(p.list));
    }
    names(model, &mut p);
    numbers(model, &mut p);
    motors(model, opts, &mut p);
    if p.list.is_empty() {
        Ok(())
    } else {
        Err(MjcfError::Invalid(p.list))
    }
}

fn structure(m: &Model, p: &mut Problems<'_>) -> bool {
    let before = p.list.len();
    let nb = m.bodies.len();
    if nb == 0 {
        p.push("worldbody".into(), "the model has no world body");
        return false;
    }
    for (i, b) in m.bodies.iter().enumerate().skip(1) {
        if b.parent >= i {
            p.push(
                format!("body #{i}"),
                format!(
                    "parent {} must come before the body (bodies are depth-first)",
                    b.parent
                ),
            );
            continue;
        }
        if !m.bodies[b.parent].children.contains(&i) {
            p.push(
                format!("body #{i}"),
                format!(
                    "body is not listed among its parent's ({}) children",
                    b.parent
                ),
            );
        }
    }
    for (i, b) in m.bodies.iter().enumerate() {
        for &c in &b.children {
            if c >= nb || m.bodies[c].parent != i || c == 0 {
                p.push(
                    format!("body #{i}"),
                    format!("child {c} does not name this body as its parent"),
                );
            }
        }
        for &j in &b.joints {
            if m.joints.get(j).is_none_or(|x| x.body != i) {
                p.push(
                    format!("body #{i}"),
                    format!("joint {j} does not belong to this body"),
                );
            }
        }
        for &g in &b.geoms {
            if m.geoms.get(g).is_none_or(|x| x.body != i) {
                p.push(
                    format!("body #{i}"),
                    format!("geom {g} does not belong to this body"),
                );
            }
        }
        for &s in &b.sites {
            if m.sites.get(s).is_none_or(|x| x.body != i) {
                p.push(
                    format!("body #{i}"),
                    format!("site {s} does not belong to this body"),
                );
            }
        }
    }
    for (j, joint) in m.joints.iter().enumerate() {
        if m.bodies
            .get(joint.body)
            .is_none_or(|b| !b.joints.contains(&j))
        {
            p.push(format!("joint #{j}"), "joint is not listed in its body");
        }
    }
    for (g, geom) in m.geoms.iter().enumerate() {
        if m.bodies
            .get(geom.body)
            .is_none_or(|b| !b.geoms.contains(&g))
        {
            p.push(format!("geom #{g}"), "geom is not listed in its body");
        }
        if let Some(h) = geom.hfield
            && h >= m.hfields.len()
        {
            p.push(
                format!("geom #{g}"),
                format!("height field {h} does not exist"),
            );
        }
    }
    for (s, site) in m.sites.iter().enumerate() {
        if m.bodies
            .get(site.body)
            .is_none_or(|b| !b.sites.contains(&s))
        {
            p.push(format!("site #{s}"), "site is not listed in its body");
        }
    }
    for (a, act) in m.actuators.iter().enumerate() {
        if act.joint >= m.joints.len() {
            p.push(
                format!("actuator #{a}"),
                format!("joint {} does not exist", act.joint),
            );
        }
    }
    if m.passthrough.body_extras.len() > nb {
        p.push(
            "worldbody".into(),
            "passthrough.body_extras has more entries than there are bodies",
        );
    }
    for &(a, b) in &m.contact_excludes {
        if a >= nb || b >= nb {
            p.push(
                "contact/exclude".into(),
                format!("body pair ({a}, {b}) does not exist"),
            );
        }
    }
    if p.list.len() > before {
        return false;
    }
    // Addresses and sizes (stale after an edit until Model::recompile).
    let (mut nq, mut nv) = (0, 0);
    for (j, joint) in m.joints.iter().enumerate() {
        if joint.qpos_adr != nq || joint.dof_adr != nv {
            p.add(
                ElementRef::Joint(j),
                "qpos/dof addresses are stale (call Model::recompile)",
            );
            break;
        }
        nq += joint.kind.nq();
        nv += joint.kind.nv();
    }
    if m.nq != nq || m.nv != nv || m.qpos0.len() != nq || m.nu != m.actuators.len() {
        p.push(
            String::new(),
            "nq/nv/nu/qpos0 do not match the joints and actuators (call Model::recompile)",
        );
    }
    true
}

fn names(m: &Model, p: &mut Problems<'_>) {
    fn dupes<'a>(names: impl Iterator<Item = (usize, &'a str)>) -> Vec<(usize, String)> {
        let mut seen: Vec<&str> = Vec::new();
        let mut out = Vec::new();
        for (i, n) in names {
            if n.is_empty() {
                continue;
            }
            if seen.contains(&n) {
                out.push((i, n.to_string()));
            } else {
                seen.push(n);
            }
        }
        out
    }
    for (i, n) in dupes(
        m.bodies
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b.name.as_str())),
    ) {
        p.add(
            ElementRef::Body(i),
            format!("body name '{n}' is used twice"),
        );
    }
    for (i, n) in dupes(
        m.joints
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b.name.as_str())),
    ) {
        p.add(
            ElementRef::Joint(i),
            format!("joint name '{n}' is used twice"),
        );
    }
    for (i, n) in dupes(
        m.geoms
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b.name.as_str())),
    ) {
        p.add(
            ElementRef::Geom(i),
            format!("geom name '{n}' is used twice"),
        );
    }
    for (i, n) in dupes(
        m.sites
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b.name.as_str())),
    ) {
        p.add(
            ElementRef::Site(i),
            format!("site name '{n}' is used twice"),
        );
    }
    for (i, n) in dupes(
        m.actuators
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b.name.as_str())),
    ) {
        p.add(
            ElementRef::Actuator(i),
            format!("actuator name '{n}' is used twice"),
        );
    }
}

fn numbers(m: &Model, p: &mut Problems<'_>) {
    let o = &m.option;
    if !finite(&[o.timestep, o.density, o.viscosity, o.impratio, o.tolerance])
        || !finite(&o.gravity)
        || !finite(&o.wind)
    {
        p.push("option".into(), "option contains NaN or infinity");
    }
    if o.timestep.is_nan() || o.timestep <= 0.0 {
        p.push(
            "option".into(),
            format!("timestep must be positive (got {})", o.timestep),
        );
    }
    for (i, b) in m.bodies.iter().enumerate().skip(1) {
        if !finite(&b.pos)
            || !finite(&b.quat)
            || !finite(&b.ipos)
            || !finite(&b.iquat)
            || !finite(&b.inertia)
            || !b.mass.is_finite()
            || !b.gravcomp.is_finite()
        {
            p.add(
                ElementRef::Body(i),
                "body frame, mass or inertia contains NaN or infinity",
            );
            continue;
        }
        if b.mass < 0.0 || b.inertia.iter().any(|&x| x < 0.0) {
            p.add(
                ElementRef::Body(i),
                "body mass and inertia must not be negative",
            );
        }
        if !b.joints.is_empty() && !moving_mass_ok(m, i) {
            p.add(
                ElementRef::Body(i),
                "body has joints but no mass or inertia (give it a geom with volume)",
            );
        }
    }
    for (j, joint) in m.joints.iter().enumerate() {
        let nums = [
            joint.reference,
            joint.springref,
            joint.stiffness,
            joint.damping,
            joint.armature,
            joint.frictionloss,
            joint.margin,
        ];
        if !finite(&joint.pos)
            || !finite(&joint.axis)
            || !finite(&joint.range)
            || !finite(&nums)
            || !finite(&joint.solref_limit)
            || !finite(&joint.solimp_limit)
        {
            p.add(ElementRef::Joint(j), "joint contains NaN or infinity");
            continue;
        }
        if matches!(joint.kind, JointKind::Hinge | JointKind::Slide) {
            let n = crate::math::dot(&joint.axis, &joint.axis).sqrt();
            if (n - 1.0).abs() > 1e-9 {
                p.add(
                    ElementRef::Joint(j),
                    format!("joint axis must be a unit vector (length {n})"),
                );
            }
        }
        if joint.limited && joint.kind != JointKind::Ball && joint.range[0] >= joint.range[1] {
            p.add(
                ElementRef::Joint(j),
                format!(
                    "joint range [{}, {}] is empty",
                    joint.range[0], joint.range[1]
                ),
            );
        }
        if joint.armature < 0.0
            || joint.damping < 0.0
            || joint.stiffness < 0.0
            || joint.frictionloss < 0.0
        {
            p.add(
                ElementRef::Joint(j),
                "joint armature, damping, stiffness and frictionloss must not be negative",
            );
        }
    }
    for (g, geom) in m.geoms.iter().enumerate() {
        let nums = [geom.mass, geom.density, geom.margin, geom.gap, geom.solmix];
        if !finite(&geom.size)
            || !finite(&geom.pos)
            || !finite(&geom.quat)
            || !finite(&nums)
            || !finite(&geom.friction)
            || !finite(&geom.solref)
            || !finite(&geom.solimp)
            || !finite(&geom.rgba)
            || geom.fromto.is_some_and(|f| !finite(&f))
        {
            p.add(ElementRef::Geom(g), "geom contains NaN or infinity");
            continue;
        }
        let n = match geom.kind {
            GeomKind::Plane | GeomKind::HField => 0,
            GeomKind::Sphere => 1,
            GeomKind::Capsule | GeomKind::Cylinder => 2,
            GeomKind::Ellipsoid | GeomKind::Box => 3,
        };
        if geom.size.iter().take(n).any(|&s| s <= 0.0) {
            p.add(
                ElementRef::Geom(g),
                format!(
                    "geom size {:?} must be positive in its first {n} entries",
                    geom.size
                ),
            );
        }
        if geom.kind == GeomKind::Plane && geom.size[2] <= 0.0 {
            p.add(ElementRef::Geom(g), "a plane's size[2] must be positive");
        }
        if geom.kind == GeomKind::HField && geom.hfield.is_none() {
            p.add(ElementRef::Geom(g), "an hfield geom needs a height field");
        }
        if geom.mass < 0.0 || geom.density < 0.0 {
            p.add(
                ElementRef::Geom(g),
                "geom mass and density must not be negative",
            );
        }
        if ![1, 3, 4, 6].contains(&geom.condim) {
            p.add(
                ElementRef::Geom(g),
                format!("condim {} must be 1, 3, 4 or 6", geom.condim),
            );
        }
    }
    for (s, site) in m.sites.iter().enumerate() {
        if !finite(&site.pos) || !finite(&site.quat) {
            p.add(ElementRef::Site(s), "site contains NaN or infinity");
        }
    }
    for (h, hf) in m.hfields.iter().enumerate() {
        if !finite(&hf.size) || hf.size.iter().any(|&x| x <= 0.0) {
            p.add(
                ElementRef::HField(h),
                "height-field sizes must be positive and finite",
            );
        }
        if hf.data.len() != hf.nrow * hf.ncol || hf.data.iter().any(|x| !x.is_finite()) {
            p.add(
                ElementRef::HField(h),
                "height-field data must have nrow × ncol finite values",
            );
        }
    }
    for (a, act) in m.actuators.iter().enumerate() {
        if !finite(&act.gear) || !finite(&act.ctrlrange) || !finite(&act.forcerange) {
            p.add(ElementRef::Actuator(a), "actuator contains NaN or infinity");
            continue;
        }
        if act.ctrllimited && act.ctrlrange[0] >= act.ctrlrange[1] {
            p.add(
                ElementRef::Actuator(a),
                format!(
                    "ctrlrange [{}, {}] is empty",
                    act.ctrlrange[0], act.ctrlrange[1]
                ),
            );
        }
        if act.forcelimited && act.forcerange[0] >= act.forcerange[1] {
            p.add(
                ElementRef::Actuator(a),
                format!(
                    "forcerange [{}, {}] is empty",
                    act.forcerange[0], act.forcerange[1]
                ),
            );
        }
        if act.gear[0] == 0.0 {
            p.add(
                ElementRef::Actuator(a),
                "gear[0] is 0: the motor has no effect",
            );
        }
        if let Some(j) = m.joints.get(act.joint)
            && !matches!(j.kind, JointKind::Hinge | JointKind::Slide)
        {
            p.add(
                ElementRef::Actuator(a),
                "motors can only drive hinge and slide joints",
            );
        }
    }
}

fn moving_mass_ok(m: &Model, body: usize) -> bool {
    let b = &m.bodies[body];
    if b.mass >= 1e-15 && b.inertia.iter().all(|&x| x >= 1e-15) {
        return true;
    }
    b.children
        .iter()
        .any(|&c| m.bodies[c].joints.is_empty() && moving_mass_ok(m, c))
}

fn motors(m: &Model, opts: &ValidateOptions, p: &mut Problems<'_>) {
    for (j, joint) in m.joints.iter().enumerate() {
        if !matches!(joint.kind, JointKind::Hinge | JointKind::Slide) {
            continue;
        }
        let root = m.bodies[joint.body].parent == 0;
        let driven: Vec<&Actuator> = m.actuators.iter().filter(|a| a.joint == j).collect();
        if opts.require_motors && !root && driven.is_empty() {
            p.add(
                ElementRef::Joint(j),
                format!(
                    "joint '{}' has no motor (every hinge/slide below the root needs one)",
                    joint.name
                ),
            );
        }
    }
    if opts.require_motor_names_match {
        for (a, act) in m.actuators.iter().enumerate() {
            let jn = m.joints.get(act.joint).map_or("", |j| j.name.as_str());
            if act.name != jn {
                p.add(
                    ElementRef::Actuator(a),
                    format!(
                        "actuator name '{}' does not match its joint '{jn}'",
                        act.name
                    ),
                );
            }
        }
    }
}
