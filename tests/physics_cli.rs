//! `morphogen crosscheck` and `morphogen bench physics` as a user runs them: exit codes, the
//! JSON shapes the docs promise, and a tampered reference that must fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn morphogen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .args(args)
        .output()
        .expect("the morphogen binary runs")
}

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/reference")
        .join(name)
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|err| {
        panic!(
            "stdout is not JSON ({err}):\n{}\nstderr:\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn crosscheck_passes_the_contact_free_chain_on_both_backends() {
    let file = reference("a_chain3_swing.json");
    for backend in ["articulated", "rapier"] {
        let out = morphogen(&[
            "crosscheck",
            file.to_str().unwrap(),
            "--backend",
            backend,
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{backend}: exit {:?}\n{}",
            out.status.code(),
            String::from_utf8_lossy(&out.stderr)
        );
        let report = json(&out);
        assert_eq!(report["scenario"], "a_chain3_swing");
        assert_eq!(report["backend"], backend);
        let max_err = report["metrics"]["max_dqpos_all"]
            .as_f64()
            .expect("max_dqpos_all is a number");
        // The targets: 1e-2 rad over 4 s for rapier, 1e-5 for the articulated backend.
        let limit = if backend == "rapier" { 1e-2 } else { 1e-5 };
        assert!(
            max_err <= limit,
            "{backend}: max |dqpos| {max_err} > {limit}"
        );
        let checks = report["checks"].as_array().expect("checks is an array");
        assert!(!checks.is_empty(), "{backend}: no checks reported");
    }
}

#[test]
fn crosscheck_fails_with_exit_1_when_the_reference_disagrees() {
    // Shift every stored joint angle after the first second by 0.05 rad: our simulation is
    // unchanged, so the whole-run tolerance must be exceeded.
    let text = std::fs::read_to_string(reference("a_chain3_swing.json")).expect("reference");
    let mut doc: serde_json::Value = serde_json::from_str(&text).expect("reference is JSON");
    let rows = doc["qpos"].as_array_mut().expect("qpos rows");
    for row in rows.iter_mut().skip(600) {
        for q in row.as_array_mut().expect("qpos row") {
            *q = serde_json::json!(q.as_f64().expect("number") + 0.05);
        }
    }
    let dir = std::env::temp_dir().join(format!("morphogen-crosscheck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let tampered = dir.join("tampered.json");
    std::fs::write(&tampered, serde_json::to_string(&doc).expect("serialize")).expect("write");

    let out = morphogen(&["crosscheck", tampered.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn crosscheck_reports_a_missing_file_as_an_error() {
    let out = morphogen(&["crosscheck", "no/such/reference.json"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no/such/reference.json"),
        "the error names the file: {stderr}"
    );
}

#[test]
fn bench_physics_prints_the_documented_json() {
    let hopper = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots/hopper.xml");
    for backend in ["articulated", "rapier"] {
        let out = morphogen(&[
            "bench",
            "physics",
            "--backend",
            backend,
            "--xml",
            hopper.to_str().unwrap(),
            "--seconds",
            "0.05",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{backend}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report = json(&out);
        assert_eq!(report["backend"], backend);
        let robots = report["robots"].as_array().expect("robots");
        assert_eq!(robots.len(), 1);
        let robot = &robots[0];
        for key in [
            "name",
            "bodies",
            "dofs",
            "physics_steps_per_s",
            "env_steps_per_s",
        ] {
            assert!(
                !robot[key].is_null(),
                "{backend}: missing `{key}` in {robot}"
            );
        }
        let phys = robot["physics_steps_per_s"].as_f64().expect("number");
        let env = robot["env_steps_per_s"].as_f64().expect("number");
        assert!(phys > 0.0 && env > 0.0, "{backend}: rates {phys} {env}");
        // env steps are frame-skip (4) physics steps
        assert!((phys / env - 4.0).abs() < 1e-9, "{backend}: {phys} / {env}");
    }
}

#[test]
fn output_into_a_closed_pipe_is_not_a_panic() {
    use std::io::Read;
    use std::process::Stdio;
    // `diversity --json` over 80 robot files prints about 0.7 MB with one `println!`, far more
    // than a pipe buffer holds, so the tool is still writing when we close our end.
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots");
    let files: Vec<PathBuf> = ["hopper", "ant", "swimmer", "gap"]
        .iter()
        .map(|name| robots.join(format!("{name}.xml")))
        .cycle()
        .take(80)
        .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .arg("diversity")
        .args(&files)
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut stdout = child.stdout.take().expect("stdout");
    let mut first = [0u8; 1];
    stdout.read_exact(&mut first).expect("some output");
    assert_eq!(&first, b"{", "JSON output");
    drop(stdout);
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("panicked"),
        "panic on a closed pipe: {stderr}"
    );
    assert!(
        stderr.is_empty(),
        "nothing is reported for a closed pipe: {stderr}"
    );
}
