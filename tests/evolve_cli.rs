//! `morphogen evolve` argument and input errors: each is a clear message and exit status 2,
//! never a panic or a hang.

use std::process::Command;

fn evolve(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .arg("evolve")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn missing_task_is_explained() {
    let (code, err) = evolve(&["-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("give a TASK"), "{err}");
}

#[test]
fn unknown_task_is_explained() {
    let dir = std::env::temp_dir().join(format!("morphogen-cli-unknown-{}", std::process::id()));
    let (code, err) = evolve(&["walker", "--out", dir.to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown task `walker`"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_config_values_are_named() {
    let dir = std::env::temp_dir().join(format!("morphogen-cli-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.json");
    std::fs::write(&cfg, r#"{"task": "hopper", "islands": 0, "islandz": 1}"#).unwrap();
    let (code, err) = evolve(&["--config", cfg.to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("islandz"), "{err}");
    std::fs::write(&cfg, r#"{"task": "hopper", "islands": 0}"#).unwrap();
    let (code, err) = evolve(&["--config", cfg.to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("islands must be at least 1"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn resume_of_a_missing_run_is_explained() {
    let (code, err) = evolve(&["--resume", "/nonexistent/run", "-q"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("/nonexistent/run") && err.contains("config.json"),
        "{err}"
    );
}

#[test]
fn seeds_dir_without_designs_is_explained() {
    let dir = std::env::temp_dir().join(format!("morphogen-cli-seeds-{}", std::process::id()));
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, err) = evolve(&[
        "hopper",
        "--seeds-dir",
        empty.to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no *.xml seed designs"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
