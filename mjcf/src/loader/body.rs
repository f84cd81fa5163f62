//! `<worldbody>` and `<body>` trees: body frames, `<inertial>`, joints, geoms (with `fromto`),
//! sites, cameras and lights; then each body's mass, centre of mass and principal inertia from
//! its geoms, exactly as MuJoCo's compiler computes them.

use super::{Builder, own_items, raw};
use crate::attrs::{Reader, Tri};
use crate::defaults::{Kind, MAIN};
use crate::inertia::{geom_inertia, geom_volume};
use crate::math::{self, EPS};
use crate::model::*;
use crate::xml::{Element, MAX_DEPTH, bump, join_path};

const ORIENTATIONS: [&str; 4] = ["axisangle", "xyaxes", "zaxis", "euler"];

impl<'c, 'a> Builder<'c, 'a> {
    pub(super) fn worldbody(&mut self, elem: &Element, path: &str) {
        for a in &elem.attrs {
            self.ctx.error(
                a.pos,
                path,
                format!("<worldbody> cannot have attributes (found '{}')", a.name),
            );
        }
        self.body_contents(elem, 0, MAIN, path, 0);
    }

    /// Reads the orientation of a frame (`quat` or one alternative); `None` if absent.
    pub(crate) fn orientation(&self, r: &Reader<'_, '_>) -> Option<Quat> {
        let given: Vec<&str> = std::iter::once("quat")
            .chain(ORIENTATIONS)
            .filter(|a| r.has_own(a) || r.has(a))
            .collect();
        if given.len() > 1 {
            r.error(
                Some(given[1]),
                format!(
                    "multiple orientations given ({}); use only one of quat, axisangle, xyaxes, zaxis, euler",
                    given.join(", ")
                ),
            );
            return None;
        }
        let which = *given.first()?;
        let deg = if self.settings.degree {
            math::PI / 180.0
        } else {
            1.0
        };
        match which {
            "quat" => {
                let mut q = r.vec::<4>("quat")?;
                if q == [0.0; 4] {
                    r.error(Some("quat"), "zero quaternion is not allowed");
                    return None;
                }
                math::normalize(&mut q);
                Some(q)
            }
            "axisangle" => {
                let v = r.vec::<4>("axisangle")?;
                let q = math::axis_angle_to_quat(&[v[0], v[1], v[2]], v[3] * deg);
                if q.is_none() {
                    r.error(Some("axisangle"), "axisangle: the axis is too short");
                }
                q
            }
            "xyaxes" => {
                let v = r.vec::<6>("xyaxes")?;
                match math::xyaxes_to_quat(&v) {
                    Ok(q) => Some(q),
                    Err(e) => {
                        r.error(Some("xyaxes"), format!("xyaxes: {e}"));
                        None
                    }
                }
            }
            "zaxis" => {
                let v = r.vec::<3>("zaxis")?;
                let q = math::zaxis_to_quat(&v);
                if q.is_none() {
                    r.error(Some("zaxis"), "zaxis is too short");
                }
                q
            }
            _ => {
                let v = r.vec::<3>("euler")?;
                let e = [v[0] * deg, v[1] * deg, v[2] * deg];
                math::euler_to_quat(&e, &self.settings.eulerseq)
            }
        }
    }

    /// Children of a body (or the world): first joints, geoms, sites, cameras, lights and the
    /// inertial; then the body's mass properties; then child bodies (so that element numbering
    /// follows body order, as in MuJoCo).
    fn body_contents(
        &mut self,
        elem: &Element,
        body: usize,
        class: usize,
        path: &str,
        depth: usize,
    ) {
        if body != 0 && elem.children.iter().any(|c| c.tag == "inertial") {
            // Geoms infer their mass only without an explicit inertial; it may come later.
            self.model.bodies[body].explicit_inertial = true;
        }
        let mut counts = Vec::new();
        let mut inertial: Option<(&Element, String)> = None;
        let mut child_bodies = Vec::new();
        for child in &elem.children {
            let name = child.attr("name").map(|a| a.value.as_str());
            let index = bump(&mut counts, &child.tag);
            let cpath = join_path(path, &child.tag, name, index);
            let cclass = self.class_of(child, &cpath, class);
            match child.tag.as_str() {
                "body" => child_bodies.push((child, cpath)),
                "inertial" => {
                    if body == 0 {
                        self.ctx
                            .error(child.pos, &cpath, "the world body cannot have <inertial>");
                    } else if inertial.is_some() {
                        self.ctx
                            .error(child.pos, &cpath, "more than one <inertial> in a body");
                    } else {
                        inertial = Some((child, cpath));
                    }
                }
                "joint" | "freejoint" => {
                    if body == 0 {
                        self.ctx
                            .error(child.pos, &cpath, "the world body cannot have joints");
                        continue;
                    }
                    self.joint(child, body, cclass, &cpath);
                }
                "geom" => self.geom(child, body, cclass, &cpath),
                "site" => self.site(child, body, cclass, &cpath),
                "camera" => self.camera_or_light(child, body, cclass, Kind::Camera, &cpath),
                "light" => self.camera_or_light(child, body, cclass, Kind::Light, &cpath),
                "frame" | "replicate" | "attach" | "composite" | "flexcomp" | "plugin" => {
                    self.ctx.error(
                        child.pos,
                        &cpath,
                        format!("<{}> inside bodies is not supported", child.tag),
                    );
                }
                other => self.ctx.error(
                    child.pos,
                    &cpath,
                    format!("unknown element <{other}> in a body"),
                ),
            }
        }
        if body != 0 {
            self.body_inertia(body, inertial.as_ref().map(|(e, p)| (*e, p.as_str())));
        }
        for (child, cpath) in child_bodies {
            if depth + 1 >= MAX_DEPTH {
                self.ctx.error(child.pos, &cpath, "bodies nested too deep");
                continue;
            }
            self.body(child, body, class, &cpath, depth + 1);
        }
    }

