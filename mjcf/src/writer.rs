//! The canonical MJCF writer: one deterministic text per model. Everything is written in local
//! coordinates with `angle="radian"`, every default expanded (no classes, so the file stands
//! alone), values that equal MuJoCo's built-in defaults left out, numbers in the shortest form
//! that parses back to the same `f64`. Capsules and cylinders are written with `fromto` when it
//! compiles back to exactly the same frame (the loader records such a `fromto`), else with
//! `pos`/`quat`. Passthrough elements (visual, assets, cameras, lights, sensors, keyframes, ...)
//! are written back as they were read.

use std::fmt::Write as _;

use crate::inertia::geom_volume;
use crate::model::*;

/// Shortest text that parses back to exactly `x` (`-0` is written as `0`; very small or large
/// magnitudes in exponent form).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn nums(xs: &[f64]) -> String {
    xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(" ")
}

/// XML-escapes an attribute value.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// An element being written: tag and ordered attributes.
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
}

impl El {
    fn new(tag: &str) -> Self {
        El {
            tag: tag.to_string(),
            attrs: Vec::new(),
        }
    }
    fn a(&mut self, name: &str, value: impl Into<String>) -> &mut Self {
        self.attrs.push((name.to_string(), value.into()));
        self
    }
    fn open(&self, out: &mut String, depth: usize, empty: bool) {
        let _ = write!(out, "{}<{}", "  ".repeat(depth), self.tag);
        for (k, v) in &self.attrs {
            let _ = write!(out, " {k}=\"{}\"", esc(v));
        }
        out.push_str(if empty { "/>\n" } else { ">\n" });
    }
}

fn close(out: &mut String, depth: usize, tag: &str) {
    let _ = writeln!(out, "{}</{tag}>", "  ".repeat(depth));
}

fn raw(out: &mut String, depth: usize, e: &RawElement) {
    let el = El {
        tag: e.tag.clone(),
        attrs: e.attrs.clone(),
    };
    if e.children.is_empty() {
        el.open(out, depth, true);
    } else {
        el.open(out, depth, false);
        for c in &e.children {
            raw(out, depth + 1, c);
        }
        close(out, depth, &e.tag);
    }
}

