//! The model compiler: walks the element tree section by section (in MuJoCo's order:
//! compiler, option, size, visual, statistic, default, custom, asset, worldbody, contact,
//! equality/tendon (rejected), actuator, sensor, keyframe) and builds a [`Model`] with every
//! default resolved, angles in radians and masses computed as MuJoCo computes them.

mod actuator;
mod asset;
mod body;
mod options;
mod refs;

use std::collections::HashMap;

use crate::attrs::{Ctx, Item, Reader};
use crate::defaults::{Defaults, MAIN};
use crate::error::MjcfError;
use crate::model::*;
use crate::xml::{Element, SourceMap, bump, join_path};

/// Compiler settings in effect while loading.
#[derive(Debug, Clone)]
pub(crate) struct Settings {
    /// `angle="degree"`.
    pub degree: bool,
    /// `eulerseq`.
    pub eulerseq: [u8; 3],
    /// `autolimits`.
    pub autolimits: bool,
    /// `inertiafromgeom`.
    pub inertia_from_geom: InertiaFromGeom,
    /// `settotalmass` (> 0 only).
    pub settotalmass: Option<f64>,
    /// `meshdir` or `assetdir` (height-field files resolve against it).
    pub meshdir: Option<String>,
    /// `texturedir` or `assetdir`.
    pub texturedir: Option<String>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            degree: true,
            eulerseq: *b"xyz",
            autolimits: true,
            inertia_from_geom: InertiaFromGeom::Auto,
            settotalmass: None,
            meshdir: None,
            texturedir: None,
        }
    }
}

/// What a recompilation reuses instead of reading files.
#[derive(Debug, Clone, Default)]
pub(crate) struct Reuse {
    /// Height fields whose data are taken as they are when name, file and size match.
    pub hfields: Vec<HField>,
    /// Skip checks that texture files exist (the model's directory is not known).
    pub skip_file_checks: bool,
}

/// State of one compilation.
pub(crate) struct Builder<'c, 'a> {
    pub ctx: &'c Ctx<'a>,
    pub settings: Settings,
    pub defaults: Defaults,
    pub model: Model,
    /// Per geom: principal inertia in the geom frame (for the body's inertia).
    pub geom_inertia: Vec<Vec3>,
    /// Per body: the source element position and path (for late errors).
    pub body_src: Vec<(crate::xml::Pos, String)>,
    /// Per joint: position and path.
    pub joint_src: Vec<(crate::xml::Pos, String)>,
    /// Per geom: position and path.
    pub geom_src: Vec<(crate::xml::Pos, String)>,
    /// Per site: position.
    pub site_pos: Vec<crate::xml::Pos>,
    /// Per actuator: position.
    pub actuator_pos: Vec<crate::xml::Pos>,
    /// Per height field: position.
    pub hfield_pos: Vec<crate::xml::Pos>,
    /// Height fields by name.
    pub hfield_ids: HashMap<String, usize>,
    /// `<compiler>` attributes kept for the writer (directories etc.).
    pub compiler_passthrough: Vec<(String, String)>,
    /// `<option>` attributes and flags kept for the writer.
    pub option_passthrough: Vec<(String, String)>,
    /// `<option><flag>` attributes kept for the writer.
    pub flag_passthrough: Vec<(String, String)>,
    /// Keyframes etc., appended to the top-level passthrough at the end.
    pub late_top_level: Vec<RawElement>,
    /// Data reused by a recompilation.
    pub reuse: Reuse,
    /// Names to resolve at the end (materials, textures, sensor objects, camera targets).
    pub pending_refs: Vec<refs::PendingRef>,
    /// `<keyframe>` sections (sizes are checked at the end).
    pub keyframes: Vec<(Element, String)>,
}

/// Compiles a loaded element tree.
pub(crate) fn compile(
    root: &Element,
    sources: &SourceMap,
    reuse: Reuse,
) -> Result<Model, MjcfError> {
    let ctx = Ctx::new(sources);
    let mut b = Builder {
        ctx: &ctx,
        settings: Settings::default(),
        defaults: Defaults::new(),
        model: empty_model(),
        geom_inertia: Vec::new(),
        body_src: vec![(root.pos, "worldbody".into())],
        joint_src: Vec::new(),
        geom_src: Vec::new(),
        site_pos: Vec::new(),
        actuator_pos: Vec::new(),
        hfield_pos: Vec::new(),
        hfield_ids: HashMap::new(),
        compiler_passthrough: Vec::new(),
        option_passthrough: Vec::new(),
        flag_passthrough: Vec::new(),
        late_top_level: Vec::new(),
        reuse,
        pending_refs: Vec::new(),
        keyframes: Vec::new(),
    };
    b.run(root);
    let positions: crate::source::Positions = [
        b.body_src.iter().map(|(p, _)| *p).collect(),
        b.joint_src.iter().map(|(p, _)| *p).collect(),
        b.geom_src.iter().map(|(p, _)| *p).collect(),
        b.site_pos,
        b.actuator_pos,
        b.hfield_pos,
    ];
    let mut model = b.model;
    model.source = crate::source::SourceLocations::from_loader(&model, sources, &positions);
    let mut errors = ctx.diags.into_inner();
    // Document order (some checks run at the end).
    let file_index = |label: &str| sources.files.iter().position(|f| f.label == label);
    errors.sort_by_key(|d| (file_index(&d.file), d.line, d.column));
    if errors.is_empty() {
        Ok(model)
    } else {
        Err(MjcfError::Invalid(errors))
    }
}

