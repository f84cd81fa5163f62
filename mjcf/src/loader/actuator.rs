//! `<actuator>`: `<motor>` and `<general>` that is a motor (fixed unit gain, no bias, no
//! activation dynamics) on a hinge or slide joint; `ctrllimited`/`forcelimited` resolved with
//! MuJoCo's `autolimits` rules. Servos and other transmissions are errors.

use super::Builder;
use crate::attrs::{Reader, Tri};
use crate::defaults::{ACTUATOR_TAGS, Kind, set_motor};
use crate::model::*;
use crate::xml::{Element, bump, join_path};

/// Attributes only `<general>` accepts.
const GENERAL_ONLY: &[&str] = &[
    "dyntype",
    "gaintype",
    "biastype",
    "dynprm",
    "gainprm",
    "biasprm",
    "actdim",
    "actearly",
    "actlimited",
    "actrange",
];

impl<'c, 'a> Builder<'c, 'a> {
    pub(super) fn actuators(&mut self, elem: &Element, path: &str) {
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
                "motor" | "general" => self.actuator(child, &cpath),
                t if ACTUATOR_TAGS.contains(&t) => self.ctx.error(
                    child.pos,
                    &cpath,
                    format!(
                        "<{t}> actuators are not supported (only <motor> and motor-like <general>): they change the dynamics"
                    ),
                ),
                "plugin" => self.ctx.error(child.pos, &cpath, "actuator plugins are not supported"),
                other => self.ctx.error(child.pos, &cpath, format!("unknown actuator <{other}>")),
            }
        }
    }

    fn actuator(&mut self, elem: &Element, path: &str) {
        let class = self.class_of(elem, path, crate::defaults::MAIN);
        let is_motor = elem.tag == "motor";
        let mut items = self.merged(elem, class, Kind::Actuator);
        if is_motor {
            for a in &elem.attrs {
                if GENERAL_ONLY.contains(&a.name.as_str()) {
                    self.ctx.error(
                        a.pos,
                        path,
                        format!(
                            "'{}' is not an attribute of <motor> (use <general>)",
                            a.name
                        ),
                    );
                }
            }
            set_motor(&mut items, elem.pos);
        } else if let Some((tag, pos)) = &self.defaults.class(class).servo {
            let (file, line, _) = self.ctx.sources.locate(*pos);
            self.ctx.error(
                elem.pos,
                path,
                format!(
                    "this <general> inherits servo parameters from a <{tag}> default ({file}:{line}); servos are not supported"
                ),
            );
        }
        let r = Reader::new(self.ctx, &elem.tag, path, elem.pos, items);
        let name = r.str("name").unwrap_or_default();
        if !name.is_empty() && self.model.actuators.iter().any(|a| a.name == name) {
            r.error(Some("name"), format!("repeated actuator name '{name}'"));
        }
        let ctrl_lim = r.tri("ctrllimited").unwrap_or(Tri::Auto);
        let force_lim = r.tri("forcelimited").unwrap_or(Tri::Auto);
        let ctrlrange = r.vec::<2>("ctrlrange").unwrap_or([0.0; 2]);
        let forcerange = r.vec::<2>("forcerange").unwrap_or([0.0; 2]);
        let (gear, _) = r.partial("gear", [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for (attr, ok) in [
            ("dyntype", "none"),
            ("gaintype", "fixed"),
            ("biastype", "none"),
        ] {
            if let Some(v) = r.str(attr)
                && v != ok
            {
                r.error(
                        Some(attr),
                        format!("<general {attr}=\"{v}\"> is not a motor (only {attr}=\"{ok}\" is supported)"),
                    );
            }
        }
        let (gainprm, _) = r.partial(
            "gainprm",
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        if gainprm[0] != 1.0 {
            r.error(
                Some("gainprm"),
                format!(
                    "gainprm[0] = {} is not supported (only 1; scale 'gear' instead)",
                    gainprm[0]
                ),
            );
        }
        if let Some(d) = r.int("actdim")
            && d > 0
        {
            r.error(
                Some("actdim"),
                "actuators with activation state (actdim > 0) are not supported",
            );
        }
        if r.tri("actlimited") == Some(Tri::True) {
            r.error(
                Some("actlimited"),
                "actlimited needs activation dynamics, which are not supported",
            );
        }
        for attr in ["damping", "armature", "delay"] {
            if r.f64(attr).is_some_and(|x| x != 0.0) {
                r.error(Some(attr), format!("actuator {attr} is not supported"));
            }
        }
        for attr in [
            "tendon",
            "site",
            "body",
            "cranksite",
            "slidersite",
            "refsite",
        ] {
            if r.has(attr) {
                r.error(
                    Some(attr),
                    format!("actuator transmission '{attr}' is not supported (only 'joint')"),
                );
            }
        }
        r.accept(&[
            "group",
            "user",
            "lengthrange",
            "dynprm",
            "biasprm",
            "actearly",
            "actrange",
            "cranklength",
            "nsample",
            "interp",
            "velrange",
            "ffrange",
            "ctrlspec",
        ]);
        let joint_name = r.str("joint").or_else(|| r.str("jointinparent"));
        let joint = match &joint_name {
            None => {
                r.error(None, "the actuator needs a 'joint' to act on");
                None
            }
            Some(j) => match self.model.joint_id(j) {
                None => {
                    r.error(Some("joint"), format!("no joint named '{j}'"));
                    None
                }
                Some(id) => {
                    let kind = self.model.joints[id].kind;
                    if !matches!(kind, JointKind::Hinge | JointKind::Slide) {
                        r.error(
                            Some("joint"),
                            format!("joint '{j}' is a {kind:?} joint; motors are supported on hinge and slide joints only"),
                        );
                    }
                    Some(id)
                }
            },
        };
        let auto = self.settings.autolimits;
        let ctrllimited = resolve_limit(&r, "ctrl", ctrl_lim, ctrlrange, auto);
        let forcelimited = resolve_limit(&r, "force", force_lim, forcerange, auto);
        r.finish();
        self.actuator_pos.push(elem.pos);
        self.model.actuators.push(Actuator {
            name,
            kind: if is_motor {
                ActuatorKind::Motor
            } else {
                ActuatorKind::General
            },
            joint: joint.unwrap_or(0),
            gear,
            ctrllimited,
            ctrlrange,
            forcelimited,
            forcerange,
        });
    }
}

/// MuJoCo's rule: `true`, or `auto` with a non-empty range (with autolimits; without it a range
/// and no explicit `…limited` is an error).
fn resolve_limit(
    r: &Reader<'_, '_>,
    what: &str,
    lim: Tri,
    range: [f64; 2],
    autolimits: bool,
) -> bool {
    let attr = format!("{what}range");
    if lim == Tri::Auto && !autolimits && range != [0.0, 0.0] {
        r.error(
            Some(&attr),
            format!(
                "actuator has '{what}range' but not '{what}limited': set compiler autolimits=\"true\", give {what}limited=\"true\" or \"false\", or remove '{what}range'"
            ),
        );
    }
    let limited = lim == Tri::True || (lim == Tri::Auto && range[0] < range[1]);
    if limited && range[0] >= range[1] {
        r.error(
            Some(&attr),
            format!(
                "{attr} [{}, {}] is empty (lower bound must be below upper)",
                range[0], range[1]
            ),
        );
    }
    limited
}
