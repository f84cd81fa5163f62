//! Differential test against dimforge's `mjcf-rs` 0.36.1 (an independent pure-Rust MJCF
//! parser): on every corpus file both load, the resolved attributes of every body, joint, geom
//! and actuator must agree. Where they disagree MuJoCo decides (our values are checked against
//! real MuJoCo in `mujoco_check.rs`); each known disagreement is listed in [`KNOWN`] with the
//! reason, and any other disagreement fails the test.

mod common;

use common::*;
use mjcf_rs::body::{GeomType, JointType};

/// Kinds of disagreement where `mjcf-rs` differs from MuJoCo (suffix of the field label, why).
/// Our values for these fields are checked against real MuJoCo in `mujoco_check.rs`.
const KNOWN: &[(&str, &str)] = &[
    (
        ".friction",
        "a partial `friction` on an element keeps the class default's remaining entries in MuJoCo; mjcf-rs fills them from the built-in default (0.005, 0.0001)",
    ),
    (
        ".size",
        "a partial `size` keeps the class default's remaining entries in MuJoCo; mjcf-rs zero-fills them",
    ),
    (
        ".range(ball)",
        "MuJoCo converts ball-joint ranges from degrees; mjcf-rs converts hinge ranges only",
    ),
    (
        ".quat(zaxis spin)",
        "for zaxis antiparallel to +z MuJoCo rotates by pi about x, mjcf-rs (glam from_rotation_arc) about y: same z axis, different frame",
    ),
];

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

fn vclose(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| close(*x, *y))
}

fn qclose(a: &[f64; 4], b: &[f64; 4]) -> bool {
    vclose(a, b) || vclose(a, &b.map(|x| -x))
}

fn normalized(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|x| x / n) } else { v }
}

struct Diff {
    file: String,
    list: Vec<(String, String)>,
}

impl Diff {
    fn num(&mut self, what: &str, ours: f64, theirs: f64) {
        if !close(ours, theirs) {
            self.list
                .push((what.into(), format!("ours {ours} vs mjcf-rs {theirs}")));
        }
    }
    fn vec(&mut self, what: &str, ours: &[f64], theirs: &[f64]) {
        if !vclose(ours, theirs) {
            self.list
                .push((what.into(), format!("ours {ours:?} vs mjcf-rs {theirs:?}")));
        }
    }
    fn eq<T: PartialEq + std::fmt::Debug>(&mut self, what: &str, ours: T, theirs: T) {
        if ours != theirs {
            self.list
                .push((what.into(), format!("ours {ours:?} vs mjcf-rs {theirs:?}")));
        }
    }
}

/// Orientation disagreement, classified: same z axis (a zaxis frame's spin) or not.
fn quat(d: &mut Diff, label: &str, ours: &[f64; 4], theirs: &[f64; 4]) {
    if qclose(ours, theirs) {
        return;
    }
    let z = [0.0, 0.0, 1.0];
    let same_z = vclose(
        &mjcf::math::rotate(ours, &z),
        &mjcf::math::rotate(theirs, &z),
    );
    let what = if same_z {
        format!("{label}.quat(zaxis spin)")
    } else {
        format!("{label}.quat")
    };
    d.list
        .push((what, format!("ours {ours:?} vs mjcf-rs {theirs:?}")));
}

fn pose_quat(p: &mjcf_rs::Pose) -> [f64; 4] {
    let q = p.rotation;
    [q.w, q.x, q.y, q.z]
}

fn pose_pos(p: &mjcf_rs::Pose) -> [f64; 3] {
    let t = p.translation;
    [t.x, t.y, t.z]
}

fn label(name: &Option<String>, i: usize) -> String {
    name.clone().unwrap_or_else(|| format!("#{i}"))
}

