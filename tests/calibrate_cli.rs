//! `morphogen calibrate` end to end at tiny budgets: the design set (seed designs + variants),
//! the JSON summary and the files it writes, a second calibration that reuses the first one's
//! FC cache instead of retraining, and a clear error for too few FC seeds.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("calibrate", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Small PPO batches and short proxy episodes so the whole calibration takes seconds.
fn tiny_config(dir: &Path) -> PathBuf {
    let path = dir.join("config.json");
    std::fs::write(
        &path,
        r#"{"fitness": {"horizon": 200,
             "ppo": {"num_envs": 2, "num_steps": 128, "update_epochs": 1, "num_minibatches": 2}},
            "validation": {"stability_steps": 20}}"#,
    )
    .unwrap();
    path
}

fn calibrate(out: &Path, config: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "calibrate",
            "hopper",
            "--config",
            s(config),
            "--out",
            s(out),
        ])
        .args(["--proxy", "scratch", "--episodes", "1", "--variants", "1"])
        .args(["--fc-steps", "512", "--workers", "1", "--json"])
        .args(extra)
        .output()
        .expect("run morphogen")
}

fn ok(out: &Output) -> serde_json::Value {
    serde_json::from_str(&testkit::succeeded(out)).expect("--json prints JSON")
}

/// Every FC run's summary in a cache, with its modification time.
fn fc_runs(cache: &Path) -> Vec<(PathBuf, SystemTime)> {
    let mut runs = Vec::new();
    for design in std::fs::read_dir(cache).unwrap() {
        for run in std::fs::read_dir(design.unwrap().path()).unwrap() {
            let summary = run.unwrap().path().join("summary.json");
            let modified = std::fs::metadata(&summary).unwrap().modified().unwrap();
            runs.push((summary, modified));
        }
    }
    runs.sort();
    runs
}

#[test]
fn calibrate_scores_the_design_set_and_reuses_its_fc_cache() {
    let dir = scratch("cache");
    let config = tiny_config(&dir);
    let first = dir.join("first");
    let j = ok(&calibrate(&first, &config, &["--finetune-steps", "256"]));
    let seeds =
        testkit::count_xml(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper"));
    assert_eq!(j["task"], "hopper");
    assert_eq!(j["designs"].as_u64().unwrap() as usize, seeds + 1);
    for key in ["spearman", "kendall", "ceiling"] {
        let v = &j[key]["value"];
        assert!(
            v.is_null() || (-1.0..=1.0).contains(&v.as_f64().unwrap()),
            "{key}: {v}"
        );
    }
    assert!(j["proxy_seconds_per_candidate"].as_f64().unwrap() > 0.0);
    let written = std::fs::read_dir(first.join("designs")).unwrap().count();
    assert_eq!(
        written,
        seeds + 1,
        "the design set is written to OUT/designs"
    );
    let md = std::fs::read_to_string(first.join("results.md")).unwrap();
    assert!(md.contains("Spearman"), "{md}");
    let png = std::fs::read(first.join("scatter.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(first.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(cal["fitness"]["finetune_steps"], 256);
    let runs = fc_runs(&first.join("fc"));
    assert_eq!(runs.len(), 2 * (seeds + 1), "two FC seeds per design");

    // another proxy setting against the same cache: no FC run is retrained
    let second = dir.join("second");
    let cache = first.join("fc");
    let j2 = ok(&calibrate(
        &second,
        &config,
        &["--finetune-steps", "512", "--fc-cache", s(&cache)],
    ));
    assert_eq!(j2["designs"], j["designs"]);
    assert_eq!(fc_runs(&cache), runs, "FC runs were reused, not retrained");
    assert!(!second.join("fc").exists());
    let cal2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(second.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(cal2["fitness"]["finetune_steps"], 512);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn too_few_fc_seeds_is_a_clear_error() {
    let dir = scratch("seeds");
    let config = tiny_config(&dir);
    let out = calibrate(&dir.join("out"), &config, &["--fc-seeds", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fc_seeds must be at least 2"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
