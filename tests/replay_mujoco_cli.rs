//! `morphogen replay-mujoco` end to end in real MuJoCo (through `MORPHOGEN_PYTHON`): a hopper
//! MLP policy trained here for 4096 steps runs 5 episodes in our simulator and in MuJoCo. The
//! short episodes (the policy falls within ~1.3 s) stay inside the window where the two
//! simulators agree pointwise, so the returns must agree closely, MuJoCo's must be ≥ 90 % of
//! ours (the issue's goal), and the reward our task code computes from MuJoCo's states must
//! equal the one MuJoCo's driver sums from MuJoCo's own kinematics. Without
//! `MORPHOGEN_PYTHON` the test prints `SKIPPED` and passes; under `CI=1` it fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The interpreter with `mujoco==4.0.1`, or `None` after the SKIPPED line (a failure under CI).
fn python() -> Option<PathBuf> {
    testkit::python_with_mujoco()
}

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("replay", name)
}

fn morphogen(args: &[&str], python: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_morphogen"));
    cmd.args(args);
    match python {
        Some(p) => cmd.env("MORPHOGEN_PYTHON", p),
        None => cmd.env_remove("MORPHOGEN_PYTHON"),
    };
    cmd.output().expect("run morphogen")
}

fn ok(out: &Output) -> String {
    testkit::succeeded(out)
}

fn train_tiny_hopper(dir: &Path) -> PathBuf {
    let cfg = dir.join("ppo.json");
    std::fs::write(
        &cfg,
        r#"{"num_envs": 2, "num_steps": 256, "num_minibatches": 2, "update_epochs": 2, "hidden_size": 32}"#,
    )
    .unwrap();
    let out = dir.join("policy");
    let (cfg, out_s) = (cfg.display().to_string(), out.display().to_string());
    ok(&morphogen(
        &[
            "train",
            "hopper",
            "--policy",
            "mlp",
            "--steps",
            "4096",
            "--seed",
            "3",
            "--quiet",
            "--config",
            &cfg,
            "--out",
            &out_s,
            "--eval-every",
            "0",
        ],
        None,
    ));
    out
}

#[test]
fn a_trained_hopper_runs_in_mujoco_as_in_our_simulator() {
    let Some(py) = python() else { return };
    let dir = scratch("hopper");
    let policy = train_tiny_hopper(&dir);
    let policy = policy.display().to_string();
    let text = ok(&morphogen(
        &[
            "replay-mujoco",
            "--policy",
            &policy,
            "--episodes",
            "5",
            "--json",
        ],
        Some(&py),
    ));
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON output");
    assert_eq!(v["episodes"], 5);
    let num = |side: &str, key: &str| v[side][key].as_f64().expect("number");
    let (ours, theirs) = (num("ours", "return_mean"), num("mujoco", "return_mean"));
    let (d_ours, d_theirs) = (num("ours", "distance_mean"), num("mujoco", "distance_mean"));
    eprintln!("return ours {ours} MuJoCo {theirs}; distance ours {d_ours} MuJoCo {d_theirs}");
    assert!(ours > 0.0 && d_ours > 0.0, "the policy did something: {v}");
    assert!(
        theirs >= 0.9 * ours,
        "MuJoCo return {theirs} < 90 % of ours {ours}"
    );
    // inside the pointwise window the two simulators agree (measured: to 1e-13 relative)
    assert!(
        (theirs - ours).abs() <= 1e-6 * ours,
        "returns {ours} vs {theirs}"
    );
    assert!(
        (d_theirs - d_ours).abs() <= 1e-6,
        "distances {d_ours} vs {d_theirs}"
    );
    let mismatch = v["reward_mismatch"].as_f64().unwrap();
    assert!(
        mismatch <= 1e-9,
        "reward from MuJoCo's states differs by {mismatch}"
    );

    let table = ok(&morphogen(
        &["replay-mujoco", "--policy", &policy, "--episodes", "2"],
        Some(&py),
    ));
    assert!(
        table.contains("MuJoCo") && table.contains("articulated"),
        "{table}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_mujoco_it_says_what_is_missing() {
    let dir = scratch("nopython");
    let policy = train_tiny_hopper(&dir);
    let out = morphogen(
        &["replay-mujoco", "--policy", &policy.display().to_string()],
        None,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("MORPHOGEN_PYTHON"), "{err}");
    let bad = morphogen(
        &["replay-mujoco", "--policy", &policy.display().to_string()],
        Some(Path::new("/nonexistent/python")),
    );
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("cannot start"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `evolve --verify-mujoco` ends a (tiny) run with the check on its best design, writes
/// `mujoco_check.json` and prints both numbers; without MuJoCo it refuses before the run.
#[test]
fn evolve_verifies_its_best_design_in_mujoco() {
    let dir = scratch("evolve");
    let seeds = dir.join("seeds");
    std::fs::create_dir_all(&seeds).unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(
        repo.join("assets/seeds/hopper/gym_hopper.xml"),
        seeds.join("gym_hopper.xml"),
    )
    .unwrap();
    let run = dir.join("run");
    let (seeds_s, run_s) = (seeds.display().to_string(), run.display().to_string());
    let args = [
        "evolve",
        "hopper",
        "--generations",
        "1",
        "--islands",
        "1",
        "--offspring",
        "1",
        "--island-size",
        "2",
        "--proxy",
        "reuse",
        "--pretrain-steps",
        "256",
        "--finetune-steps",
        "128",
        "--workers",
        "1",
        "--in-process",
        "--seeds-dir",
        &seeds_s,
        "--out",
        &run_s,
        "-q",
        "--verify-mujoco",
        "--verify-episodes",
        "3",
    ];
    let refused = morphogen(&args, None);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("MORPHOGEN_PYTHON"));
    assert!(!run.exists(), "the run must not start without MuJoCo");
    let Some(py) = python() else { return };
    let text = ok(&morphogen(&args, Some(&py)));
    assert!(
        text.contains("best design in MuJoCo (3 episodes)"),
        "{text}"
    );
    let check: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("mujoco_check.json")).expect("mujoco_check.json"),
    )
    .unwrap();
    let r = &check["replay"];
    assert_eq!(r["episodes"], 3);
    let (ours, theirs) = (
        r["ours"]["return_mean"].as_f64().unwrap(),
        r["mujoco"]["return_mean"].as_f64().unwrap(),
    );
    assert!(theirs >= 0.9 * ours, "MuJoCo {theirs} vs ours {ours}");
    let _ = std::fs::remove_dir_all(&dir);
}
