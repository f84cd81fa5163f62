//! `morphogen evolve` end to end on the real pipeline (MJCF, articulated physics, PPO) with a
//! tiny budget: the same seed twice gives the same run (every candidate of `individuals.jsonl`
//! with the same design and fitness: the README's reproducibility statement, on one machine
//! and build); a run killed with SIGKILL in the middle of a generation and resumed with
//! `--resume` ends with exactly the candidates and final population of an uninterrupted run
//! with the same seed, and never re-adds the seed designs.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::candidates;

const CONFIG: &str = r#"{
  "task": "hopper", "seed": 5, "islands": 2, "island_size": 3, "generations": 4, "offspring": 2,
  "migration": {"interval": 2, "rate": 0.3},
  "fitness": {"proxy": "reuse", "pretrain_steps": 1024, "finetune_steps": 256, "episodes": 1, "horizon": 100,
              "ppo": {"num_envs": 2, "num_steps": 128, "update_epochs": 2, "num_minibatches": 2}},
  "validation": {"stability_steps": 20},
  "evaluation": {"workers": 2, "timeout_seconds": 300}
}"#;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_morphogen")
}

fn seeds() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper")
}

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("evolve-resume", name)
}

fn evolve(out: &Path, config: &Path, pi0: Option<&Path>) -> Command {
    let mut c = Command::new(bin());
    c.args(["evolve", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .arg("--seeds-dir")
        .arg(seeds())
        .arg("-q");
    if let Some(p) = pi0 {
        c.arg("--pi0").arg(p);
    }
    c
}

fn population(dir: &Path) -> Vec<(u64, String, f64)> {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("state.json")).unwrap()).unwrap();
    let mut out = Vec::new();
    for island in s["population"]["islands"].as_array().unwrap() {
        for m in island["members"].as_array().unwrap() {
            out.push((
                m["id"].as_u64().unwrap(),
                m["xml_hash"].as_str().unwrap().to_string(),
                m["fitness"].as_f64().unwrap(),
            ));
        }
    }
    out
}

fn checkpointed_generation(dir: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("state.json")).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?["generation"].as_u64()
}

#[test]
fn the_same_seed_gives_the_same_run_and_sigkill_then_resume_gives_it_too() {
    let root = scratch("evolve-resume");
    let config = root.join("config.json");
    std::fs::write(&config, CONFIG).unwrap();

    // the uninterrupted run (it also trains the π0 both other runs load)
    let full = root.join("full");
    let out = evolve(&full, &config, None).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("results in"), "{stdout}");
    let pi0 = root.join("pi0.ckpt");
    copy_dir(&full.join("policies/pi0.ckpt"), &pi0);

    // the same command again, π0 trained again: the same run, candidate for candidate
    let again = root.join("again");
    let out = evolve(&again, &config, None).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (first, second) = (candidates(&full), candidates(&again));
    let scored = first.iter().filter(|v| v["fitness"].is_f64()).count();
    assert!(scored >= 5, "only {scored} candidates have a fitness");
    assert_eq!(
        first.len(),
        second.len(),
        "same seed, different candidate counts"
    );
    for (x, y) in first.iter().zip(&second) {
        assert_eq!(
            (&x["xml_hash"], &x["stage1"], &x["stage2"], &x["fitness"]),
            (&y["xml_hash"], &y["stage1"], &y["stage2"], &y["fitness"]),
            "same seed, candidate {} differs",
            x["id"]
        );
        assert_eq!(x, y, "same seed, candidate {} differs", x["id"]);
    }

    // the same run with π0 loaded instead of trained must be the same run
    let reference = root.join("reference");
    let out = evolve(&reference, &config, Some(&pi0)).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // killed with SIGKILL in the middle of generation 2, then resumed
    let part = root.join("part");
    let mut child = evolve(&part, &config, Some(&pi0))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while checkpointed_generation(&part).is_none_or(|g| g < 1) {
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "run never reached generation 1"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "run ended before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // generation 1 is checkpointed: kill while generation 2 is being evaluated
    std::thread::sleep(Duration::from_millis(100));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let killed_at = checkpointed_generation(&part).unwrap();
    assert!(
        killed_at < 3,
        "the run finished before the kill; make the budget larger"
    );
    std::thread::sleep(Duration::from_millis(500)); // let orphaned workers finish
    let out = Command::new(bin())
        .args(["evolve", "--resume"])
        .arg(&part)
        .arg("-q")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let (a, b) = (candidates(&reference), candidates(&part));
    assert_eq!(a.len(), b.len(), "candidate counts differ");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y, "candidate {} differs after resume", x["id"]);
    }
    assert_eq!(population(&reference), population(&part));
    let seeds = b.iter().filter(|v| v["generation"] == 0).count();
    assert_eq!(seeds, 5, "resume re-added seed designs");
    // π0 trained or loaded: the same population either way
    assert_eq!(population(&full), population(&reference));
    let _ = std::fs::remove_dir_all(root);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}
