//! What the binary's LLM tests share: whether they run under CI (where a missing outside
//! program is a failure, not a `SKIPPED`), and the random-weights model they serve.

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
