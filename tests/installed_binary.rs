//! An installed `morphogen` binary runs outside the source checkout: the binary is copied
//! into a temporary directory and run from there (no `assets/` around it), finds its built-in
//! seed designs, and `--seeds DIR` replaces them.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A tiny budget: one island, one generation, one child, short training.
const CONFIG: &str = r#"{
  "seed": 2, "islands": 1, "island_size": 2, "generations": 1, "offspring": 1,
  "fitness": {"pretrain_steps": 256, "finetune_steps": 128, "episodes": 1, "horizon": 50,
              "ppo": {"num_envs": 2, "num_steps": 64, "update_epochs": 1, "num_minibatches": 2}},
  "validation": {"stability_steps": 10},
  "evaluation": {"workers": 1, "timeout_seconds": 300}
}"#;

/// A fresh directory holding a copy of the binary and the configuration.
fn install(name: &str) -> (PathBuf, PathBuf) {
    let dir =
        std::env::temp_dir().join(format!("morphogen-installed-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("morphogen");
    std::fs::copy(env!("CARGO_BIN_EXE_morphogen"), &bin).unwrap();
    std::fs::write(dir.join("tiny.json"), CONFIG).unwrap();
    (dir, bin)
}

/// Runs `morphogen evolve hopper` in `dir` with extra arguments; the seed names of its
/// generation 0, from `individuals.jsonl`.
fn evolve(dir: &Path, bin: &Path, extra: &[&str]) -> Vec<String> {
    let out = Command::new(bin)
        .current_dir(dir)
        .args([
            "evolve",
            "hopper",
            "--config",
            "tiny.json",
            "--out",
            "run",
            "-q",
        ])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "evolve failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let log = std::fs::read_to_string(dir.join("run/individuals.jsonl")).unwrap();
    let mut names: Vec<String> = log
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["operator"] == "seed")
        .map(|v| v["change"].as_str().unwrap().to_string())
        .collect();
    names.sort();
    names.dedup();
    names
}

#[test]
fn a_copied_binary_finds_its_built_in_seeds_and_takes_a_seeds_directory() {
    let (dir, bin) = install("seeds");
    assert!(!dir.join("assets").exists());
    let names = evolve(&dir, &bin, &[]);
    let expected: Vec<String> =
        morphogen::assets::builtin_seeds(morphogen::tasks::TaskKind::Hopper)
            .iter()
            .map(|s| format!("seed design {}", s.name))
            .collect();
    assert_eq!(names, expected);
    assert!(expected.len() >= 5, "{expected:?}");

    // --seeds DIR replaces them (here: one design of the built-in set under a new name)
    std::fs::remove_dir_all(dir.join("run")).unwrap();
    let own = dir.join("my-seeds");
    std::fs::create_dir_all(&own).unwrap();
    let first = &morphogen::assets::builtin_seeds(morphogen::tasks::TaskKind::Hopper)[0];
    std::fs::write(own.join("mine.xml"), &first.xml).unwrap();
    let names = evolve(&dir, &bin, &["--seeds", "my-seeds"]);
    assert_eq!(names, vec!["seed design mine.xml".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}