    fn body(&mut self, elem: &Element, parent: usize, class: usize, path: &str, depth: usize) {
        let r = Reader::new(self.ctx, "body", path, elem.pos, own_items(elem));
        let name = r.str("name").unwrap_or_default();
        if !name.is_empty() && self.model.body_id(&name).is_some() {
            r.error(Some("name"), format!("repeated body name '{name}'"));
        }
        let mut child_class = class;
        if let Some(cc) = r.str("childclass") {
            match self.defaults.find(&cc) {
                Some(id) => child_class = id,
                None => r.error(
                    Some("childclass"),
                    format!("unknown default childclass '{cc}'"),
                ),
            }
        }
        if r.bool("mocap") == Some(true) {
            r.error(Some("mocap"), "mocap bodies are not supported");
        }
        let pos = r.vec::<3>("pos").unwrap_or([0.0; 3]);
        let quat = self.orientation(&r).unwrap_or(QUAT_IDENTITY);
        let gravcomp = r.f64("gravcomp").unwrap_or(0.0);
        r.accept(&["user", "sleep", "simple"]);
        r.finish();
        let id = self.model.bodies.len();
        self.model.bodies.push(Body {
            name,
            parent,
            pos,
            quat,
            mass: 0.0,
            ipos: [0.0; 3],
            iquat: QUAT_IDENTITY,
            inertia: [0.0; 3],
            explicit_inertial: false,
            joints: Vec::new(),
            geoms: Vec::new(),
            sites: Vec::new(),
            children: Vec::new(),
            gravcomp,
        });
        self.model.passthrough.body_extras.push(Vec::new());
        self.body_src.push((elem.pos, path.to_string()));
        self.model.bodies[parent].children.push(id);
        self.body_contents(elem, id, child_class, path, depth);
    }