fn bool_text(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// Writes the canonical XML of a model.
pub fn write(m: &Model) -> String {
    let mut out = String::new();
    let mut root = El::new("mujoco");
    root.a("model", m.name.clone());
    root.open(&mut out, 0, false);

    // <compiler>: ours first, then kept directory settings.
    let mut c = El::new("compiler");
    c.a("angle", "radian");
    c.a("autolimits", bool_text(m.compiler.autolimits));
    c.a(
        "inertiafromgeom",
        match m.compiler.inertia_from_geom {
            InertiaFromGeom::False => "false",
            InertiaFromGeom::True => "true",
            InertiaFromGeom::Auto => "auto",
        },
    );
    if let Some(t) = m.compiler.settotalmass {
        c.a("settotalmass", num(t));
    }
    let kept = |tag: &str| m.passthrough.top_level.iter().find(|e| e.tag == tag);
    if let Some(k) = kept("compiler") {
        c.attrs.extend(k.attrs.iter().cloned());
    }
    c.open(&mut out, 1, true);

    option(&mut out, m, kept("option"));

    for e in &m.passthrough.top_level {
        if !matches!(e.tag.as_str(), "compiler" | "option" | "keyframe") {
            raw(&mut out, 1, e);
        }
    }

    if !m.hfields.is_empty() || !m.passthrough.assets.is_empty() {
        El::new("asset").open(&mut out, 1, false);
        for h in &m.hfields {
            let mut e = El::new("hfield");
            e.a("name", h.name.clone());
            e.a("size", nums(&h.size));
            match &h.file {
                Some(f) => {
                    e.a("file", f.clone());
                }
                None => {
                    e.a("nrow", h.nrow.to_string());
                    e.a("ncol", h.ncol.to_string());
                    // Top row first, as the attribute is read (see the loader).
                    let text = (0..h.nrow)
                        .rev()
                        .flat_map(|r| h.data.get(r * h.ncol..(r + 1) * h.ncol).unwrap_or(&[]))
                        .map(|x| {
                            if *x == 0.0 {
                                "0".to_string()
                            } else {
                                format!("{x}")
                            }
                        })
                        .collect::<Vec<_>>()
                        .join(" ");
                    e.a("elevation", text);
                }
            }
            e.open(&mut out, 2, true);
        }
        for a in &m.passthrough.assets {
            raw(&mut out, 2, a);
        }
        close(&mut out, 1, "asset");
    }

    El::new("worldbody").open(&mut out, 1, false);
    body_contents(&mut out, m, 0, 2, mass_scale(m));
    close(&mut out, 1, "worldbody");

    if !m.contact_excludes.is_empty() {
        El::new("contact").open(&mut out, 1, false);
        for &(a, b) in &m.contact_excludes {
            let name = |i: usize| m.bodies.get(i).map_or(String::new(), |b| b.name.clone());
            let mut e = El::new("exclude");
            e.a("body1", name(a)).a("body2", name(b));
            e.open(&mut out, 2, true);
        }
        close(&mut out, 1, "contact");
    }

    if !m.actuators.is_empty() {
        El::new("actuator").open(&mut out, 1, false);
        for a in &m.actuators {
            actuator(&mut out, m, a);
        }
        close(&mut out, 1, "actuator");
    }

    if !m.passthrough.sensors.is_empty() {
        El::new("sensor").open(&mut out, 1, false);
        for s in &m.passthrough.sensors {
            raw(&mut out, 2, s);
        }
        close(&mut out, 1, "sensor");
    }
    for e in m
        .passthrough
        .top_level
        .iter()
        .filter(|e| e.tag == "keyframe")
    {
        raw(&mut out, 1, e);
    }
    close(&mut out, 0, "mujoco");
    out
}

fn option(out: &mut String, m: &Model, kept: Option<&RawElement>) {
    let o = &m.option;
    let d = SimOption::default();
    let mut e = El::new("option");
    e.a("timestep", num(o.timestep));
    if o.gravity != d.gravity {
        e.a("gravity", nums(&o.gravity));
    }
    if o.wind != d.wind {
        e.a("wind", nums(&o.wind));
    }
    if o.density != d.density {
        e.a("density", num(o.density));
    }
    if o.viscosity != d.viscosity {
        e.a("viscosity", num(o.viscosity));
    }
    if o.integrator != d.integrator {
        e.a(
            "integrator",
            match o.integrator {
                Integrator::Euler => "Euler",
                Integrator::Rk4 => "RK4",
                Integrator::Implicit => "implicit",
                Integrator::ImplicitFast => "implicitfast",
            },
        );
    }
    if o.cone != d.cone {
        e.a(
            "cone",
            match o.cone {
                Cone::Pyramidal => "pyramidal",
                Cone::Elliptic => "elliptic",
            },
        );
    }
    if o.impratio != d.impratio {
        e.a("impratio", num(o.impratio));
    }
    if o.iterations != d.iterations {
        e.a("iterations", o.iterations.to_string());
    }
    if o.tolerance != d.tolerance {
        e.a("tolerance", num(o.tolerance));
    }
    let mut flags = El::new("flag");
    for (name, off) in [
        ("contact", o.disable_contact),
        ("limit", o.disable_limit),
        ("gravity", o.disable_gravity),
    ] {
        if off {
            flags.a(name, "disable");
        }
    }
    if let Some(k) = kept {
        e.attrs.extend(k.attrs.iter().cloned());
        for f in k.children.iter().filter(|c| c.tag == "flag") {
            flags.attrs.extend(f.attrs.iter().cloned());
        }
    }
    if flags.attrs.is_empty() {
        e.open(out, 1, true);
    } else {
        e.open(out, 1, false);
        flags.open(out, 2, true);
        close(out, 1, "option");
    }
}

/// With `settotalmass`, the factor the loader scaled all masses by, measured on the bodies
/// whose mass comes from their geoms (1 when there are none). Explicit inertials are written
/// divided by it, so that the reloaded model is scaled to the same masses (to rounding: this
/// is the one case where the round trip is not bit-exact, see `docs/mjcf.md`).
fn mass_scale(m: &Model) -> f64 {
    if m.compiler.settotalmass.is_none() {
        return 1.0;
    }
    let (mut scaled, mut unscaled) = (0.0, 0.0);
    for (i, b) in m.bodies.iter().enumerate().skip(1) {
        if b.explicit_inertial && m.compiler.inertia_from_geom != InertiaFromGeom::True {
            continue;
        }
        let from_geoms: f64 = b
            .geoms
            .iter()
            .filter_map(|&g| m.geoms.get(g))
            .filter(|g| g.body == i && g.mass > crate::math::EPS && (0..=5).contains(&g.group))
            .map(|g| g.mass)
            .sum();
        if from_geoms > 0.0 {
            scaled += b.mass;
            unscaled += from_geoms;
        }
    }
    if unscaled > 0.0 {
        scaled / unscaled
    } else {
        1.0
    }
}

fn body_contents(out: &mut String, m: &Model, b: usize, depth: usize, scale: f64) {
    let Some(body) = m.bodies.get(b) else { return };
    if b != 0 && body.explicit_inertial {
        let mut e = El::new("inertial");
        e.a("pos", nums(&body.ipos));
        if body.iquat != QUAT_IDENTITY {
            e.a("quat", nums(&body.iquat));
        }
        if scale == 1.0 {
            e.a("mass", num(body.mass));
            e.a("diaginertia", nums(&body.inertia));
        } else {
            e.a("mass", num(body.mass / scale));
            e.a("diaginertia", nums(&body.inertia.map(|x| x / scale)));
        }
        e.open(out, depth, true);
    }
    for &j in &body.joints {
        if let Some(joint) = m.joints.get(j) {
            write_joint(out, joint, depth);
        }
    }
    for &g in &body.geoms {
        if let Some(geom) = m.geoms.get(g) {
            write_geom(out, m, geom, depth);
        }
    }
    for &s in &body.sites {
        if let Some(site) = m.sites.get(s) {
            let mut e = El::new("site");
            if !site.name.is_empty() {
                e.a("name", site.name.clone());
            }
            if site.pos != [0.0; 3] {
                e.a("pos", nums(&site.pos));
            }
            if site.quat != QUAT_IDENTITY {
                e.a("quat", nums(&site.quat));
            }
            e.attrs.extend(site.attrs.iter().cloned());
            e.open(out, depth, true);
        }
    }
    if let Some(extras) = m.passthrough.body_extras.get(b) {
        for x in extras {
            raw(out, depth, x);
        }
    }
    for &c in &body.children {
        if c == 0 || c >= m.bodies.len() {
            continue;
        }
        let child = &m.bodies[c];
        let mut e = El::new("body");
        if !child.name.is_empty() {
            e.a("name", child.name.clone());
        }
        e.a("pos", nums(&child.pos));
        if child.quat != QUAT_IDENTITY {
            e.a("quat", nums(&child.quat));
        }
        if child.gravcomp != 0.0 {
            e.a("gravcomp", num(child.gravcomp));
        }
        e.open(out, depth, false);
        body_contents(out, m, c, depth + 1, scale);
        close(out, depth, "body");
    }
}

fn write_joint(out: &mut String, j: &Joint, depth: usize) {
    let mut e = El::new("joint");
    if !j.name.is_empty() {
        e.a("name", j.name.clone());
    }
    e.a("type", j.kind.mjcf_name());
    let hinge_like = matches!(j.kind, JointKind::Hinge | JointKind::Slide);
    if j.kind != JointKind::Free && j.pos != [0.0; 3] {
        e.a("pos", nums(&j.pos));
    }
    if hinge_like {
        e.a("axis", nums(&j.axis));
    }
    if j.kind != JointKind::Free {
        e.a("limited", bool_text(j.limited));
        if j.limited || j.range != [0.0; 2] {
            e.a("range", nums(&j.range));
        }
    }
    for (name, v) in [
        ("ref", j.reference),
        ("springref", j.springref),
        ("stiffness", j.stiffness),
        ("damping", j.damping),
        ("armature", j.armature),
        ("frictionloss", j.frictionloss),
        ("margin", j.margin),
    ] {
        if v != 0.0 {
            e.a(name, num(v));
        }
    }
    if j.solref_limit != DEFAULT_SOLREF {
        e.a("solreflimit", nums(&j.solref_limit));
    }
    if j.solimp_limit != DEFAULT_SOLIMP {
        e.a("solimplimit", nums(&j.solimp_limit));
    }
    e.open(out, depth, true);
}

/// Whether the loader derives this geom's mass from its volume (MuJoCo's `inferinertia`).
pub(crate) fn infers_mass(m: &Model, g: &Geom) -> bool {
    let Some(b) = m.bodies.get(g.body) else {
        return false;
    };
    g.body > 0
        && (!b.explicit_inertial || m.compiler.inertia_from_geom == InertiaFromGeom::True)
        && (0..=5).contains(&g.group)
}

fn write_geom(out: &mut String, m: &Model, g: &Geom, depth: usize) {
    let mut e = El::new("geom");
    if !g.name.is_empty() {
        e.a("name", g.name.clone());
    }
    e.a("type", g.kind.mjcf_name());
    let fromto = g.fromto.filter(|_| {
        matches!(
            g.kind,
            GeomKind::Capsule | GeomKind::Cylinder | GeomKind::Box | GeomKind::Ellipsoid
        )
    });
    match (g.kind, fromto) {
        (GeomKind::HField, _) => {}
        (_, Some(_)) => {
            e.a("size", num(g.size[0]));
        }
        (GeomKind::Plane | GeomKind::Ellipsoid | GeomKind::Box, None) => {
            e.a("size", nums(&g.size));
        }
        (GeomKind::Sphere, None) => {
            e.a("size", num(g.size[0]));
        }
        (GeomKind::Capsule | GeomKind::Cylinder, None) => {
            e.a("size", nums(&g.size[..2]));
        }
    }
    match fromto {
        Some(ft) => {
            e.a("fromto", nums(&ft));
        }
        None => {
            if g.pos != [0.0; 3] {
                e.a("pos", nums(&g.pos));
            }
            if g.quat != QUAT_IDENTITY {
                e.a("quat", nums(&g.quat));
            }
        }
    }
    if let Some(h) = g.hfield.and_then(|h| m.hfields.get(h)) {
        e.a("hfield", h.name.clone());
    }
    // Mass: `density` when density × volume gives the mass exactly; else `mass` when the density
    // is exactly mass / volume (how the loader derives it from a given mass); else (an edited
    // size) `density`, which is kept. The first two reload bit for bit.
    let volume = geom_volume(g.kind, &g.size);
    if infers_mass(m, g) && g.density * volume != g.mass && g.mass / volume == g.density {
        e.a("mass", num(g.mass));
    } else if g.density != 1000.0 {
        e.a("density", num(g.density));
    }
    if g.friction != [1.0, 0.005, 0.0001] {
        e.a("friction", nums(&g.friction));
    }
    if g.contype != 1 {
        e.a("contype", g.contype.to_string());
    }
    if g.conaffinity != 1 {
        e.a("conaffinity", g.conaffinity.to_string());
    }
    if g.condim != 3 {
        e.a("condim", g.condim.to_string());
    }
    if g.priority != 0 {
        e.a("priority", g.priority.to_string());
    }
    if g.group != 0 {
        e.a("group", g.group.to_string());
    }
    if g.margin != 0.0 {
        e.a("margin", num(g.margin));
    }
    if g.gap != 0.0 {
        e.a("gap", num(g.gap));
    }
    if g.solref != DEFAULT_SOLREF {
        e.a("solref", nums(&g.solref));
    }
    if g.solimp != DEFAULT_SOLIMP {
        e.a("solimp", nums(&g.solimp));
    }
    if g.solmix != 1.0 {
        e.a("solmix", num(g.solmix));
    }
    if g.rgba != [0.5, 0.5, 0.5, 1.0] {
        e.a("rgba", nums(&g.rgba));
    }
    if let Some(mat) = &g.material {
        e.a("material", mat.clone());
    }
    e.open(out, depth, true);
}

fn actuator(out: &mut String, m: &Model, a: &Actuator) {
    let mut e = El::new(match a.kind {
        ActuatorKind::Motor => "motor",
        ActuatorKind::General => "general",
    });
    if !a.name.is_empty() {
        e.a("name", a.name.clone());
    }
    e.a(
        "joint",
        m.joints
            .get(a.joint)
            .map_or(String::new(), |j| j.name.clone()),
    );
    let last = a.gear.iter().rposition(|&x| x != 0.0).unwrap_or(0);
    e.a("gear", nums(&a.gear[..=last]));
    e.a("ctrllimited", bool_text(a.ctrllimited));
    if a.ctrllimited || a.ctrlrange != [0.0; 2] {
        e.a("ctrlrange", nums(&a.ctrlrange));
    }
    e.a("forcelimited", bool_text(a.forcelimited));
    if a.forcelimited || a.forcerange != [0.0; 2] {
        e.a("forcerange", nums(&a.forcerange));
    }
    e.open(out, 2, true);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [
            0.1,
            1.0 / 3.0,
            -2.5e-9,
            1e20,
            123456.789,
            f64::MIN_POSITIVE,
            -0.0,
        ] {
            let s = num(x);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back, if x == 0.0 { 0.0 } else { x }, "{s}");
        }
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(0.25), "0.25");
    }

    #[test]
    fn escapes_attribute_values() {
        assert_eq!(esc("a<b&\"c\""), "a&lt;b&amp;&quot;c&quot;");
    }
}
