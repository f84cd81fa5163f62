//! Cross-references MuJoCo resolves by name and refuses when they dangle: geom and site
//! materials, material textures, camera targets, sensor objects, contact exclusions (see
//! `mod.rs`), and keyframe sizes. Checked at the end, when every name is known, so that an
//! edited genotype that would not load in MuJoCo is rejected here with a located error.

use super::Builder;
use crate::model::RawElement;
use crate::xml::{Element, Pos, bump, join_path};

/// What a name refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RefKind {
    /// `<material>` asset.
    Material,
    /// `<texture>` asset.
    Texture,
    /// Body.
    Body,
    /// Joint.
    Joint,
    /// Geom.
    Geom,
    /// Site.
    Site,
    /// Actuator.
    Actuator,
}

/// A name to resolve at the end.
#[derive(Debug, Clone)]
pub(crate) struct PendingRef {
    pub pos: Pos,
    pub path: String,
    pub attr: String,
    pub kind: RefKind,
    pub name: String,
}

fn asset_names(assets: &[RawElement], tag: &str) -> Vec<String> {
    assets
        .iter()
        .filter(|a| a.tag == tag)
        .filter_map(|a| {
            let attr = |k: &str| {
                a.attrs
                    .iter()
                    .find(|(n, _)| n == k)
                    .map(|(_, v)| v.as_str())
            };
            match attr("name") {
                Some(n) => Some(n.to_string()),
                // MuJoCo names an unnamed file asset after its file.
                None => attr("file").and_then(|f| {
                    std::path::Path::new(f)
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                }),
            }
        })
        .collect()
}

impl<'c, 'a> Builder<'c, 'a> {
    /// Records a name to resolve at the end.
    pub(crate) fn want(&mut self, pos: Pos, path: &str, attr: &str, kind: RefKind, name: &str) {
        self.pending_refs.push(PendingRef {
            pos,
            path: path.to_string(),
            attr: attr.to_string(),
            kind,
            name: name.to_string(),
        });
    }

    /// `<sensor>`: kept verbatim, but the objects it names must exist.
    pub(super) fn sensors(&mut self, elem: &Element, path: &str) {
        for a in &elem.attrs {
            self.ctx.error(
                a.pos,
                path,
                format!("unknown attribute '{}' on <sensor>", a.name),
            );
        }
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            let name = child.attr("name").map(|a| a.value.as_str());
            let cpath = join_path(path, &child.tag, name, index);
            for a in &child.attrs {
                let kind = match a.name.as_str() {
                    "site" => Some(RefKind::Site),
                    "joint" => Some(RefKind::Joint),
                    "body" => Some(RefKind::Body),
                    "actuator" => Some(RefKind::Actuator),
                    "geom" => Some(RefKind::Geom),
                    "objname" | "refname" => {
                        let type_attr = if a.name == "objname" {
                            "objtype"
                        } else {
                            "reftype"
                        };
                        match child.attr(type_attr).map(|t| t.value.as_str()) {
                            Some("body" | "xbody") => Some(RefKind::Body),
                            Some("geom") => Some(RefKind::Geom),
                            Some("site") => Some(RefKind::Site),
                            Some("joint") => Some(RefKind::Joint),
                            Some("actuator") => Some(RefKind::Actuator),
                            _ => None,
                        }
                    }
                    "tendon" => {
                        self.ctx.error(
                            a.pos,
                            &cpath,
                            "tendon sensors need tendons, which are not supported",
                        );
                        None
                    }
                    _ => None,
                };
                if let Some(kind) = kind {
                    self.want(a.pos, &cpath, &a.name, kind, &a.value);
                }
            }
            self.model.passthrough.sensors.push(super::raw(child));
        }
    }

    /// Resolves every pending name and checks keyframe sizes.
    pub(super) fn check_refs(&self) {
        let m = &self.model;
        let materials = asset_names(&m.passthrough.assets, "material");
        let textures = asset_names(&m.passthrough.assets, "texture");
        for r in &self.pending_refs {
            let n = r.name.as_str();
            let (found, what) = match r.kind {
                RefKind::Material => (materials.iter().any(|x| x == n), "material"),
                RefKind::Texture => (textures.iter().any(|x| x == n), "texture"),
                RefKind::Body => (m.body_id(n).is_some(), "body"),
                RefKind::Joint => (m.joint_id(n).is_some(), "joint"),
                RefKind::Geom => (m.geom_id(n).is_some(), "geom"),
                RefKind::Site => (m.sites.iter().any(|s| s.name == n), "site"),
                RefKind::Actuator => (m.actuators.iter().any(|a| a.name == n), "actuator"),
            };
            if !found {
                self.ctx.error(
                    r.pos,
                    &r.path,
                    format!("{}=\"{n}\": there is no {what} named '{n}'", r.attr),
                );
            }
        }
        for (elem, path) in &self.keyframes {
            let mut counts = Vec::new();
            for key in &elem.children {
                let index = bump(&mut counts, &key.tag);
                let kpath = join_path(
                    path,
                    &key.tag,
                    key.attr("name").map(|a| a.value.as_str()),
                    index,
                );
                for a in &key.attrs {
                    let expected = match a.name.as_str() {
                        "qpos" => Some(m.nq),
                        "qvel" => Some(m.nv),
                        "ctrl" => Some(m.nu),
                        "act" | "mpos" | "mquat" => Some(0),
                        _ => None,
                    };
                    let Some(expected) = expected else { continue };
                    let got = a.value.split_whitespace().count();
                    if got != expected {
                        self.ctx.error(
                            a.pos,
                            &kpath,
                            format!(
                                "keyframe {} has {got} values, the model needs {expected} (remove or update the keyframe after changing joints or actuators)",
                                a.name
                            ),
                        );
                    }
                }
            }
        }
    }
}