    fn joint(&mut self, elem: &Element, body: usize, class: usize, path: &str) {
        let free_tag = elem.tag == "freejoint";
        // <freejoint> ignores default classes (MuJoCo).
        let items = if free_tag {
            own_items(elem)
        } else {
            self.merged(elem, class, Kind::Joint)
        };
        let r = Reader::new(self.ctx, &elem.tag, path, elem.pos, items);
        let name = r.str("name").unwrap_or_default();
        if !name.is_empty() && self.model.joint_id(&name).is_some() {
            r.error(Some("name"), format!("repeated joint name '{name}'"));
        }
        if free_tag {
            if r.keyword("align", &[("false", 0), ("true", 1), ("auto", 2)]) == Some(1) {
                r.error(
                    Some("align"),
                    "free-joint alignment (align=\"true\") is not supported",
                );
            }
            r.accept(&["group"]);
            r.finish();
            self.push_joint(
                Joint {
                    name,
                    kind: JointKind::Free,
                    body,
                    pos: [0.0; 3],
                    axis: [0.0, 0.0, 1.0],
                    limited: false,
                    range: [0.0; 2],
                    reference: 0.0,
                    springref: 0.0,
                    stiffness: 0.0,
                    damping: 0.0,
                    armature: 0.0,
                    frictionloss: 0.0,
                    margin: 0.0,
                    solref_limit: DEFAULT_SOLREF,
                    solimp_limit: DEFAULT_SOLIMP,
                    qpos_adr: 0,
                    dof_adr: 0,
                },
                elem,
                path,
            );
            return;
        }
        let kind = r
            .keyword(
                "type",
                &[
                    ("free", JointKind::Free),
                    ("ball", JointKind::Ball),
                    ("slide", JointKind::Slide),
                    ("hinge", JointKind::Hinge),
                ],
            )
            .unwrap_or(JointKind::Hinge);
        let mut pos = r.vec::<3>("pos").unwrap_or([0.0; 3]);
        let mut axis = r.vec::<3>("axis").unwrap_or([0.0, 0.0, 1.0]);
        let limited_attr = r.tri("limited").unwrap_or(Tri::Auto);
        let mut range = r.vec::<2>("range").unwrap_or([0.0; 2]);
        let mut reference = r.f64("ref").unwrap_or(0.0);
        let mut springref = r.f64("springref").unwrap_or(0.0);
        let stiffness = self.poly(&r, "stiffness");
        let damping = self.poly(&r, "damping");
        let armature = r.f64("armature").unwrap_or(0.0);
        let frictionloss = r.f64("frictionloss").unwrap_or(0.0);
        let margin = r.f64("margin").unwrap_or(0.0);
        let (solref_limit, _) = r.partial("solreflimit", DEFAULT_SOLREF);
        let (solimp_limit, _) = r.partial("solimplimit", DEFAULT_SOLIMP);
        for (attr, default) in [
            ("solreffriction", &DEFAULT_SOLREF[..]),
            ("solimpfriction", &DEFAULT_SOLIMP[..]),
        ] {
            if r.has(attr) {
                let given: Vec<f64> = r
                    .str(attr)
                    .unwrap_or_default()
                    .split_whitespace()
                    .filter_map(|t| t.parse().ok())
                    .collect();
                if given.iter().zip(default).any(|(a, b)| a != b) {
                    r.error(
                        Some(attr),
                        format!("joint {attr} is not supported (only the default)"),
                    );
                }
            }
        }
        if let Some(sd) = r.vec::<2>("springdamper")
            && sd != [0.0, 0.0]
        {
            r.error(
                Some("springdamper"),
                "joint springdamper is not supported; give stiffness and damping",
            );
        }
        let afl = r.tri("actuatorfrclimited").unwrap_or(Tri::Auto);
        let afr = r.vec::<2>("actuatorfrcrange").unwrap_or([0.0; 2]);
        if afl == Tri::True || (afl == Tri::Auto && afr[0] < afr[1] && self.settings.autolimits) {
            r.error(
                Some("actuatorfrcrange"),
                "joint actuator force limits (actuatorfrcrange) are not supported; use the motor's forcerange",
            );
        }
        if r.bool("actuatorgravcomp") == Some(true) {
            r.error(
                Some("actuatorgravcomp"),
                "actuatorgravcomp is not supported",
            );
        }
        if r.keyword("align", &[("false", 0), ("true", 1), ("auto", 2)]) == Some(1) {
            r.error(
                Some("align"),
                "free-joint alignment (align=\"true\") is not supported",
            );
        }
        r.accept(&["group", "user"]);

        // Compile (MuJoCo's mjCJoint::Compile).
        let mut limited = false;
        if kind == JointKind::Free {
            if limited_attr == Tri::True {
                r.error(Some("limited"), "a free joint cannot be limited");
            }
        } else {
            let has_range = range != [0.0, 0.0];
            if limited_attr == Tri::Auto && !self.settings.autolimits && has_range {
                r.error(
                    Some("range"),
                    "joint has 'range' but not 'limited': set compiler autolimits=\"true\", give \
                     limited=\"true\" or \"false\", or remove 'range'",
                );
            }
            limited =
                limited_attr == Tri::True || (limited_attr == Tri::Auto && range[0] < range[1]);
        }
        if limited {
            if kind != JointKind::Ball && range[0] >= range[1] {
                r.error(
                    Some("range"),
                    format!(
                        "joint range [{}, {}]: range[0] must be smaller than range[1]",
                        range[0], range[1]
                    ),
                );
            }
            if kind == JointKind::Ball && range[0] != 0.0 {
                r.error(Some("range"), "a ball joint's range[0] must be 0");
            }
            if self.settings.degree && matches!(kind, JointKind::Hinge | JointKind::Ball) {
                for x in range.iter_mut() {
                    if *x != 0.0 {
                        *x *= math::PI / 180.0;
                    }
                }
            }
        }
        if matches!(kind, JointKind::Free | JointKind::Ball) {
            axis = [0.0, 0.0, 1.0];
        }
        if math::normalize(&mut axis) < EPS {
            r.error(Some("axis"), "joint axis is too short (zero vector)");
        }
        if kind == JointKind::Free {
            pos = [0.0; 3];
        }
        if kind == JointKind::Hinge && self.settings.degree {
            reference *= math::PI / 180.0;
            springref *= math::PI / 180.0;
        }
        r.finish();
        self.push_joint(
            Joint {
                name,
                kind,
                body,
                pos,
                axis,
                limited,
                range,
                reference,
                springref,
                stiffness,
                damping,
                armature,
                frictionloss,
                margin,
                solref_limit,
                solimp_limit,
                qpos_adr: 0,
                dof_adr: 0,
            },
            elem,
            path,
        );
    }

    /// First coefficient of a polynomial attribute (`stiffness`, `damping`); higher
    /// coefficients must be zero.
    fn poly(&self, r: &Reader<'_, '_>, attr: &str) -> f64 {
        let (v, _) = r.partial(attr, [0.0; 4]);
        if v[1..].iter().any(|&x| x != 0.0) {
            r.error(
                Some(attr),
                format!("polynomial joint {attr} (more than one coefficient) is not supported"),
            );
        }
        v[0]
    }