/// A model with only the world body.
pub(crate) fn empty_model() -> Model {
    Model {
        name: String::new(),
        compiler: Compiler {
            inertia_from_geom: InertiaFromGeom::Auto,
            autolimits: true,
            settotalmass: None,
        },
        option: SimOption::default(),
        bodies: vec![Body {
            name: "world".into(),
            parent: 0,
            pos: [0.0; 3],
            quat: QUAT_IDENTITY,
            mass: 0.0,
            ipos: [0.0; 3],
            iquat: QUAT_IDENTITY,
            inertia: [0.0; 3],
            explicit_inertial: false,
            joints: Vec::new(),
            geoms: Vec::new(),
            sites: Vec::new(),
            children: Vec::new(),
            gravcomp: 0.0,
        }],
        joints: Vec::new(),
        geoms: Vec::new(),
        sites: Vec::new(),
        actuators: Vec::new(),
        hfields: Vec::new(),
        contact_excludes: Vec::new(),
        nq: 0,
        nv: 0,
        nu: 0,
        qpos0: Vec::new(),
        passthrough: Passthrough {
            body_extras: vec![Vec::new()],
            ..Passthrough::default()
        },
        source: Default::default(),
    }
}

impl Default for SimOption {
    fn default() -> Self {
        SimOption {
            timestep: 0.002,
            gravity: [0.0, 0.0, -9.81],
            density: 0.0,
            viscosity: 0.0,
            wind: [0.0; 3],
            integrator: Integrator::Euler,
            cone: Cone::Pyramidal,
            impratio: 1.0,
            iterations: 100,
            tolerance: 1e-8,
            disable_contact: false,
            disable_limit: false,
            disable_gravity: false,
        }
    }
}

/// Converts an element verbatim.
pub(crate) fn raw(elem: &Element) -> RawElement {
    RawElement {
        tag: elem.tag.clone(),
        attrs: elem
            .attrs
            .iter()
            .map(|a| (a.name.clone(), a.value.clone()))
            .collect(),
        children: elem.children.iter().map(raw).collect(),
    }
}

/// Element attributes as reader items.
pub(crate) fn own_items(elem: &Element) -> Vec<Item> {
    elem.attrs.iter().map(Item::own).collect()
}

const TOP_ORDER: &[&str] = &[
    "compiler",
    "option",
    "size",
    "visual",
    "statistic",
    "default",
    "custom",
    "asset",
    "worldbody",
    "contact",
    "equality",
    "tendon",
    "actuator",
    "sensor",
    "keyframe",
];

impl<'c, 'a> Builder<'c, 'a> {
    fn run(&mut self, root: &Element) {
        let r = Reader::new(self.ctx, "mujoco", "mujoco", root.pos, own_items(root));
        self.model.name = r.str("model").unwrap_or_default();
        r.finish();

        // Paths of the sections, and unknown sections.
        let mut counts = Vec::new();
        let mut sections: Vec<(&Element, String)> = Vec::new();
        for child in &root.children {
            let index = bump(&mut counts, &child.tag);
            let path = if index == 0 {
                child.tag.clone()
            } else {
                join_path("", &child.tag, None, index)
            };
            if !TOP_ORDER.contains(&child.tag.as_str()) {
                let msg = match child.tag.as_str() {
                    "extension" | "plugin" => "plugins (<extension>) are not supported".to_string(),
                    "deformable" => {
                        "deformable objects (<deformable>) are not supported".to_string()
                    }
                    other => format!(
                        "unknown top-level element <{other}> (expected one of {})",
                        TOP_ORDER.join(", ")
                    ),
                };
                self.ctx.error(child.pos, &path, msg);
                continue;
            }
            sections.push((child, path));
        }
        for tag in TOP_ORDER {
            for (elem, path) in sections.iter().filter(|(e, _)| e.tag == *tag) {
                self.section(elem, path);
            }
        }
        self.finish_model();
    }

