//! `<default>` classes resolved as MuJoCo does: the top-level `<default>` is class `main`; a
//! nested class starts as a full copy of its parent (after all of the parent's own element
//! defaults are read, whatever their order) and lays its own attributes over it; an element
//! uses its `class`, else the `childclass` of the nearest enclosing body, else `main`. All
//! actuator tags (`<motor>`, `<general>`, ...) share one actuator default per class; `<motor>`
//! resets it to a plain motor.

use std::collections::HashMap;

use crate::attrs::{Ctx, Item, overlay};
use crate::xml::{Element, Pos, bump, join_path};

/// Element kinds that have defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `<joint>`.
    Joint,
    /// `<geom>`.
    Geom,
    /// `<site>`.
    Site,
    /// `<camera>`.
    Camera,
    /// `<light>`.
    Light,
    /// `<material>`.
    Material,
    /// `<mesh>`.
    Mesh,
    /// All actuator tags.
    Actuator,
}

const KINDS: usize = 8;

fn kind_index(k: Kind) -> usize {
    k as usize
}

/// One default class.
#[derive(Debug, Clone)]
pub(crate) struct Class {
    /// Class name (`main` for the top level).
    pub name: String,
    maps: [Vec<Item>; KINDS],
    /// If the class's actuator default was last set by a servo-style tag (`<position>`, ...):
    /// the tag and where it was written.
    pub servo: Option<(String, Pos)>,
}

/// All classes of a model.
#[derive(Debug, Clone)]
pub(crate) struct Defaults {
    classes: Vec<Class>,
    by_name: HashMap<String, usize>,
}

/// Index of the `main` class.
pub(crate) const MAIN: usize = 0;

/// Actuator tags MuJoCo knows; only `motor` and `general` are supported as elements.
pub(crate) const ACTUATOR_TAGS: &[&str] = &[
    "general",
    "motor",
    "position",
    "velocity",
    "damper",
    "intvelocity",
    "orientation",
    "pid",
    "cylinder",
    "muscle",
    "adhesion",
    "dcmotor",
];

const ORIENTATION: &[&str] = &["quat", "axisangle", "xyaxes", "zaxis", "euler"];

impl Defaults {
    /// Only the `main` class, empty.
    pub fn new() -> Self {
        let main = Class {
            name: "main".into(),
            maps: Default::default(),
            servo: None,
        };
        let mut by_name = HashMap::new();
        by_name.insert("main".to_string(), MAIN);
        Defaults {
            classes: vec![main],
            by_name,
        }
    }

    /// Class index by name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The class.
    pub fn class(&self, id: usize) -> &Class {
        &self.classes[id]
    }

    /// The attributes class `id` gives elements of kind `k`.
    pub fn items(&self, id: usize, k: Kind) -> &[Item] {
        &self.classes[id].maps[kind_index(k)]
    }

    /// Reads a top-level `<default>` section.
    pub fn read_section(&mut self, ctx: &Ctx<'_>, elem: &Element, path: &str) {
        let name = elem.attr("class").map(|a| a.value.clone());
        if let Some(n) = &name
            && n != "main"
        {
            ctx.error(
                elem.pos,
                path,
                format!("the top-level default class is 'main' and cannot be renamed to '{n}'"),
            );
        }
        self.read_class(ctx, elem, MAIN, path, 0);
    }

    fn read_class(&mut self, ctx: &Ctx<'_>, elem: &Element, id: usize, path: &str, depth: usize) {
        for a in &elem.attrs {
            if a.name != "class" {
                ctx.error(
                    a.pos,
                    path,
                    format!(
                        "unknown attribute '{}' on <default> (expected 'class')",
                        a.name
                    ),
                );
            }
        }
        let mut counts = Vec::new();
        // Own element defaults first, nested classes after (MuJoCo's order).
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            let cpath = join_path(path, &child.tag, None, index);
            let kind = match child.tag.as_str() {
                "joint" => Some(Kind::Joint),
                "geom" => Some(Kind::Geom),
                "site" => Some(Kind::Site),
                "camera" => Some(Kind::Camera),
                "light" => Some(Kind::Light),
                "material" => Some(Kind::Material),
                "mesh" => Some(Kind::Mesh),
                t if ACTUATOR_TAGS.contains(&t) => Some(Kind::Actuator),
                // Defaults of elements this loader rejects anyway (they only matter if such
                // elements exist, which is an error of its own).
                "pair" | "equality" | "tendon" => None,
                "default" => continue,
                other => {
                    ctx.error(
                        child.pos,
                        &cpath,
                        format!("unknown element <{other}> in <default>"),
                    );
                    continue;
                }
            };
            if !child.children.is_empty() {
                ctx.error(
                    child.pos,
                    &cpath,
                    format!("<{}> in <default> cannot have child elements", child.tag),
                );
            }
            let Some(kind) = kind else { continue };
            let mut own: Vec<Item> = Vec::new();
            for a in &child.attrs {
                if a.name == "name" || a.name == "class" {
                    ctx.error(
                        a.pos,
                        &cpath,
                        format!("'{}' is not allowed in <default>", a.name),
                    );
                    continue;
                }
                if ORIENTATION.contains(&a.name.as_str())
                    && matches!(kind, Kind::Geom | Kind::Site | Kind::Camera)
                {
                    ctx.error(
                        a.pos,
                        &cpath,
                        format!(
                            "orientation ('{}') in <default> is not supported; write it on the element",
                            a.name
                        ),
                    );
                    continue;
                }
                own.push(Item::own(a));
            }
            for it in &mut own {
                it.own = false;
            }
            let class = &mut self.classes[id];
            let map = &mut class.maps[kind_index(kind)];
            overlay(map, own);
            if kind == Kind::Actuator {
                match child.tag.as_str() {
                    "motor" => {
                        set_motor(map, child.pos);
                        class.servo = None;
                    }
                    "general" => {}
                    other => class.servo = Some((other.to_string(), child.pos)),
                }
            }
        }
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            if child.tag != "default" {
                continue;
            }
            let name = child.attr("class").map(|a| a.value.clone());
            let cpath = join_path(path, "default", name.as_deref(), index);
            let Some(name) = name.filter(|n| !n.is_empty()) else {
                ctx.error(
                    child.pos,
                    &cpath,
                    "a nested <default> needs a non-empty 'class'",
                );
                continue;
            };
            if self.by_name.contains_key(&name) {
                ctx.error(
                    child.pos,
                    &cpath,
                    format!("default class '{name}' is defined twice"),
                );
                continue;
            }
            if depth > 50 {
                ctx.error(child.pos, &cpath, "default classes nested too deep");
                continue;
            }
            let mut class = self.classes[id].clone();
            class.name = name.clone();
            self.classes.push(class);
            let new_id = self.classes.len() - 1;
            self.by_name.insert(name, new_id);
            self.read_class(ctx, child, new_id, &cpath, depth + 1);
        }
    }
}

/// What MuJoCo's `<motor>` shortcut implies: unit fixed gain, no bias, no dynamics.
pub(crate) fn set_motor(map: &mut Vec<Item>, pos: Pos) {
    let implied = [
        ("gaintype", "fixed"),
        ("biastype", "none"),
        ("dyntype", "none"),
        ("gainprm", "1"),
    ];
    overlay(
        map,
        implied.iter().map(|(n, v)| Item {
            name: n.to_string(),
            value: v.to_string(),
            pos,
            own: false,
        }),
    );
}