    fn push_joint(&mut self, j: Joint, elem: &Element, path: &str) {
        let body = j.body;
        let id = self.model.joints.len();
        // MuJoCo's per-body checks: at most 6 DoFs, no rotation after a ball joint.
        let b = &self.model.bodies[body];
        let dofs: usize = b
            .joints
            .iter()
            .map(|&k| self.model.joints[k].kind.nv())
            .sum();
        if dofs + j.kind.nv() > 6 {
            self.ctx
                .error(elem.pos, path, "more than 6 degrees of freedom in one body");
        }
        let has_ball = b
            .joints
            .iter()
            .any(|&k| self.model.joints[k].kind == JointKind::Ball);
        if has_ball && matches!(j.kind, JointKind::Ball | JointKind::Hinge) {
            self.ctx.error(
                elem.pos,
                path,
                "a ball joint cannot be followed by a rotation in the same body",
            );
        }
        self.model.joints.push(j);
        self.model.bodies[body].joints.push(id);
        self.joint_src.push((elem.pos, path.to_string()));
    }

    fn geom(&mut self, elem: &Element, body: usize, class: usize, path: &str) {
        let items = self.merged(elem, class, Kind::Geom);
        let r = Reader::new(self.ctx, "geom", path, elem.pos, items);
        let name = r.str("name").unwrap_or_default();
        if !name.is_empty() && self.model.geom_id(&name).is_some() {
            r.error(Some("name"), format!("repeated geom name '{name}'"));
        }
        let kind = geom_kind(&r);
        let (mut g, read) = self.read_geom(&r, elem, path, name, kind, body);

        // Compile (MuJoCo's mjCGeom::Compile).
        g.hfield = self.geom_hfield(&r, &read.hfield_name, kind);
        if let Some(ft) = read.fromto {
            geom_fromto_frame(&r, &ft, read.alt, &mut g);
        }
        let sizes_ok = self.check_geom_size(&r, &mut g);
        let inertia = if sizes_ok {
            self.geom_mass(&r, &mut g, read.mass_attr)
        } else {
            [0.0; 3]
        };
        r.finish();
        g.fromto = read
            .fromto
            .or_else(|| exact_fromto(kind, &g.pos, &g.quat, &g.size));
        let id = self.model.geoms.len();
        self.model.geoms.push(g);
        self.geom_inertia.push(inertia);
        self.geom_src.push((elem.pos, path.to_string()));
        self.model.bodies[body].geoms.push(id);
    }

    /// Reads a `<geom>`'s attributes (in the order MuJoCo's reader does) into a
    /// geom that is not compiled yet, plus the attributes compilation consumes.
    fn read_geom(
        &mut self,
        r: &Reader<'_, '_>,
        elem: &Element,
        path: &str,
        name: String,
        kind: GeomKind,
        body: usize,
    ) -> (Geom, GeomRead) {
        let (size, _) = r.partial("size", [0.0; 3]);
        let contype = self.nonneg(r, "contype", 1);
        let conaffinity = self.nonneg(r, "conaffinity", 1);
        let condim = self.nonneg(r, "condim", 3);
        if ![1, 3, 4, 6].contains(&condim) {
            r.error(
                Some("condim"),
                format!("condim {condim} is invalid (expected 1, 3, 4 or 6)"),
            );
        }
        let group = r.int("group").unwrap_or(0) as i32;
        let priority = r.int("priority").unwrap_or(0) as i32;
        let (friction, _) = r.partial("friction", [1.0, 0.005, 0.0001]);
        let mass_attr = r.f64("mass");
        let density = r.f64("density").unwrap_or(1000.0);
        if r.bool("shellinertia") == Some(true) {
            r.error(Some("shellinertia"), "shell inertia is not supported");
        }
        let solmix = r.f64("solmix").unwrap_or(1.0);
        let (solref, _) = r.partial("solref", DEFAULT_SOLREF);
        let (solimp, _) = r.partial("solimp", DEFAULT_SOLIMP);
        let margin = r.f64("margin").unwrap_or(0.0);
        let gap = r.f64("gap").unwrap_or(0.0);
        let rgba = r.vec::<4>("rgba").unwrap_or([0.5, 0.5, 0.5, 1.0]);
        let material = r.str("material");
        if let Some(mat) = &material {
            self.want(
                elem.pos,
                path,
                "material",
                super::refs::RefKind::Material,
                mat,
            );
        }
        let hfield_name = r.str("hfield");
        let fromto = r.vec::<6>("fromto");
        let pos = r.vec::<3>("pos").unwrap_or([0.0; 3]);
        let alt = self.orientation(r);
        reject_unsupported_geom_attrs(r);
        let geom = Geom {
            name,
            kind,
            body,
            size,
            pos,
            quat: alt.unwrap_or(QUAT_IDENTITY),
            fromto: None,
            mass: 0.0,
            density,
            friction,
            contype,
            conaffinity,
            condim,
            priority,
            margin,
            gap,
            solref,
            solimp,
            solmix,
            hfield: None,
            rgba,
            material,
            group,
        };
        let read = GeomRead {
            mass_attr,
            hfield_name,
            fromto,
            alt,
        };
        (geom, read)
    }

