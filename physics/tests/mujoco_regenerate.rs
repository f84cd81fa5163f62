//! The stored MuJoCo references are what the project's generator writes: real MuJoCo 4.0.1
//! (through `MORPHOGEN_PYTHON`) runs `tests/mujoco/references.py` (gymnasium robots, driven
//! contact, contact pairs → `tests/data/reference/`; with `--set features` the feature models
//! of `tests/mujoco/features.py` → `tests/data/articulated/`) into a temporary directory, and every file must equal the stored
//! one: the same files, the same keys, strings and integers equal, floats equal to 1e-12 +
//! 1e-9·|x| (far below the stored precision's last digit, so any change of MuJoCo, a model or
//! a scenario fails). Without `MORPHOGEN_PYTHON` it prints `SKIPPED` and passes; under `CI=1`
//! it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The interpreter with `mujoco==4.0.1`, or `None` after the SKIPPED line (a failure under CI).
fn python() -> Option<PathBuf> {
    testkit::python_with_mujoco()
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("morphogen-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temporary directory");
    d
}

fn run(python: &Path, script: &str, args: &[&Path]) {
    let out = Command::new(python)
        .arg(repo().join(script))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    assert!(
        out.status.success(),
        "{script} failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The first difference between two JSON values, as `path: what`.
fn diff(path: &str, a: &Value, b: &Value) -> Option<String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (x, y) = (x.as_f64()?, y.as_f64()?);
            ((x - y).abs() > 1e-12 + 1e-9 * y.abs()).then(|| format!("{path}: {x} vs stored {y}"))
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{path}: {} entries vs stored {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (p, q))| diff(&format!("{path}[{i}]"), p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            let (mut kx, mut ky): (Vec<_>, Vec<_>) = (x.keys().collect(), y.keys().collect());
            kx.sort();
            ky.sort();
            if kx != ky {
                return Some(format!("{path}: keys {kx:?} vs stored {ky:?}"));
            }
            kx.into_iter()
                .find_map(|k| diff(&format!("{path}.{k}"), &x[k], &y[k]))
        }
        _ => (a != b).then(|| format!("{path}: {a} vs stored {b}")),
    }
}

fn json_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".json"))
        .collect();
    names.sort();
    names
}

fn compare_dirs(fresh: &Path, stored: &Path) {
    let names = json_files(fresh);
    assert_eq!(
        names,
        json_files(stored),
        "the generator writes other files than {} holds",
        stored.display()
    );
    for name in &names {
        let read = |d: &Path| -> Value {
            let text = std::fs::read_to_string(d.join(name)).expect("reference file");
            serde_json::from_str(&text).expect("reference JSON")
        };
        if let Some(d) = diff(name, &read(fresh), &read(stored)) {
            panic!("regenerated {name} differs from {}: {d}", stored.display());
        }
        eprintln!("{name}: regenerated file equals the stored one");
    }
}

#[test]
fn reference_rollouts_regenerate_identically() {
    let Some(py) = python() else { return };
    let out = scratch("references");
    run(
        &py,
        "tests/mujoco/references.py",
        &[Path::new("--outdir"), &out],
    );
    compare_dirs(&out, &repo().join("tests/data/reference"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn feature_rollouts_regenerate_identically() {
    let Some(py) = python() else { return };
    let out = scratch("articulated-references");
    run(
        &py,
        "tests/mujoco/references.py",
        &[
            Path::new("--set"),
            Path::new("features"),
            Path::new("--outdir"),
            &out,
        ],
    );
    compare_dirs(&out, &repo().join("tests/data/articulated"));
    let _ = std::fs::remove_dir_all(&out);
}

/// The 15-body reference design is `physics::bench::tree_xml(15)`, the benchmark's
/// evolved-size tree, byte for byte.
#[test]
fn tree15_model_is_the_benchmark_tree() {
    let stored = std::fs::read_to_string(repo().join("tests/mujoco/models/tree15.xml"))
        .expect("tests/mujoco/models/tree15.xml");
    assert_eq!(stored, physics::bench::tree_xml(15));
}

#[test]
fn json_diff_finds_a_changed_digit() {
    let a: Value = serde_json::from_str(r#"{"q": [[1.0, 2.5]], "n": 3}"#).unwrap();
    let b: Value = serde_json::from_str(r#"{"q": [[1.0, 2.5000001]], "n": 3}"#).unwrap();
    assert_eq!(diff("f", &a, &a), None);
    assert!(diff("f", &a, &b).unwrap().contains("f.q[0][1]"));
}
