//! The editable design tree on every seed design the project ships: taking a model apart and
//! putting it back is the identity, and the edits keep models consistent.

use std::path::PathBuf;

use evolution::bounds::DesignBounds;
use evolution::design::{Design, limb_length, primary_geom};
use evolution::edits::{self, MotionPlane};

fn seeds() -> Vec<(String, String, mjcf::Model)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets");
    let mut out = Vec::new();
    for dir in [
        "seeds/hopper",
        "seeds/ant",
        "seeds/swimmer",
        "seeds/gap",
        "robots",
    ] {
        let task = dir.rsplit('/').next().unwrap().to_string();
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "xml"))
            .collect();
        files.sort();
        for f in files {
            let m = mjcf::parse_file(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let task = if task == "robots" {
                f.file_stem().unwrap().to_string_lossy().into_owned()
            } else {
                task.clone()
            };
            out.push((task, f.display().to_string(), m));
        }
    }
    assert!(
        out.len() >= 15,
        "expected the shipped seeds, found {}",
        out.len()
    );
    out
}

#[test]
fn taking_apart_and_putting_back_is_the_identity() {
    for (_, name, m) in seeds() {
        let d = Design::from_model(&m);
        assert_eq!(d.body_count(), m.nbody() - 1, "{name}");
        let back = d.to_model();
        assert_eq!(back, m, "{name}: round trip changed the model");
    }
}

#[test]
fn every_seed_is_within_its_task_bounds() {
    let mut bad = Vec::new();
    for (task, name, m) in seeds() {
        let b = DesignBounds::for_task(&task.parse().unwrap());
        if let Err(e) = edits::check_bounds(&m, &b) {
            bad.push(format!("{name} ({task}): {e}"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn edits_keep_the_model_consistent() {
    for (task, name, m) in seeds() {
        let plane = MotionPlane::for_task(&task.parse().unwrap());
        let bounds = DesignBounds::for_task(&task.parse().unwrap());
        let base = Design::from_model(&m);
        let paths = base.paths();
        for p in paths.iter().skip(1) {
            // lengthen: the limb grows, children at its end move with it
            let mut d = base.clone();
            let before = d
                .node(p)
                .and_then(|n| primary_geom(n).and_then(|g| limb_length(&n.geoms[g])));
            if let Some(l) = edits::scale_length(&mut d, p, 1.2, &bounds) {
                assert!(l > before.unwrap() - 1e-12, "{name}: {l} vs {before:?}");
                let mm = d.to_model();
                assert_eq!(mm.nbody(), m.nbody());
                assert_eq!(mm.nu, m.nu);
            }
            // add a segment: one more body, hinge and motor
            let mut d = base.clone();
            if edits::add_segment(&mut d, p).is_some() {
                let mm = d.to_model();
                assert_eq!(mm.nbody(), m.nbody() + 1, "{name}");
                assert!(mm.nu > m.nu, "{name}: the new segment has a motor");
                assert_eq!(mm.nq, mm.joints.iter().map(|j| j.kind.nq()).sum::<usize>());
                let names: std::collections::HashSet<&str> =
                    mm.bodies.iter().map(|b| b.name.as_str()).collect();
                assert_eq!(names.len(), mm.nbody(), "{name}: body names stay unique");
            }
            // remove a leaf: its motors go with it
            let mut d = base.clone();
            if d.node(p).is_some_and(|n| n.children.is_empty()) {
                let removed = d.remove(p).unwrap();
                let mm = d.to_model();
                assert_eq!(mm.nbody(), m.nbody() - 1);
                assert_eq!(mm.nu, m.nu - removed.actuators.len(), "{name}");
                assert!(mm.actuators.iter().all(|a| a.joint < mm.joints.len()));
            }
        }
        // a mirrored pair: two more limbs, mirror images of each other
        let mut d = base.clone();
        if !d.roots[0].children.is_empty() {
            let before = d.roots[0].children.len();
            let [a, b] = edits::add_mirrored_pair(&mut d, 0, 0.3, &plane).unwrap();
            assert_eq!(d.roots[0].children.len(), before + 2);
            let (na, nb) = (d.node(&a).unwrap(), d.node(&b).unwrap());
            let ax = plane.mirror_axis;
            assert!((na.body.pos[ax] + nb.body.pos[ax]).abs() < 1e-12);
            let mm = d.to_model();
            let n = d.node(&a).unwrap();
            let size = 1 + count(n);
            assert_eq!(mm.nbody(), m.nbody() + 2 * size, "{name}");
        }
    }
}

fn count(n: &evolution::design::Node) -> usize {
    n.children.iter().map(|c| 1 + count(c)).sum()
}