    /// Resolves the `hfield` attribute, which only `type="hfield"` geoms have.
    fn geom_hfield(
        &self,
        r: &Reader<'_, '_>,
        hfield_name: &Option<String>,
        kind: GeomKind,
    ) -> Option<usize> {
        match (hfield_name, kind) {
            (Some(h), GeomKind::HField) => match self.hfield_ids.get(h) {
                Some(&id) => Some(id),
                None => {
                    r.error(Some("hfield"), format!("no <hfield> asset named '{h}'"));
                    None
                }
            },
            (None, GeomKind::HField) => {
                r.error(None, "an hfield geom needs an 'hfield' attribute");
                None
            }
            (Some(_), _) => {
                r.error(
                    Some("hfield"),
                    "'hfield' is only allowed on type=\"hfield\" geoms",
                );
                None
            }
            (None, _) => None,
        }
    }

    /// Checks the sizes the geom's type uses (zeroing the others) and takes an
    /// hfield geom's size from its asset. Returns whether no size was rejected.
    fn check_geom_size(&self, r: &Reader<'_, '_>, g: &mut Geom) -> bool {
        let errors_before = self.ctx.diags.borrow().len();
        let kind = g.kind;
        let nsize = match kind {
            GeomKind::Plane | GeomKind::HField => 0,
            GeomKind::Sphere => 1,
            GeomKind::Capsule | GeomKind::Cylinder => 2,
            GeomKind::Ellipsoid | GeomKind::Box => 3,
        };
        if kind == GeomKind::Plane {
            if g.size[2] <= 0.0 {
                r.error(
                    Some("size"),
                    "a plane's size[2] (grid spacing) must be positive",
                );
            }
        } else {
            for (i, s) in g.size.iter().enumerate().take(nsize) {
                if *s <= 0.0 {
                    r.error(
                        Some("size"),
                        format!(
                            "size[{i}] of a {} geom must be positive (got {s})",
                            kind.mjcf_name()
                        ),
                    );
                }
            }
            for s in g.size.iter_mut().skip(nsize) {
                *s = 0.0;
            }
        }
        if let Some(h) = g.hfield {
            let hs = self.model.hfields[h].size;
            g.size = [hs[0], hs[1], 0.25 * hs[2] + 0.5 * hs[3]];
        }
        // No mass from a geom whose sizes were just rejected (it would only add noise).
        self.ctx.diags.borrow().len() == errors_before
    }

    /// Infers the geom's mass and density (from `mass`, or `density` × volume)
    /// when it contributes to its body's inertia; returns its principal inertia.
    fn geom_mass(&self, r: &Reader<'_, '_>, g: &mut Geom, mass_attr: Option<f64>) -> [f64; 3] {
        let b = &self.model.bodies[g.body];
        let infer = g.body > 0
            && (!b.explicit_inertial || self.settings.inertia_from_geom == InertiaFromGeom::True)
            && (0..=5).contains(&g.group);
        let mut inertia = [0.0; 3];
        if !infer {
            return inertia;
        }
        let (kind, size) = (g.kind, g.size);
        let volume = geom_volume(kind, &size);
        match mass_attr {
            Some(0.0) => {
                g.density = 0.0;
            }
            Some(m) => {
                if volume > EPS {
                    g.mass = m;
                    g.density = m / volume;
                    inertia = geom_inertia(kind, &size, g.mass);
                } else {
                    // MuJoCo silently drops the mass of such a geom; that is never meant.
                    r.error(
                        Some("mass"),
                        format!(
                            "the geom's volume ({volume:e} m³) is too small for its mass to be used (at least 1e-14 m³)"
                        ),
                    );
                }
            }
            None => {
                if g.density != 0.0 {
                    g.mass = g.density * volume;
                    inertia = geom_inertia(kind, &size, g.mass);
                }
            }
        }
        if g.mass < 0.0 || g.density < 0.0 || inertia.iter().any(|&x| x < 0.0) {
            r.error(None, "geom mass, inertia or density is negative");
        }
        inertia
    }

    fn nonneg(&self, r: &Reader<'_, '_>, attr: &str, default: u32) -> u32 {
        match r.int(attr) {
            Some(v) if (0..=i64::from(u32::MAX)).contains(&v) => v as u32,
            Some(v) => {
                r.error(
                    Some(attr),
                    format!("{attr} must be a non-negative integer (got {v})"),
                );
                default
            }
            None => default,
        }
    }

