//! What the cluster tests share: whether a Slurm cluster answers (the one-node cluster
//! `tests/slurm/setup.sh` starts), with the standard SKIPPED line outside CI and a failure
//! under CI.

use std::process::{Command, Stdio};

/// Whether a Slurm cluster answers (`MORPHOGEN_SLURM` set and `sinfo` succeeding). When not,
/// prints `SKIPPED: …` and returns false, or panics under `CI`.
pub fn slurm() -> bool {
    let up = std::env::var_os("MORPHOGEN_SLURM").is_some()
        && Command::new("sinfo")
            .arg("-h")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
    if up {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "Slurm is required in CI: run `eval \"$(bash tests/slurm/setup.sh)\"` (it installs \
             slurm-wlm and munge, starts a one-node cluster and sets MORPHOGEN_SLURM=1)"
        );
    }
    eprintln!(
        "SKIPPED: no Slurm cluster (eval \"$(bash tests/slurm/setup.sh)\" starts one); this test fails in CI"
    );
    false
}
