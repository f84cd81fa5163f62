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

#[test]
fn ablation_and_crossover_values_out_of_range_are_named() {
    let (code, err) = evolve(&["hopper", "--seed-perturbation", "1.5", "-q"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("seed_perturbation 1.5 is not in [0, 1)"),
        "{err}"
    );
    let (code, err) = evolve(&["hopper", "--crossover-parents", "1", "-q"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("crossover_parents 1 must be at least 2"),
        "{err}"
    );
}

/// `--no-seeds --seed-perturbation 0.1 --no-critic`: one perturbed copy of the starting robot
/// per island, no critique anywhere, and all three in `config.json`.
#[test]
fn the_paper_ablations_are_recorded_and_take_effect() {
    let dir = std::env::temp_dir().join(format!("morphogen-cli-ablation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.json");
    std::fs::write(
        &cfg,
        r#"{"fitness": {"horizon": 100, "episodes": 1}, "validation": {"stability_steps": 20}}"#,
    )
    .unwrap();
    let run = dir.join("run");
    let (code, err) = evolve(&[
        "hopper",
        "--no-seeds",
        "--seed-perturbation",
        "0.1",
        "--no-critic",
        "--generations",
        "1",
        "--islands",
        "2",
        "--offspring",
        "2",
        "--pretrain-steps",
        "256",
        "--finetune-steps",
        "128",
        "--in-process",
        "-q",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["seed_designs"], false);
    assert_eq!(config["seed_perturbation"], 0.1);
    assert_eq!(config["critic"], false);
    let individuals: Vec<serde_json::Value> =
        std::fs::read_to_string(run.join("individuals.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
    let seeds: Vec<&serde_json::Value> = individuals
        .iter()
        .filter(|i| i["generation"] == 0)
        .collect();
    assert_eq!(seeds.len(), 2, "one slot per island");
    let robot = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots/hopper.xml"),
    )
    .unwrap();
    for s in &seeds {
        assert_eq!(
            s["change"],
            "seed design hopper.xml (starting robot) (perturbed ±10%)"
        );
        assert_ne!(s["xml"], robot.as_str());
        assert_eq!(
            s["xml_hash"], seeds[0]["xml_hash"],
            "one design, on both islands"
        );
    }
    assert!(individuals.len() > seeds.len(), "no children");
    for i in &individuals {
        assert!(i["critique"].is_null() && i["guidance"].is_null(), "{i}");
    }
    let _ = std::fs::remove_dir_all(dir);
}