    fn site(&mut self, elem: &Element, body: usize, class: usize, path: &str) {
        let items = self.merged(elem, class, Kind::Site);
        let r = Reader::new(self.ctx, "site", path, elem.pos, items);
        let name = r.str("name").unwrap_or_default();
        if !name.is_empty() && self.model.sites.iter().any(|s| s.name == name) {
            r.error(Some("name"), format!("repeated site name '{name}'"));
        }
        let kind = r
            .keyword(
                "type",
                &[
                    ("sphere", GeomKind::Sphere),
                    ("capsule", GeomKind::Capsule),
                    ("ellipsoid", GeomKind::Ellipsoid),
                    ("cylinder", GeomKind::Cylinder),
                    ("box", GeomKind::Box),
                ],
            )
            .unwrap_or(GeomKind::Sphere);
        let mut pos = r.vec::<3>("pos").unwrap_or([0.0; 3]);
        let alt = self.orientation(&r);
        let mut quat = alt.unwrap_or(QUAT_IDENTITY);
        let fromto = r.vec::<6>("fromto");
        let (mut size, nsize) = r.partial("size", [0.005; 3]);
        if let Some(ft) = fromto {
            if !matches!(
                kind,
                GeomKind::Capsule | GeomKind::Cylinder | GeomKind::Ellipsoid | GeomKind::Box
            ) {
                r.error(
                    Some("fromto"),
                    "fromto needs a capsule, cylinder, box or ellipsoid site",
                );
            }
            match fromto_frame(&ft, kind, &mut size) {
                Some((p, q)) => {
                    pos = p;
                    quat = q;
                }
                None => r.error(Some("fromto"), "the fromto points are (nearly) the same"),
            }
        }
        let mut attrs: Vec<(String, String)> = r
            .rest()
            .into_iter()
            .filter(|(n, _)| {
                !matches!(n.as_str(), "name" | "pos" | "quat" | "fromto" | "size")
                    && !ORIENTATIONS.contains(&n.as_str())
            })
            .collect();
        if nsize > 0 || fromto.is_some() {
            let text = size
                .iter()
                .map(|x| crate::writer::num(*x))
                .collect::<Vec<_>>()
                .join(" ");
            attrs.push(("size".into(), text));
        }
        attrs.sort_by(|a, b| a.0.cmp(&b.0));
        if let Some((_, mat)) = attrs.iter().find(|(n, _)| n == "material") {
            let mat = mat.clone();
            self.want(
                elem.pos,
                path,
                "material",
                super::refs::RefKind::Material,
                &mat,
            );
        }
        r.finish();
        let id = self.model.sites.len();
        self.site_pos.push(elem.pos);
        self.model.sites.push(Site {
            name,
            body,
            pos,
            quat,
            attrs,
        });
        self.model.bodies[body].sites.push(id);
    }

    fn camera_or_light(
        &mut self,
        elem: &Element,
        body: usize,
        class: usize,
        kind: Kind,
        path: &str,
    ) {
        let items = self.merged(elem, class, kind);
        let r = Reader::new(self.ctx, &elem.tag, path, elem.pos, items);
        let quat = if kind == Kind::Camera {
            self.orientation(&r)
        } else {
            None
        };
        let mut attrs: Vec<(String, String)> = r
            .rest()
            .into_iter()
            .filter(|(n, _)| n != "quat" && !ORIENTATIONS.contains(&n.as_str()))
            .collect();
        if let Some((_, t)) = attrs.iter().find(|(n, _)| n == "target") {
            let t = t.clone();
            self.want(elem.pos, path, "target", super::refs::RefKind::Body, &t);
        }
        if let Some((_, mat)) = attrs.iter().find(|(n, _)| n == "material") {
            let mat = mat.clone();
            self.want(
                elem.pos,
                path,
                "material",
                super::refs::RefKind::Material,
                &mat,
            );
        }
        if let Some(q) = quat {
            attrs.push((
                "quat".into(),
                q.iter()
                    .map(|x| crate::writer::num(*x))
                    .collect::<Vec<_>>()
                    .join(" "),
            ));
        }
        r.finish();
        for c in &elem.children {
            self.ctx.error(
                c.pos,
                path,
                format!("<{}> cannot have child elements", elem.tag),
            );
        }
        let _ = raw;
        self.model.passthrough.body_extras[body].push(RawElement {
            tag: elem.tag.clone(),
            attrs,
            children: Vec::new(),
        });
    }

