//! `morphogen train` and `morphogen eval` end to end: the run directory's files, the JSON
//! output, fine-tuning a graph policy on another robot, and clear errors for an MLP on another
//! robot and for bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("train", name)
}

fn morphogen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .args(args)
        .output()
        .expect("run morphogen")
}

fn ok(out: &Output) -> String {
    testkit::succeeded(out)
}

/// A small PPO configuration so each run takes about a second.
fn tiny_config(dir: &Path) -> String {
    let path = dir.join("ppo.json");
    std::fs::write(
        &path,
        r#"{"num_envs": 2, "num_steps": 128, "num_minibatches": 2, "update_epochs": 2, "hidden_size": 32}"#,
    )
    .unwrap();
    path.display().to_string()
}

fn train(dir: &Path, extra: &[&str]) -> Output {
    let cfg = tiny_config(dir);
    let mut args = vec![
        "train",
        "hopper",
        "--steps",
        "1024",
        "--seed",
        "3",
        "--backend",
        "rapier",
        "--quiet",
        "--eval-every",
        "512",
        "--eval-episodes",
        "2",
        "--horizon",
        "200",
        "--config",
        &cfg,
    ];
    args.extend_from_slice(extra);
    morphogen(&args)
}

#[test]
fn train_writes_the_run_directory_and_eval_reads_it() {
    let dir = scratch("run");
    let out = dir.join("out");
    let text = ok(&train(&dir, &["--out", out.to_str().unwrap(), "--json"]));
    let summary: serde_json::Value = serde_json::from_str(&text).expect("--json prints JSON");
    assert_eq!(summary["steps"], 1024);
    assert_eq!(summary["policy"], "graph");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rate = written["env_steps_per_s"]
        .as_f64()
        .expect("env_steps_per_s in summary.json");
    assert!(rate > 0.0 && rate.is_finite(), "{rate}");
    for f in ["metrics.csv", "curve.png", "summary.json", "robot.xml"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for ckpt in ["latest", "best"] {
        assert!(out.join(ckpt).join("meta.json").is_file());
        assert!(out.join(ckpt).join("weights.bpk").is_file());
    }
    let png = std::fs::read(out.join("curve.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 4, "header + one row per iteration");
    assert!(lines[0].starts_with("steps,iteration,episode_return,episode_distance,episode_length"));
    assert!(
        lines[2].split(',').nth(15).is_some_and(|v| !v.is_empty()),
        "evaluation at 512 steps"
    );

    let text = ok(&morphogen(&[
        "eval",
        "--policy",
        out.to_str().unwrap(),
        "--backend",
        "rapier",
        "--episodes",
        "2",
        "--seeds",
        "1,2",
        "--horizon",
        "200",
        "--json",
    ]));
    let e: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    for key in [
        "return_mean",
        "return_std",
        "distance_mean",
        "distance_std",
        "length_mean",
    ] {
        assert!(
            e[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {}",
            e[key]
        );
    }
    assert_eq!(e["episodes"], 4);
    // Deterministic: the same command prints the same numbers.
    let again = ok(&morphogen(&[
        "eval",
        "--policy",
        out.to_str().unwrap(),
        "--backend",
        "rapier",
        "--episodes",
        "2",
        "--seeds",
        "1,2",
        "--horizon",
        "200",
        "--json",
    ]));
    assert_eq!(text, again);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn graph_policy_fine_tunes_on_another_robot_and_mlp_refuses() {
    let dir = scratch("transfer");
    let gym = repo("assets/seeds/hopper/gym_hopper.xml");
    let graph = dir.join("graph");
    let printed = ok(&train(&dir, &["--out", graph.to_str().unwrap()]));
    let last = printed.lines().last().unwrap_or_default();
    let rate: f64 = last
        .strip_prefix("env_steps_per_s ")
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("train ends with its throughput: {printed}"));
    assert!(rate > 0.0, "{last}");
    let tuned = dir.join("tuned");
    let text = ok(&train(
        &dir,
        &[
            "--out",
            tuned.to_str().unwrap(),
            "--init",
            graph.join("best").to_str().unwrap(),
            "--xml",
            gym.to_str().unwrap(),
            "--json",
        ],
    ));
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The best checkpoint of the base run was taken after 512 or 1024 steps.
    assert!(
        summary["policy_steps"].as_u64().unwrap() >= 1024 + 512,
        "{}",
        summary["policy_steps"]
    );
    // Zero-shot evaluation of the base graph policy on the 4-body hopper.
    ok(&morphogen(&[
        "eval",
        gym.to_str().unwrap(),
        "--policy",
        graph.to_str().unwrap(),
        "--backend",
        "rapier",
        "--episodes",
        "1",
        "--horizon",
        "100",
    ]));

    let mlp = dir.join("mlp");
    ok(&train(
        &dir,
        &["--out", mlp.to_str().unwrap(), "--policy", "mlp"],
    ));
    let out = morphogen(&[
        "eval",
        gym.to_str().unwrap(),
        "--policy",
        mlp.to_str().unwrap(),
        "--backend",
        "rapier",
        "--episodes",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("MLP") && err.contains("graph"), "{err}");
    let out = train(
        &dir,
        &[
            "--out",
            dir.join("x").to_str().unwrap(),
            "--init",
            mlp.join("best").to_str().unwrap(),
            "--xml",
            gym.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("MLP"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = scratch("bad");
    let out = morphogen(&["train", "walker", "--steps", "10", "--out", "x"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown task"));

    let missing = dir.join("nope.xml");
    let out = train(
        &dir,
        &[
            "--out",
            dir.join("o").to_str().unwrap(),
            "--xml",
            missing.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.xml"));

    let bad_cfg = dir.join("bad.json");
    std::fs::write(&bad_cfg, r#"{"num_env": 4}"#).unwrap();
    let out = morphogen(&[
        "train",
        "hopper",
        "--steps",
        "10",
        "--out",
        dir.join("o2").to_str().unwrap(),
        "--config",
        bad_cfg.to_str().unwrap(),
        "--backend",
        "rapier",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("num_env"),
        "typo'd field is named"
    );

    let out = morphogen(&["eval", "--policy", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a checkpoint"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two processes with the same seed write the same training curve (every column but fps).
#[test]
fn same_seed_same_curve_across_processes() {
    let dir = scratch("det");
    let curve = |name: &str| {
        let out = dir.join(name);
        ok(&train(&dir, &["--out", out.to_str().unwrap()]));
        std::fs::read_to_string(out.join("metrics.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let cols: Vec<&str> = l.split(',').collect();
                [&cols[..6], &cols[7..]].concat().join(",")
            })
            .collect::<Vec<_>>()
    };
    let a = curve("a");
    let b = curve("b");
    assert_eq!(a.len(), 5);
    assert_eq!(a, b);
    let _ = std::fs::remove_dir_all(&dir);
}