    fn section(&mut self, elem: &Element, path: &str) {
        match elem.tag.as_str() {
            "compiler" => self.compiler(elem, path),
            "option" => self.option(elem, path),
            "size" | "visual" | "statistic" | "custom" => {
                self.model.passthrough.top_level.push(raw(elem));
            }
            "keyframe" => {
                self.late_top_level.push(raw(elem));
                self.keyframes.push((elem.clone(), path.to_string()));
            }
            "default" => {
                let ctx = self.ctx;
                self.defaults.read_section(ctx, elem, path);
            }
            "asset" => self.assets(elem, path),
            "worldbody" => self.worldbody(elem, path),
            "contact" => self.contact(elem, path),
            "equality" | "tendon" => {
                if let Some(first) = elem.children.first() {
                    let what = if elem.tag == "equality" {
                        "equality constraints"
                    } else {
                        "tendons"
                    };
                    self.ctx.error(
                        first.pos,
                        &join_path(
                            path,
                            &first.tag,
                            first.attr("name").map(|a| a.value.as_str()),
                            0,
                        ),
                        format!("{what} (<{}><{}>) are not supported", elem.tag, first.tag),
                    );
                }
            }
            "actuator" => self.actuators(elem, path),
            "sensor" => self.sensors(elem, path),
            _ => {}
        }
    }