    /// Mass, centre of mass and principal inertia of a body (MuJoCo's order: explicit
    /// `<inertial>` unless `inertiafromgeom="true"`, else from the geoms).
    fn body_inertia(&mut self, body: usize, inertial: Option<(&Element, &str)>) {
        let ifg = self.settings.inertia_from_geom;
        let mut explicit: Option<(Vec3, Quat, f64, Vec3)> = None;
        if let Some((elem, path)) = inertial {
            let r = Reader::new(self.ctx, "inertial", path, elem.pos, own_items(elem));
            let ipos = r.vec::<3>("pos");
            if ipos.is_none() && !r.has("pos") {
                r.error(None, "<inertial> needs 'pos'");
            }
            let mass = r.f64("mass");
            if mass.is_none() && !r.has("mass") {
                r.error(None, "<inertial> needs 'mass'");
            }
            let diag = r.vec::<3>("diaginertia");
            let full = r.vec::<6>("fullinertia");
            let alt = self.orientation(&r);
            let (iquat, inertia) = match (full, diag) {
                (Some(_), Some(_)) => {
                    r.error(
                        Some("fullinertia"),
                        "give either fullinertia or diaginertia, not both",
                    );
                    (QUAT_IDENTITY, [0.0; 3])
                }
                (Some(f), None) => {
                    if alt.is_some() {
                        r.error(
                            Some("fullinertia"),
                            "fullinertia and an inertial orientation cannot both be given",
                        );
                    }
                    match math::principal_inertia(&f) {
                        Ok(v) => v,
                        Err(e) => {
                            r.error(Some("fullinertia"), format!("fullinertia: {e}"));
                            (QUAT_IDENTITY, [0.0; 3])
                        }
                    }
                }
                (None, d) => (alt.unwrap_or(QUAT_IDENTITY), d.unwrap_or([0.0; 3])),
            };
            r.finish();
            explicit = Some((
                ipos.unwrap_or([0.0; 3]),
                iquat,
                mass.unwrap_or(0.0),
                inertia,
            ));
        }
        let b = &mut self.model.bodies[body];
        b.explicit_inertial = explicit.is_some();
        let from_geoms =
            ifg == InertiaFromGeom::True || (explicit.is_none() && ifg == InertiaFromGeom::Auto);
        let mut defined = false;
        if let Some((ipos, iquat, mass, inertia)) = explicit {
            let mut iq = iquat;
            math::normalize(&mut iq);
            b.ipos = ipos;
            b.iquat = iq;
            b.mass = mass;
            b.inertia = inertia;
            defined = true;
        }
        if from_geoms {
            let sel: Vec<usize> = b
                .geoms
                .iter()
                .copied()
                .filter(|&g| {
                    let geom = &self.model.geoms[g];
                    (0..=5).contains(&geom.group) && geom.mass > EPS
                })
                .collect();
            let geoms = &self.model.geoms;
            if sel.len() == 1 {
                let g = &geoms[sel[0]];
                b.ipos = g.pos;
                b.iquat = g.quat;
                b.mass = g.mass;
                b.inertia = self.geom_inertia[sel[0]];
                defined = true;
            } else if sel.len() > 1 {
                let mut mass = 0.0;
                let mut com = [0.0; 3];
                for &g in &sel {
                    let geom = &geoms[g];
                    mass += geom.mass;
                    for (c, p) in com.iter_mut().zip(geom.pos) {
                        *c += geom.mass * p;
                    }
                }
                let ipos = [com[0] / mass, com[1] / mass, com[2] / mass];
                let mut total = [0.0; 6];
                for &g in &sel {
                    let geom = &geoms[g];
                    let d = [
                        geom.pos[0] - ipos[0],
                        geom.pos[1] - ipos[1],
                        geom.pos[2] - ipos[2],
                    ];
                    let i0 = math::global_inertia(&self.geom_inertia[g], &geom.quat);
                    let i1 = math::off_center(geom.mass, &d);
                    for k in 0..6 {
                        total[k] = total[k] + i0[k] + i1[k];
                    }
                }
                b.mass = mass;
                b.ipos = ipos;
                match math::principal_inertia(&total) {
                    Ok((q, val)) => {
                        b.iquat = q;
                        b.inertia = val;
                    }
                    Err(e) => {
                        let (pos, path) = &self.body_src[body];
                        self.ctx
                            .error(*pos, path, format!("body inertia from geoms: {e}"));
                    }
                }
                defined = true;
            }
        }
        if !defined {
            // MuJoCo copies the body frame into an undefined inertial frame.
            b.ipos = b.pos;
            b.iquat = b.quat;
        }
        let (pos, path) = &self.body_src[body];
        if b.mass < 0.0 || b.inertia.iter().any(|&x| x < 0.0) {
            self.ctx
                .error(*pos, path, "body mass and inertia cannot be negative");
        }
        let i = b.inertia;
        if i[0] + i[1] < i[2] || i[0] + i[2] < i[1] || i[1] + i[2] < i[0] {
            self.ctx.error(
                *pos,
                path,
                format!(
                    "body inertia [{}, {}, {}] violates the triangle inequality (A + B >= C)",
                    i[0], i[1], i[2]
                ),
            );
        }
    }
}

/// The attributes of a `<geom>` that compilation consumes (they are not fields of [`Geom`]).
struct GeomRead {
    mass_attr: Option<f64>,
    hfield_name: Option<String>,
    fromto: Option<[f64; 6]>,
    alt: Option<Quat>,
}

/// A `<geom>`'s `type` (mesh and sdf geoms are rejected and read as spheres).
fn geom_kind(r: &Reader<'_, '_>) -> GeomKind {
    let kind = match r.keyword(
        "type",
        &[
            ("plane", Some(GeomKind::Plane)),
            ("hfield", Some(GeomKind::HField)),
            ("sphere", Some(GeomKind::Sphere)),
            ("capsule", Some(GeomKind::Capsule)),
            ("ellipsoid", Some(GeomKind::Ellipsoid)),
            ("cylinder", Some(GeomKind::Cylinder)),
            ("box", Some(GeomKind::Box)),
            ("mesh", None),
            ("sdf", None),
        ],
    ) {
        Some(Some(k)) => k,
        Some(None) => {
            r.error(Some("type"), "mesh and sdf geoms are not supported");
            GeomKind::Sphere
        }
        None => GeomKind::Sphere,
    };
    if r.has("mesh") && kind != GeomKind::Sphere {
        r.error(Some("mesh"), "mesh geoms are not supported");
    } else if r.has("mesh") {
        r.error(Some("mesh"), "geoms fitted to meshes are not supported");
    }
    kind
}

