//! `<compiler>` and `<option>` (with `<flag>`): the settings we model are read into
//! [`Settings`](super::Settings) / [`SimOption`]; settings with no effect on our dynamics are
//! kept for the writer; settings that would change the dynamics in ways we do not model are
//! errors.

use super::{Builder, own_items};
use crate::attrs::Reader;
use crate::model::*;
use crate::xml::{Element, bump, join_path};

impl<'c, 'a> Builder<'c, 'a> {
    pub(super) fn compiler(&mut self, elem: &Element, path: &str) {
        let r = Reader::new(self.ctx, "compiler", path, elem.pos, own_items(elem));
        if let Some(c) = r.keyword("coordinate", &[("local", false), ("global", true)])
            && c
        {
            r.error(
                Some("coordinate"),
                "coordinate=\"global\" is not supported (MuJoCo dropped it in 2.3.3): convert the \
                     file to local coordinates by loading it in mujoco==2.3.3 and saving it with \
                     mujoco.mj_saveLastXML (this is how tests/data/mjcf/t2a/local_mj3 was made)",
            );
        }
        if let Some(d) = r.keyword("angle", &[("degree", true), ("radian", false)]) {
            self.settings.degree = d;
        }
        if let Some(seq) = r.str("eulerseq") {
            let bytes = seq.as_bytes();
            if bytes.len() == 3 && bytes.iter().all(|c| b"xyzXYZ".contains(c)) {
                self.settings.eulerseq = [bytes[0], bytes[1], bytes[2]];
            } else {
                r.error(
                    Some("eulerseq"),
                    format!("eulerseq '{seq}' must be 3 characters from x, y, z, X, Y, Z"),
                );
            }
        }
        if let Some(v) = r.bool("autolimits") {
            self.settings.autolimits = v;
        }
        if let Some(v) = r.keyword(
            "inertiafromgeom",
            &[
                ("false", InertiaFromGeom::False),
                ("true", InertiaFromGeom::True),
                ("auto", InertiaFromGeom::Auto),
            ],
        ) {
            self.settings.inertia_from_geom = v;
        }
        if let Some(v) = r.f64("settotalmass") {
            self.settings.settotalmass = (v > 0.0).then_some(v);
        }
        for (attr, default) in [("boundmass", 0.0), ("boundinertia", 0.0)] {
            if let Some(v) = r.f64(attr)
                && v != default
            {
                r.error(
                    Some(attr),
                    format!("compiler {attr} is not supported (only 0)"),
                );
            }
        }
        for attr in ["balanceinertia", "alignfree", "fusestatic", "discardvisual"] {
            if r.bool(attr) == Some(true) {
                r.error(
                    Some(attr),
                    format!("compiler {attr}=\"true\" is not supported (it changes the model)"),
                );
            }
        }
        if let Some(g) = r.ints::<2>("inertiagrouprange")
            && g != [0, 5]
        {
            r.error(
                Some("inertiagrouprange"),
                "compiler inertiagrouprange is not supported (only the default \"0 5\")",
            );
        }
        // assetdir first: meshdir/texturedir override it (MuJoCo).
        if let Some(v) = r.str("assetdir") {
            self.settings.meshdir = Some(v.clone());
            self.settings.texturedir = Some(v.clone());
            self.compiler_passthrough.push(("assetdir".to_string(), v));
        }
        if let Some(v) = r.str("meshdir") {
            self.settings.meshdir = Some(v.clone());
            self.compiler_passthrough.push(("meshdir".to_string(), v));
        }
        if let Some(v) = r.str("texturedir") {
            self.settings.texturedir = Some(v.clone());
            self.compiler_passthrough
                .push(("texturedir".to_string(), v));
        }
        for attr in ["strippath", "usethread", "saveinertial", "fitaabb"] {
            if let Some(v) = r.str(attr) {
                self.compiler_passthrough.push((attr.to_string(), v));
            }
        }
        r.finish();
        self.model.compiler = Compiler {
            inertia_from_geom: self.settings.inertia_from_geom,
            autolimits: self.settings.autolimits,
            settotalmass: self.settings.settotalmass,
        };
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            if child.tag != "lengthrange" {
                self.ctx.error(
                    child.pos,
                    &join_path(path, &child.tag, None, index),
                    format!("unknown element <{}> in <compiler>", child.tag),
                );
            }
        }
    }

    pub(super) fn option(&mut self, elem: &Element, path: &str) {
        let r = Reader::new(self.ctx, "option", path, elem.pos, own_items(elem));
        let o = &mut self.model.option;
        if let Some(v) = r.f64("timestep") {
            if v <= 0.0 {
                r.error(Some("timestep"), "timestep must be positive");
            }
            o.timestep = v;
        }
        if let Some(v) = r.vec::<3>("gravity") {
            o.gravity = v;
        }
        if let Some(v) = r.vec::<3>("wind") {
            o.wind = v;
        }
        if let Some(v) = r.f64("density") {
            o.density = v;
        }
        if let Some(v) = r.f64("viscosity") {
            o.viscosity = v;
        }
        if let Some(v) = r.f64("impratio") {
            o.impratio = v;
        }
        if let Some(v) = r.f64("tolerance") {
            o.tolerance = v;
        }
        if let Some(v) = r.int("iterations") {
            if v < 0 {
                r.error(Some("iterations"), "iterations must not be negative");
            }
            o.iterations = v.max(0) as usize;
        }
        if let Some(v) = r.keyword(
            "integrator",
            &[
                ("Euler", Integrator::Euler),
                ("RK4", Integrator::Rk4),
                ("implicit", Integrator::Implicit),
                ("implicitfast", Integrator::ImplicitFast),
            ],
        ) {
            o.integrator = v;
        }
        if let Some(v) = r.keyword(
            "cone",
            &[("pyramidal", Cone::Pyramidal), ("elliptic", Cone::Elliptic)],
        ) {
            o.cone = v;
        }
        if let Some(v) = r.str("solver")
            && v != "Newton"
        {
            r.error(
                Some("solver"),
                format!("solver '{v}' is not supported (only the default 'Newton')"),
            );
        }
        if let Some(v) = r.int("noslip_iterations")
            && v != 0
        {
            r.error(
                Some("noslip_iterations"),
                "the noslip solver is not supported",
            );
        }
        if r.has("collision") {
            r.error(
                Some("collision"),
                "option 'collision' was removed in MuJoCo 3.0 and is not supported",
            );
        }
        if r.has("actuatorgroupdisable") {
            r.error(
                Some("actuatorgroupdisable"),
                "actuatorgroupdisable is not supported",
            );
        }
        // Solver/collision numerics and rendering-only settings: kept for the writer.
        for attr in [
            "magnetic",
            "jacobian",
            "ls_iterations",
            "ls_tolerance",
            "noslip_tolerance",
            "ccd_iterations",
            "ccd_tolerance",
            "sdf_iterations",
            "sdf_initpoints",
            "sleep_tolerance",
            "o_margin",
            "o_solref",
            "o_solimp",
            "o_friction",
        ] {
            if let Some(v) = r.str(attr) {
                self.option_passthrough.push((attr.to_string(), v));
            }
        }
        r.finish();
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            let cpath = join_path(path, &child.tag, None, index);
            if child.tag != "flag" {
                self.ctx.error(
                    child.pos,
                    &cpath,
                    format!(
                        "unknown element <{}> in <option> (expected <flag>)",
                        child.tag
                    ),
                );
                continue;
            }
            self.flags(child, &cpath);
        }
    }

    fn flags(&mut self, elem: &Element, path: &str) {
        let r = Reader::new(self.ctx, "flag", path, elem.pos, own_items(elem));
        let en = [("enable", true), ("disable", false)];
        let o = &mut self.model.option;
        if let Some(v) = r.keyword("contact", &en) {
            o.disable_contact = !v;
        }
        if let Some(v) = r.keyword("limit", &en) {
            o.disable_limit = !v;
        }
        if let Some(v) = r.keyword("gravity", &en) {
            o.disable_gravity = !v;
        }
        // Disabling these changes the dynamics in ways the model cannot express.
        for flag in [
            "constraint",
            "frictionloss",
            "spring",
            "damper",
            "clampctrl",
            "actuation",
            "filterparent",
            "eulerdamp",
            "refsafe",
        ] {
            if r.keyword(flag, &en) == Some(false) {
                r.error(
                    Some(flag),
                    format!(
                        "<flag {flag}=\"disable\"> is not supported (only the default 'enable')"
                    ),
                );
            }
        }
        for flag in ["override", "sleep"] {
            if r.keyword(flag, &en) == Some(true) {
                r.error(
                    Some(flag),
                    format!(
                        "<flag {flag}=\"enable\"> is not supported (only the default 'disable')"
                    ),
                );
            }
        }
        // No effect on the dynamics we model; kept for the writer.
        for flag in [
            "equality",
            "warmstart",
            "sensor",
            "midphase",
            "autoreset",
            "nativeccd",
            "island",
            "multiccd",
            "energy",
            "fwdinv",
            "invdiscrete",
            "diagexact",
        ] {
            if let Some(v) = r.str(flag) {
                self.flag_passthrough.push((flag.to_string(), v));
            }
        }
        r.finish();
    }
}
