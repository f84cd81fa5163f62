//! What the binary's tests share: whether they run under CI (where a missing outside program
//! is a failure, not a `SKIPPED`), the random-weights model the LLM tests serve, and a run
//! directory's candidates compared across runs.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use llm::local_server::make_random_gguf;

pub use testkit::in_ci;

/// The random-weights GGUF: `MORPHOGEN_RANDOM_GGUF`, else (not under CI) one written into
/// `dir` with `python`.
pub fn random_gguf(python: &Path, dir: &Path) -> PathBuf {
    match std::env::var_os("MORPHOGEN_RANDOM_GGUF").filter(|v| !v.is_empty()) {
        Some(p) => PathBuf::from(p),
        None => {
            assert!(
                !in_ci(),
                "MORPHOGEN_RANDOM_GGUF is unset under CI: eval \"$(bash tests/llm/setup.sh)\""
            );
            let p = dir.join("random-tiny.gguf");
            make_random_gguf(python, &p, 0).unwrap();
            p
        }
    }
}

/// Every candidate of the run in `dir` without its wall-clock timings, in file order.
pub fn candidates(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("individuals.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["timings"] = serde_json::Value::Null;
            v["seconds"] = serde_json::Value::Null;
            v
        })
        .collect()
}