fn compare(file: &str, ours: &mjcf::Model, theirs: &mjcf_rs::Model) -> Diff {
    let mut d = Diff {
        file: file.to_string(),
        list: Vec::new(),
    };
    d.eq("nbody", ours.bodies.len(), theirs.bodies.len());
    if ours.bodies.len() != theirs.bodies.len() {
        return d;
    }
    let autolimits = theirs.compiler.autolimits;
    let mut geom_index = 0;
    let mut joint_index = 0;
    for (i, (ob, te)) in ours.bodies.iter().zip(&theirs.bodies).enumerate() {
        let tb = &te.body;
        let bl = format!("body[{}]", label(&tb.name, i));
        if i > 0 {
            d.eq(
                &format!("{bl}.name"),
                ob.name.as_str(),
                tb.name.as_deref().unwrap_or(""),
            );
            d.eq(&format!("{bl}.parent"), Some(ob.parent), te.parent);
            d.vec(&format!("{bl}.pos"), &ob.pos, &pose_pos(&tb.pose));
            quat(&mut d, &bl, &ob.quat, &pose_quat(&tb.pose));
            d.num(&format!("{bl}.gravcomp"), ob.gravcomp, tb.gravcomp);
        }
        d.eq(&format!("{bl}.njoint"), ob.joints.len(), tb.joints.len());
        d.eq(&format!("{bl}.ngeom"), ob.geoms.len(), tb.geoms.len());
        d.eq(&format!("{bl}.nsite"), ob.sites.len(), tb.sites.len());
        for (oj, tj) in ob.joints.iter().map(|&j| &ours.joints[j]).zip(&tb.joints) {
            let jl = format!("joint[{}]", label(&tj.name, joint_index));
            joint_index += 1;
            let kind = match tj.type_ {
                JointType::Hinge => mjcf::JointKind::Hinge,
                JointType::Slide => mjcf::JointKind::Slide,
                JointType::Ball => mjcf::JointKind::Ball,
                JointType::Free => mjcf::JointKind::Free,
            };
            d.eq(&format!("{jl}.type"), oj.kind, kind);
            if kind == mjcf::JointKind::Free {
                continue;
            }
            d.vec(&format!("{jl}.pos"), &oj.pos, &tj.pos);
            if kind != mjcf::JointKind::Ball {
                d.vec(&format!("{jl}.axis"), &oj.axis, &normalized(tj.axis));
            }
            let limited = tj
                .limited
                .resolve(autolimits, tj.range.is_some_and(|r| r[0] < r[1]));
            d.eq(&format!("{jl}.limited"), oj.limited, limited);
            if oj.limited {
                let suffix = if kind == mjcf::JointKind::Ball {
                    ".range(ball)"
                } else {
                    ".range"
                };
                d.vec(
                    &format!("{jl}{suffix}"),
                    &oj.range,
                    &tj.range.unwrap_or([0.0; 2]),
                );
            }
            d.num(&format!("{jl}.ref"), oj.reference, tj.ref_);
            d.num(&format!("{jl}.springref"), oj.springref, tj.springref);
            d.num(&format!("{jl}.stiffness"), oj.stiffness, tj.stiffness);
            d.num(&format!("{jl}.damping"), oj.damping, tj.damping);
            d.num(&format!("{jl}.armature"), oj.armature, tj.armature);
            d.num(
                &format!("{jl}.frictionloss"),
                oj.frictionloss,
                tj.frictionloss,
            );
            d.num(&format!("{jl}.margin"), oj.margin, tj.margin);
        }
        for (og, tg) in ob.geoms.iter().map(|&g| &ours.geoms[g]).zip(&tb.geoms) {
            let gl = format!("geom[{}]", label(&tg.name, geom_index));
            geom_index += 1;
            let kind = match tg.type_ {
                GeomType::Plane => Some(mjcf::GeomKind::Plane),
                GeomType::Hfield => Some(mjcf::GeomKind::HField),
                GeomType::Sphere => Some(mjcf::GeomKind::Sphere),
                GeomType::Capsule => Some(mjcf::GeomKind::Capsule),
                GeomType::Ellipsoid => Some(mjcf::GeomKind::Ellipsoid),
                GeomType::Cylinder => Some(mjcf::GeomKind::Cylinder),
                GeomType::Box => Some(mjcf::GeomKind::Box),
                _ => None,
            };
            d.eq(&format!("{gl}.type"), Some(og.kind), kind);
            let n = match og.kind {
                mjcf::GeomKind::Plane => 3,
                mjcf::GeomKind::HField => 0,
                mjcf::GeomKind::Sphere => 1,
                mjcf::GeomKind::Capsule | mjcf::GeomKind::Cylinder => 2,
                mjcf::GeomKind::Ellipsoid | mjcf::GeomKind::Box => 3,
            };
            match tg.fromto {
                // mjcf-rs keeps fromto as written; compare it and the radius.
                Some(ft) => {
                    d.vec(
                        &format!("{gl}.fromto"),
                        &og.fromto.unwrap_or([f64::NAN; 6]),
                        &ft,
                    );
                    d.num(&format!("{gl}.size[0]"), og.size[0], tg.size[0]);
                }
                None => {
                    d.vec(&format!("{gl}.size"), &og.size[..n], &tg.size[..n]);
                    d.vec(&format!("{gl}.pos"), &og.pos, &pose_pos(&tg.pose));
                    quat(&mut d, &gl, &og.quat, &pose_quat(&tg.pose));
                }
            }
            d.vec(&format!("{gl}.friction"), &og.friction, &tg.friction);
            d.eq(&format!("{gl}.contype"), og.contype, tg.contype);
            d.eq(&format!("{gl}.conaffinity"), og.conaffinity, tg.conaffinity);
            d.eq(&format!("{gl}.condim"), og.condim, tg.condim);
            d.eq(&format!("{gl}.group"), og.group, tg.group);
            d.eq(&format!("{gl}.priority"), og.priority, tg.priority);
            d.num(&format!("{gl}.margin"), og.margin, tg.margin);
            d.vec(
                &format!("{gl}.rgba"),
                &og.rgba,
                &tg.rgba.unwrap_or([0.5, 0.5, 0.5, 1.0]),
            );
            d.eq(
                &format!("{gl}.material"),
                og.material.clone(),
                tg.material.clone(),
            );
            if tg.mass.is_none() && i > 0 {
                d.num(
                    &format!("{gl}.density"),
                    og.density,
                    tg.density.unwrap_or(1000.0),
                );
            }
            if let Some(m) = tg.mass.filter(|_| og.mass > 0.0) {
                d.num(&format!("{gl}.mass"), og.mass, m);
            }
        }
    }
    d.eq("nu", ours.actuators.len(), theirs.actuators.len());
    for (k, (oa, ta)) in ours.actuators.iter().zip(&theirs.actuators).enumerate() {
        let al = format!("actuator[{}]", label(&ta.name, k));
        d.eq(
            &format!("{al}.joint"),
            Some(ours.joints[oa.joint].name.clone()),
            ta.joint.clone(),
        );
        d.vec(&format!("{al}.gear"), &oa.gear, &ta.gear);
        let limited = ta
            .ctrl_limited
            .resolve(autolimits, ta.ctrl_range.is_some_and(|r| r[0] < r[1]));
        d.eq(&format!("{al}.ctrllimited"), oa.ctrllimited, limited);
        if oa.ctrllimited {
            d.vec(
                &format!("{al}.ctrlrange"),
                &oa.ctrlrange,
                &ta.ctrl_range.unwrap_or([0.0; 2]),
            );
        }
        let flimited = ta
            .force_limited
            .resolve(autolimits, ta.force_range.is_some_and(|r| r[0] < r[1]));
        d.eq(&format!("{al}.forcelimited"), oa.forcelimited, flimited);
    }
    d.eq("timestep", ours.option.timestep, theirs.option.timestep);
    d.vec("gravity", &ours.option.gravity, &theirs.option.gravity);
    d
}