    fn contact(&mut self, elem: &Element, path: &str) {
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            let cpath = join_path(
                path,
                &child.tag,
                child.attr("name").map(|a| a.value.as_str()),
                index,
            );
            match child.tag.as_str() {
                "exclude" => {
                    let r = Reader::new(self.ctx, "exclude", &cpath, child.pos, own_items(child));
                    r.accept(&["name"]);
                    let mut ids = [0usize; 2];
                    for (k, attr) in ["body1", "body2"].iter().enumerate() {
                        match r.str(attr) {
                            Some(n) => match self.model.body_id(&n) {
                                Some(id) => ids[k] = id,
                                None => r.error(
                                    Some(attr),
                                    format!("<exclude {attr}=\"{n}\">: no body named '{n}'"),
                                ),
                            },
                            None => r.error(None, format!("<exclude> needs '{attr}'")),
                        }
                    }
                    r.finish();
                    self.model.contact_excludes.push((ids[0], ids[1]));
                }
                "pair" => self.ctx.error(
                    child.pos,
                    &cpath,
                    "explicit contact pairs (<contact><pair>) are not supported",
                ),
                other => self.ctx.error(
                    child.pos,
                    &cpath,
                    format!("unknown element <{other}> in <contact> (expected <exclude>)"),
                ),
            }
        }
    }

    /// Class for an element: its `class` attribute, else `inherited`.
    pub(crate) fn class_of(&self, elem: &Element, path: &str, inherited: usize) -> usize {
        match elem.attr("class") {
            Some(a) => match self.defaults.find(&a.value) {
                Some(id) => id,
                None => {
                    self.ctx
                        .error(a.pos, path, format!("unknown default class '{}'", a.value));
                    inherited
                }
            },
            None => inherited,
        }
    }

    /// Merged attributes of an element of `kind` in class `class` (the `class` attribute itself
    /// is consumed).
    pub(crate) fn merged(
        &self,
        elem: &Element,
        class: usize,
        kind: crate::defaults::Kind,
    ) -> Vec<Item> {
        let mut items: Vec<Item> = self.defaults.items(class, kind).to_vec();
        crate::attrs::overlay(
            &mut items,
            elem.attrs
                .iter()
                .filter(|a| a.name != "class")
                .map(Item::own),
        );
        items
    }

    fn finish_model(&mut self) {
        let m = &mut self.model;
        // Addresses and reference configuration, in joint order.
        let (mut nq, mut nv) = (0, 0);
        m.qpos0.clear();
        for j in m.joints.iter_mut() {
            j.qpos_adr = nq;
            j.dof_adr = nv;
            nq += j.kind.nq();
            nv += j.kind.nv();
            match j.kind {
                JointKind::Free => {
                    let b = &m.bodies[j.body];
                    m.qpos0.extend_from_slice(&b.pos);
                    m.qpos0.extend_from_slice(&b.quat);
                }
                JointKind::Ball => m.qpos0.extend_from_slice(&QUAT_IDENTITY),
                JointKind::Slide | JointKind::Hinge => m.qpos0.push(j.reference),
            }
        }
        m.nq = nq;
        m.nv = nv;
        m.nu = m.actuators.len();
        if let Some(total) = self.settings.settotalmass {
            let current: f64 = m.bodies.iter().skip(1).map(|b| b.mass).sum();
            let scale = (total / current.max(1e-15)).max(1e-15);
            for b in m.bodies.iter_mut().skip(1) {
                b.mass *= scale;
                for x in b.inertia.iter_mut() {
                    *x *= scale;
                }
            }
        }
        m.passthrough.top_level.append(&mut self.late_top_level);
        // Kept <compiler>/<option> attributes the model has no field for.
        if !self.compiler_passthrough.is_empty() {
            m.passthrough.top_level.insert(
                0,
                RawElement {
                    tag: "compiler".into(),
                    attrs: std::mem::take(&mut self.compiler_passthrough),
                    children: Vec::new(),
                },
            );
        }
        if !self.option_passthrough.is_empty() || !self.flag_passthrough.is_empty() {
            let children = if self.flag_passthrough.is_empty() {
                Vec::new()
            } else {
                vec![RawElement {
                    tag: "flag".into(),
                    attrs: std::mem::take(&mut self.flag_passthrough),
                    children: Vec::new(),
                }]
            };
            m.passthrough.top_level.insert(
                0,
                RawElement {
                    tag: "option".into(),
                    attrs: std::mem::take(&mut self.option_passthrough),
                    children,
                },
            );
        }
        self.check_bodies();
        self.check_finite();
        self.check_refs();
    }

    /// Backstop: every compiled number is finite and within the range the loader accepts as
    /// input (derived values such as mass / tiny volume can still overflow), so that what is
    /// accepted can always be written and read back.
    fn check_finite(&self) {
        let max = crate::attrs::MAX_MAGNITUDE;
        let fin = |xs: &[f64]| xs.iter().all(|x| x.is_finite() && x.abs() <= max);
        let m = &self.model;
        for (i, b) in m.bodies.iter().enumerate() {
            let ok = fin(&b.pos)
                && fin(&b.quat)
                && fin(&b.ipos)
                && fin(&b.iquat)
                && fin(&b.inertia)
                && fin(&[b.mass]);
            if !ok {
                let (pos, path) = &self.body_src[i.min(self.body_src.len() - 1)];
                self.ctx.error(
                    *pos,
                    path,
                    "the body's frame or mass properties are out of range (magnitude above 1e20)",
                );
            }
        }
        for (i, g) in m.geoms.iter().enumerate() {
            let ok = fin(&g.size)
                && fin(&g.pos)
                && fin(&g.quat)
                && fin(&[g.mass, g.density])
                && g.fromto.is_none_or(|f| fin(&f));
            if !ok {
                let (pos, path) = &self.geom_src[i];
                self.ctx.error(
                    *pos,
                    path,
                    "the geom's frame, size, mass or density (mass / volume) is out of range (magnitude above 1e20)",
                );
            }
        }
    }

    /// Checks that need the whole tree: free joints at the top level, planes in static bodies,
    /// moving bodies with mass and inertia.
    fn check_bodies(&self) {
        let m = &self.model;
        for (i, b) in m.bodies.iter().enumerate().skip(1) {
            let (pos, path) = &self.body_src[i];
            let nfree = b
                .joints
                .iter()
                .filter(|&&j| m.joints[j].kind == JointKind::Free)
                .count();
            if nfree > 0 && b.joints.len() > 1 {
                self.ctx.error(
                    *pos,
                    path,
                    "a free joint must be the only joint of its body",
                );
            }
            if nfree > 0 && b.parent != 0 {
                self.ctx.error(
                    *pos,
                    path,
                    "a free joint can only be used in a top-level body (a child of worldbody)",
                );
            }
            if !b.joints.is_empty() && !mass_ok(m, i) {
                self.ctx.error(
                    *pos,
                    path,
                    format!(
                        "body '{}' moves (has joints) but its mass and inertia are zero; give it a geom with volume or an <inertial>",
                        b.name
                    ),
                );
            }
        }
        for (gi, g) in m.geoms.iter().enumerate() {
            if g.kind != GeomKind::Plane {
                continue;
            }
            let mut b = g.body;
            while b != 0 {
                if !m.bodies[b].joints.is_empty() {
                    let (pos, path) = &self.geom_src[gi];
                    self.ctx.error(
                        *pos,
                        path,
                        "a plane geom is only allowed in static bodies (no joints up to the world)",
                    );
                    break;
                }
                b = m.bodies[b].parent;
            }
        }
    }
}

/// MuJoCo's check for moving bodies: own mass and inertia above 1e-15, or a welded (joint-free)
/// descendant with them.
fn mass_ok(m: &Model, body: usize) -> bool {
    let b = &m.bodies[body];
    if b.mass >= 1e-15 && b.inertia.iter().all(|&x| x >= 1e-15) {
        return true;
    }
    b.children
        .iter()
        .any(|&c| m.bodies[c].joints.is_empty() && mass_ok(m, c))
}

#[allow(dead_code)]
const _: usize = MAIN;
