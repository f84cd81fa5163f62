//! Shared helpers of the integration tests: the corpus (every `*.xml` of `tests/data/mjcf/`
//! and `assets/`, so new files are checked automatically) and the documented rejections.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `tests/data/mjcf`.
pub fn data() -> PathBuf {
    root().join("tests/data/mjcf")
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

/// Every corpus file: `tests/data/mjcf/**/*.xml` then `assets/**/*.xml`.
pub fn corpus() -> Vec<PathBuf> {
    let mut files = xml_files(&data());
    files.extend(xml_files(&root().join("assets")));
    files
}

/// A short name for messages: relative to `tests/data/mjcf` or to the root.
pub fn rel(path: &Path) -> String {
    let p = path
        .strip_prefix(data())
        .or_else(|_| path.strip_prefix(root()))
        .unwrap_or(path);
    p.to_string_lossy().replace('\\', "/")
}

/// Files that must be rejected (relative name, part of the expected message); see
/// `docs/mjcf.md`.
pub const REJECTED: &[(&str, &str)] = &[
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

/// Loadable files with passive joints (hinges no motor drives): valid MJCF, refused only by the
/// design rules (`ValidateOptions::design`), once per passive joint (relative name, joints).
pub const PASSIVE: &[(&str, &[&str])] = &[
    ("dm_control/cartpole.xml", &["hinge_1"]),
    (
        "gymnasium/inverted_double_pendulum.xml",
        &["hinge", "hinge2"],
    ),
    ("gymnasium/inverted_pendulum.xml", &["hinge"]),
];

/// The expected rejection message of a file, if it is one of [`REJECTED`].
pub fn expected_rejection(path: &Path) -> Option<&'static str> {
    let r = rel(path);
    REJECTED.iter().find(|(p, _)| *p == r).map(|(_, m)| *m)
}

/// Corpus files that must load.
pub fn loadable() -> Vec<PathBuf> {
    corpus()
        .into_iter()
        .filter(|p| expected_rejection(p).is_none())
        .collect()
}

/// The first place where two models differ (as JSON paths), for failure messages.
pub fn first_difference(a: &mjcf::Model, b: &mjcf::Model) -> String {
    let ja = serde_json::to_value(a).unwrap();
    let jb = serde_json::to_value(b).unwrap();
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
        use serde_json::Value::*;
        match (a, b) {
            (Object(x), Object(y)) => {
                for (k, v) in x {
                    if let Some(d) = walk(&format!("{path}.{k}"), v, y.get(k).unwrap_or(&Null)) {
                        return Some(d);
                    }
                }
                None
            }
            (Array(x), Array(y)) => {
                if x.len() != y.len() {
                    return Some(format!("{path}: length {} vs {}", x.len(), y.len()));
                }
                x.iter()
                    .zip(y)
                    .enumerate()
                    .find_map(|(i, (p, q))| walk(&format!("{path}[{i}]"), p, q))
            }
            _ => (a != b).then(|| format!("{path}: {a} vs {b}")),
        }
    }
    walk("model", &ja, &jb).unwrap_or_else(|| "(no JSON difference)".into())
}