#[test]
fn mjcf_rs_agrees_on_every_file_both_load() {
    let mut unexpected = Vec::new();
    let mut known_counts = vec![0usize; KNOWN.len()];
    let mut both = 0;
    let mut only_ours = Vec::new();
    for f in loadable() {
        let name = rel(&f);
        let ours = mjcf::parse_file(&f).unwrap();
        let theirs = match mjcf_rs::Model::from_file(&f) {
            Ok(t) => t,
            Err(e) => {
                only_ours.push(format!("{name}: {e}"));
                continue;
            }
        };
        both += 1;
        let d = compare(&name, &ours, &theirs);
        for (what, msg) in d.list {
            match KNOWN.iter().position(|(suffix, _)| what.ends_with(suffix)) {
                Some(k) => known_counts[k] += 1,
                None => unexpected.push(format!("{}: {what}: {msg}", d.file)),
            }
        }
    }
    println!("both parsers load {both} files; only ours: {only_ours:#?}");
    for ((suffix, why), n) in KNOWN.iter().zip(&known_counts) {
        println!("{n:4} known disagreements {suffix}: {why}");
    }
    assert!(both >= 20, "only {both} files loaded by both");
    assert!(
        unexpected.is_empty(),
        "unexplained disagreements:\n{}",
        unexpected.join("\n")
    );
    for ((suffix, _), n) in KNOWN.iter().zip(&known_counts) {
        assert!(
            *n > 0,
            "known disagreement {suffix} no longer occurs; remove it from KNOWN"
        );
    }
}
