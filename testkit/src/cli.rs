//! What the command-line tests share: a scratch directory per test, and the output of a
//! command that must succeed.

use std::path::{Path, PathBuf};
use std::process::Output;

/// A fresh, empty directory `<temp>/morphogen-<group>-<name>-<pid>` (what an earlier test of
/// the same name in this process left there is removed).
pub fn scratch_dir(group: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphogen-{group}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)
        .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// The standard output of a command that must have succeeded; otherwise the test fails with
/// its exit status, standard output and standard error.
pub fn succeeded(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// How many `*.xml` files `dir` holds (e.g. the seed designs a run starts from).
pub fn count_xml(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "xml"))
        })
        .count()
}
