//! The invariants ARCHITECTURE.md states about the crate graph and about who knows what,
//! checked on the sources: the crates depend only downwards, `testkit` is test support only,
//! no crate outside `physics` names a backend type, `rl` never reads XML, and only
//! `evolution::RunDir` (and the binary) knows the run directory's file names.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Our crates (workspace dependency keys) with their folder and layer: a crate may depend
/// only on crates of a lower layer (the order of ARCHITECTURE.md).
const CRATES: &[(&str, &str, u32)] = &[
    ("mjcf", "mjcf", 0),
    ("llm", "evolution/llm", 0),
    ("physics", "physics", 1),
    ("ted", "evolution/ted", 1),
    ("tasks", "tasks", 2),
    ("rl", "rl", 3),
    ("evolution", "evolution", 4),
    ("report", "report", 5),
    ("lab", "lab", 6),
    ("morphogen", ".", 7),
];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The dependency keys of one `[section]` of a Cargo.toml (`name.workspace = true` or
/// `name = ...` lines).
fn section_keys(manifest: &str, section: &str) -> Vec<String> {
    let mut keys = Vec::new();
    let mut inside = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == format!("[{section}]");
            continue;
        }
        if !inside || line.is_empty() || line.starts_with('#') {
            continue;
        }
        let key = line.split(['=', '.', ' ']).next().unwrap_or("");
        keys.push(key.to_string());
    }
    keys
}

fn ours() -> BTreeMap<&'static str, (&'static str, u32)> {
    CRATES
        .iter()
        .map(|&(k, dir, layer)| (k, (dir, layer)))
        .collect()
}

#[test]
fn crates_depend_only_on_lower_layers() {
    let ours = ours();
    for &(name, dir, layer) in CRATES {
        let manifest = read(&repo().join(dir).join("Cargo.toml"));
        for dep in section_keys(&manifest, "dependencies") {
            if let Some(&(_, dep_layer)) = ours.get(dep.as_str()) {
                assert!(
                    dep_layer < layer,
                    "{name} (layer {layer}) depends on {dep} (layer {dep_layer}): data flows one way"
                );
            }
            assert_ne!(dep, "testkit", "{name} uses testkit outside its tests");
        }
    }
    let mjcf = read(&repo().join("mjcf/Cargo.toml"));
    let internal: Vec<_> = section_keys(&mjcf, "dependencies")
        .into_iter()
        .filter(|d| ours.contains_key(d.as_str()) || d == "testkit")
        .collect();
    assert!(internal.is_empty(), "mjcf depends on {internal:?}");
}

#[test]
fn testkit_has_no_dependencies() {
    let manifest = read(&repo().join("testkit/Cargo.toml"));
    assert_eq!(
        section_keys(&manifest, "dependencies"),
        Vec::<String>::new()
    );
}

/// The non-test Rust sources under `dir` (each file cut at its first `#[cfg(test)]`).
fn library_sources(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = read(&path);
                let code = text.split("#[cfg(test)]").next().unwrap_or("").to_string();
                out.push((path, code));
            }
        }
    }
    assert!(!out.is_empty(), "no sources under {}", dir.display());
    out
}

/// Library sources of every crate but `except` (by dependency key).
fn sources_outside(except: &[&str]) -> Vec<(PathBuf, String)> {
    CRATES
        .iter()
        .filter(|(k, _, _)| !except.contains(k))
        .flat_map(|&(_, dir, _)| library_sources(&repo().join(dir).join("src")))
        .collect()
}

fn assert_absent(sources: &[(PathBuf, String)], needles: &[&str], why: &str) {
    for (path, code) in sources {
        for needle in needles {
            assert!(
                !code.contains(needle),
                "{} names `{needle}`: {why}",
                path.display()
            );
        }
    }
}

#[test]
fn only_physics_names_a_backend_type() {
    // The two backends behind `physics::Backend`. (Real MuJoCo, `physics::mujoco::MujocoSim`,
    // is the reference a task is replayed on, not a backend: `tasks::make_in_mujoco` names it.)
    let types = ["ArticulatedSim", "RapierSim", "RapierConfig"];
    assert_absent(
        &sources_outside(&["physics"]),
        &types,
        "callers pick a Backend and get a Box<dyn Simulator>",
    );
    // The check can fail: the backend types do exist in physics.
    let physics = library_sources(&repo().join("physics/src"));
    for t in types {
        assert!(
            physics.iter().any(|(_, c)| c.contains(t)),
            "{t} not in physics"
        );
    }
}

#[test]
fn rl_never_reads_xml() {
    let calls = ["mjcf::parse", "mjcf::load", "parse_file(", "parse_str("];
    assert_absent(
        &library_sources(&repo().join("rl/src")),
        &calls,
        "rl sees robots only through tasks::Task / EnvSpec",
    );
}

#[test]
fn only_the_run_directory_knows_its_file_names() {
    let names = [
        "\"config.json\"",
        "\"individuals.jsonl\"",
        "\"generations.csv\"",
        "\"state.json\"",
        "\"config_history.jsonl\"",
        "\"llm_calls.jsonl\"",
    ];
    let rundir = repo().join("evolution/src/rundir.rs");
    let others: Vec<_> = sources_outside(&["morphogen"])
        .into_iter()
        .filter(|(p, _)| *p != rundir)
        .collect();
    assert_absent(
        &others,
        &names,
        "only evolution::RunDir knows on-disk run formats",
    );
    let own = read(&rundir);
    for n in names {
        assert!(own.contains(n), "rundir.rs no longer names {n}");
    }
}
