//! Every MJCF file of `tests/data/mjcf/` and `assets/` loads, except the ones listed in
//! `docs/mjcf.md` as needing unsupported features, which are rejected with the expected,
//! located error.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// All `*.xml` files under `dir`, sorted.
pub fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "xml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Files that must be rejected (path relative to tests/data/mjcf, expected message part).
const REJECTED: &[(&str, &str)] = &[
    ("t2a/ant.xml", "coordinate=\"global\" is not supported"),
    ("t2a/gap.xml", "coordinate=\"global\" is not supported"),
    ("t2a/hopper.xml", "coordinate=\"global\" is not supported"),
    ("t2a/swimmer.xml", "coordinate=\"global\" is not supported"),
    (
        "t2a/materials.xml",
        "texture file './common/grass.png' not found",
    ),
    (
        "t2a/skybox.xml",
        "texture file './common/sky1.png' not found",
    ),
    (
        "t2a/nge/fish3d.xml",
        "included file './common/visual.xml' not found",
    ),
    (
        "t2a/nge/hopper.xml",
        "included file './common/skybox.xml' not found",
    ),
    (
        "t2a/nge/walker.xml",
        "included file './common/visual.xml' not found",
    ),
];

#[test]
fn corpus_loads_or_is_rejected_as_documented() {
    let data = root().join("tests/data/mjcf");
    let mut files = xml_files(&data);
    files.extend(xml_files(&root().join("assets")));
    assert!(files.len() >= 20, "corpus not found at {}", data.display());
    let mut problems = Vec::new();
    let mut loaded = 0;
    for f in &files {
        let rel = f
            .strip_prefix(&data)
            .unwrap_or(f)
            .to_string_lossy()
            .replace('\\', "/");
        let expected = REJECTED.iter().find(|(p, _)| *p == rel).map(|(_, m)| *m);
        match (mjcf::parse_file(f), expected) {
            (Ok(_), None) => loaded += 1,
            (Ok(_), Some(msg)) => {
                problems.push(format!("{rel}: loaded, expected an error with '{msg}'"))
            }
            (Err(e), None) => problems.push(format!("{rel}: {e}")),
            (Err(e), Some(msg)) => {
                let text = e.to_string();
                if !text.contains(msg) {
                    problems.push(format!("{rel}: error does not mention '{msg}':\n{text}"));
                }
                // Every rejection is located.
                for d in e.diagnostics() {
                    if d.line == 0 {
                        problems.push(format!("{rel}: diagnostic without a line: {d}"));
                    }
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(loaded >= 10, "only {loaded} files loaded");
}

#[test]
fn gap_height_field_is_loaded_from_png() {
    let m = mjcf::parse_file(root().join("tests/data/mjcf/t2a/local_mj3/gap.xml")).unwrap();
    assert_eq!(m.hfields.len(), 1);
    let h = &m.hfields[0];
    assert_eq!((h.nrow, h.ncol), (369, 496));
    assert_eq!(h.size, [32.0, 32.0, 2.0, 0.1]);
    assert_eq!(h.data.len(), 369 * 496);
    let (lo, hi) = h
        .data
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert_eq!((lo, hi), (0.0, 1.0));
    let floor = &m.geoms[m.geom_id("floor1").unwrap()];
    assert_eq!(floor.kind, mjcf::GeomKind::HField);
    assert_eq!(floor.hfield, Some(0));
    assert_eq!(floor.size, [32.0, 32.0, 0.25 * 2.0 + 0.5 * 0.1]);
}