/// Rejects the geom attributes we do not simulate and accepts the ignored ones.
fn reject_unsupported_geom_attrs(r: &Reader<'_, '_>) {
    if let Some(shape) = r.str("fluidshape")
        && shape != "none"
    {
        r.error(
            Some("fluidshape"),
            "the ellipsoid fluid model (fluidshape) is not supported",
        );
    }
    let (surfacevel, _) = r.partial("surfacevel", [0.0; 6]);
    if surfacevel != [0.0; 6] {
        r.error(Some("surfacevel"), "geom surfacevel is not supported");
    }
    if r.f64("adhesion").is_some_and(|x| x != 0.0) {
        r.error(Some("adhesion"), "geom adhesion is not supported");
    }
    r.accept(&["user", "fluidcoef", "fitscale"]);
}

/// Places a geom given by `fromto` (which sets its position, orientation and
/// length), after checking that nothing else sets them.
fn geom_fromto_frame(r: &Reader<'_, '_>, ft: &[f64; 6], alt: Option<Quat>, g: &mut Geom) {
    let kind = g.kind;
    if !matches!(
        kind,
        GeomKind::Capsule | GeomKind::Cylinder | GeomKind::Ellipsoid | GeomKind::Box
    ) {
        r.error(
            Some("fromto"),
            "fromto needs a capsule, cylinder, box or ellipsoid geom",
        );
    }
    if g.pos != [0.0; 3] {
        r.error(
            Some("pos"),
            "both pos and fromto are given; use one of them",
        );
    }
    if alt.is_some() {
        r.error(
            Some("fromto"),
            "fromto sets the orientation; do not also give quat/euler/...",
        );
    }
    match fromto_frame(ft, kind, &mut g.size) {
        Some((p, q)) => {
            g.pos = p;
            g.quat = q;
        }
        None => r.error(Some("fromto"), "the fromto points are (nearly) the same"),
    }
}

/// Frame and sizes of a `fromto` geom or site: position (midpoint), orientation (+z along
/// `from - to`) and, in `size`, the half-length (capsule, cylinder: `size[1]`; box, ellipsoid:
/// `size[2]`, with `size[1] = size[0]`). `None` if the points coincide.
pub(crate) fn fromto_frame(ft: &[f64; 6], kind: GeomKind, size: &mut Vec3) -> Option<(Vec3, Quat)> {
    let mut v = [ft[0] - ft[3], ft[1] - ft[4], ft[2] - ft[5]];
    let half = math::normalize(&mut v) / 2.0;
    if half < EPS {
        return None;
    }
    size[1] = half;
    if matches!(kind, GeomKind::Ellipsoid | GeomKind::Box) {
        size[2] = size[1];
        size[1] = size[0];
    }
    let pos = [
        (ft[0] + ft[3]) / 2.0,
        (ft[1] + ft[4]) / 2.0,
        (ft[2] + ft[5]) / 2.0,
    ];
    Some((pos, math::z_to_quat(&v)))
}

/// For a capsule or cylinder written with pos/quat: the `fromto` that compiles back to exactly
/// the same position, orientation and half-length, if there is one.
pub(crate) fn exact_fromto(
    kind: GeomKind,
    pos: &Vec3,
    quat: &Quat,
    size: &Vec3,
) -> Option<[f64; 6]> {
    if !matches!(kind, GeomKind::Capsule | GeomKind::Cylinder) {
        return None;
    }
    let z = math::rotate(quat, &[0.0, 0.0, 1.0]);
    let h = size[1];
    let ft = [
        pos[0] + h * z[0],
        pos[1] + h * z[1],
        pos[2] + h * z[2],
        pos[0] - h * z[0],
        pos[1] - h * z[1],
        pos[2] - h * z[2],
    ];
    let exact = |ft: &[f64; 6]| {
        let mut s = *size;
        fromto_frame(ft, kind, &mut s).is_some_and(|(p, q)| p == *pos && q == *quat && s == *size)
    };
    // Prefer the shortest decimals that still compile back exactly (no 1e-17 noise).
    for digits in 1..=17 {
        let rounded = ft.map(|x| round_sig(x, digits));
        if exact(&rounded) {
            return Some(rounded);
        }
    }
    exact(&ft).then_some(ft)
}

/// `x` rounded to `digits` significant decimal digits (parsed back from its text form).
fn round_sig(x: f64, digits: usize) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{:.*e}", digits - 1, x).parse().unwrap_or(x)
}
