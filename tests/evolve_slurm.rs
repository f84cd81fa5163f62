//! `morphogen evolve --executor slurm` on a real Slurm cluster (the single-node cluster of
//! `tests/slurm/setup.sh`; `.ci/run` starts it): every candidate is one `srun`, a job of its
//! own, or a step of the engine's allocation when the engine runs under `sbatch`.
//! * the same seed gives the same `individuals.jsonl` as local workers, both ways;
//! * SIGKILL of the engine mid-generation, then `--resume`: stale jobs of the run are cancelled
//!   first, the run finishes like the uninterrupted one, and `squeue` shows none of its jobs;
//! * a job cancelled from outside (`scancel`) is retried and both attempts are logged;
//! * SIGTERM to the engine cancels the run's jobs.
//!
//! Without Slurm (`MORPHOGEN_SLURM` unset or `sinfo` failing) each test prints a SKIPPED line
//! and passes, except under CI, where it fails. The tests share one 2-CPU node and run one at
//! a time.

mod common;
mod slurm;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use common::candidates;
use evolution::evaluate::slurm::{JobRecord, run_id};
use slurm::slurm;

/// Two islands of two, two generations, tiny PPO budgets: about fifteen short jobs.
const CONFIG: &str = r#"{
  "task": "hopper", "seed": 11, "islands": 2, "island_size": 2, "generations": 2, "offspring": 2,
  "migration": {"interval": 2, "rate": 0.5},
  "fitness": {"proxy": "reuse", "pretrain_steps": 512, "finetune_steps": 256, "episodes": 1, "horizon": 100,
              "ppo": {"num_envs": 2, "num_steps": 128, "update_epochs": 2, "num_minibatches": 2}},
  "validation": {"stability_steps": 20},
  "evaluation": {"workers": 2, "timeout_seconds": 300}
}"#;

/// One test at a time: they share the cluster's two CPUs.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_morphogen")
}

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("slurm", name)
}

fn seeds() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper")
}

/// `evolve` on `config` into `out` with extra flags.
fn evolve(out: &Path, config: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(bin());
    c.args(["evolve", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .arg("--seeds-dir")
        .arg(seeds())
        .arg("-q")
        .args(extra);
    c
}

fn ok(out: std::process::Output) -> String {
    testkit::succeeded(&out)
}

fn same_candidates(a: &Path, b: &Path) {
    let (x, y) = (candidates(a), candidates(b));
    assert_eq!(x.len(), y.len(), "candidate counts differ");
    for (p, q) in x.iter().zip(&y) {
        assert_eq!(p, q, "candidate {} differs", p["id"]);
    }
    assert!(
        x.iter().filter(|v| !v["fitness"].is_null()).count() >= 5,
        "too few accepted candidates to compare"
    );
}

/// The local reference run (made once, by the first test that needs it).
fn local_reference() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = scratch("local");
        let config = root.join("config.json");
        std::fs::write(&config, CONFIG).unwrap();
        let out = root.join("run");
        ok(evolve(&out, &config, &["--executor", "local"])
            .output()
            .unwrap());
        out
    })
    .clone()
}

/// The job log of a run.
fn job_log(dir: &Path) -> Vec<JobRecord> {
    std::fs::read_to_string(dir.join("jobs.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `(id, name, state)` of the run's jobs and steps that Slurm lists as pending or running.
fn live_jobs(dir: &Path) -> Vec<(String, String, String)> {
    let prefix = format!("morphogen-{}-", run_id(dir));
    let mut found = Vec::new();
    for steps in [false, true] {
        let mut c = Command::new("squeue");
        c.args(["-h", "-o", "%i|%j|%T"]);
        if steps {
            c.args(["-s", "-o", "%i|%j|%T"]);
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "squeue failed");
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let f: Vec<&str> = line.trim().split('|').collect();
            if f.len() >= 2 && f[1].starts_with(&prefix) {
                let state = f.get(2).copied().unwrap_or("RUNNING");
                found.push((f[0].to_string(), f[1].to_string(), state.to_string()));
            }
        }
    }
    found
}

/// Waits until the run has no job left in Slurm's queue (10 s at most: cancelled jobs take
/// KillWait to go).
fn no_jobs_left(dir: &Path) {
    let t0 = Instant::now();
    while !live_jobs(dir).is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "jobs of the run still queued: {:?}",
            live_jobs(dir)
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Waits for a running evaluation job of the run (not π0's) and returns `(id, name)`.
fn running_evaluation(child: &mut Child, dir: &Path) -> (String, String) {
    let t0 = Instant::now();
    loop {
        if let Some((id, name, _)) = live_jobs(dir)
            .into_iter()
            .find(|(_, n, s)| s == "RUNNING" && !n.ends_with("-pi0"))
        {
            return (id, name);
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before an evaluation job ran"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no evaluation job started"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn checkpointed_generation(dir: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("state.json")).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?["generation"].as_u64()
}

fn setup(name: &str) -> (PathBuf, PathBuf) {
    let root = scratch(name);
    let config = root.join("config.json");
    std::fs::write(&config, CONFIG).unwrap();
    (root.join("run"), config)
}

#[test]
fn slurm_runs_equal_the_local_run_as_jobs_and_as_steps() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let reference = local_reference();

    // the engine on the "login node": one job per candidate
    let (jobs, config) = setup("jobs");
    ok(evolve(&jobs, &config, &["--executor", "slurm"])
        .output()
        .unwrap());
    same_candidates(&reference, &jobs);
    let log = job_log(&jobs);
    let prefix = format!("morphogen-{}-", run_id(&jobs));
    assert!(
        log.iter()
            .all(|r| r.name.starts_with(&prefix) && r.state == "COMPLETED"),
        "{log:?}"
    );
    assert!(
        log.iter().any(|r| r.name == format!("{prefix}pi0")),
        "π0 ran elsewhere: {log:?}"
    );
    let job_ids: std::collections::BTreeSet<&str> = log
        .iter()
        .filter_map(|r| r.id.as_deref()?.split('.').next())
        .collect();
    assert_eq!(job_ids.len(), log.len(), "one job per candidate: {log:?}");
    no_jobs_left(&jobs);

    // the engine under sbatch: every candidate a step of its allocation
    let (steps, config) = setup("steps");
    let script = format!(
        "{} evolve --config {} --out {} --seeds-dir {} -q --executor slurm",
        bin(),
        config.display(),
        steps.display(),
        seeds().display()
    );
    let out = Command::new("sbatch")
        .args([
            "--wait",
            "--parsable",
            "--cpus-per-task=2",
            "--job-name=morphogen-test-engine",
        ])
        .arg(format!(
            "--output={}",
            steps.with_extension("log").display()
        ))
        .arg(format!("--wrap={script}"))
        .output()
        .unwrap();
    let engine_job = ok(out).trim().to_string();
    same_candidates(&reference, &steps);
    let log = job_log(&steps);
    assert!(!log.is_empty());
    for r in &log {
        let id = r.id.as_deref().unwrap_or("");
        assert!(
            id.starts_with(&format!("{engine_job}.")),
            "{} ran outside the engine's allocation {engine_job}: {r:?}",
            r.name
        );
    }
    no_jobs_left(&steps);
}

#[test]
fn sigkill_then_resume_cancels_stale_jobs_and_finishes_like_the_uninterrupted_run() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let reference = local_reference();
    let (dir, config) = setup("resume");
    let mut engine = evolve(&dir, &config, &["--executor", "slurm"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // mid-generation: the seed generation checkpointed, an evaluation job running
    let t0 = Instant::now();
    while checkpointed_generation(&dir).is_none() {
        assert!(t0.elapsed() < Duration::from_secs(300), "no checkpoint");
        assert!(engine.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(50));
    }
    running_evaluation(&mut engine, &dir);
    engine.kill().unwrap();
    engine.wait().unwrap();
    assert!(
        checkpointed_generation(&dir).unwrap() < 2,
        "the run finished before the kill"
    );
    // a job of the run that outlived its engine (as when srun itself was killed)
    let stale = format!("morphogen-{}-999", run_id(&dir));
    ok(Command::new("sbatch")
        .args(["--parsable", "--output=/dev/null"])
        .arg(format!("--job-name={stale}"))
        .arg("--wrap=sleep 600")
        .output()
        .unwrap());
    assert!(live_jobs(&dir).iter().any(|(_, n, _)| *n == stale));

    ok(Command::new(bin())
        .args(["evolve", "--resume"])
        .arg(&dir)
        .arg("-q")
        .output()
        .unwrap());
    assert_eq!(checkpointed_generation(&dir), Some(2));
    same_candidates(&reference, &dir);
    no_jobs_left(&dir);
    let log = job_log(&dir);
    let cancelled = log
        .iter()
        .find(|r| r.name == stale)
        .unwrap_or_else(|| panic!("the stale job was not cancelled: {log:?}"));
    assert_eq!(cancelled.state, "CANCELLED");
    assert!(cancelled.detail.contains("earlier engine"), "{cancelled:?}");
}

#[test]
fn a_job_cancelled_from_outside_is_retried_and_logged() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let (dir, config) = setup("scancel");
    let mut engine = evolve(
        &dir,
        &config,
        &["--executor", "slurm", "--generations", "1"],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let (id, name) = running_evaluation(&mut engine, &dir);
    let status = Command::new("scancel").arg(&id).status().unwrap();
    assert!(status.success());
    let out = engine.wait_with_output().unwrap();
    ok(out);
    let log: Vec<JobRecord> = job_log(&dir)
        .into_iter()
        .filter(|r| r.name == name)
        .collect();
    assert_eq!(log.len(), 2, "{log:?}");
    assert_eq!(
        (log[0].attempt, log[0].state.as_str(), log[0].retried),
        (1, "CANCELLED", true),
        "{log:?}"
    );
    assert_eq!(
        (log[1].attempt, log[1].state.as_str(), log[1].retried),
        (2, "COMPLETED", false),
        "{log:?}"
    );
    // the candidate itself was scored by the retry
    let candidate: u64 = name.rsplit('-').next().unwrap().parse().unwrap();
    let c = candidates(&dir)
        .into_iter()
        .find(|c| c["id"] == candidate)
        .unwrap();
    assert!(c["fitness"].is_number(), "{c}");
    no_jobs_left(&dir);
}

#[test]
fn sigterm_cancels_the_runs_jobs() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let (dir, config) = setup("sigterm");
    let mut engine = evolve(&dir, &config, &["--executor", "slurm"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    running_evaluation(&mut engine, &dir);
    let pid = engine.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let status = engine.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status}");
    no_jobs_left(&dir);
    let log = job_log(&dir);
    assert!(
        log.iter()
            .any(|r| r.attempt == 0 && r.state == "CANCELLED" && r.detail.contains("interrupted")),
        "{log:?}"
    );
}

/// `morphogen final` on the local reference run into `out` with extra flags; the report.
fn final_eval(out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut c = Command::new(bin());
    c.arg("final")
        .arg(local_reference())
        .arg("--out")
        .arg(out)
        .args([
            "--top",
            "1",
            "--seeds",
            "2",
            "--steps",
            "512",
            "--eval-episodes",
            "1",
            "--no-seeds",
            "-q",
        ])
        .args(extra);
    ok(c.output().unwrap());
    serde_json::from_str(&std::fs::read_to_string(out.join("final.json")).unwrap()).unwrap()
}

/// The per-seed results of a final report, without timings.
fn seed_results(report: &serde_json::Value) -> Vec<(u64, f64, f64)> {
    report["designs"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|d| d["runs"].as_array().unwrap().iter())
        .map(|r| {
            (
                r["seed"].as_u64().unwrap(),
                r["return_mean"].as_f64().unwrap(),
                r["distance_mean"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// The final evaluation in this process's threads (made once).
fn final_in_threads() -> Vec<(u64, f64, f64)> {
    static RESULTS: OnceLock<Vec<(u64, f64, f64)>> = OnceLock::new();
    RESULTS
        .get_or_init(|| {
            let report = final_eval(&scratch("final-threads").join("out"), &[]);
            let runs = seed_results(&report);
            assert_eq!(runs.len(), 2, "{report}");
            runs
        })
        .clone()
}

#[test]
fn final_in_local_worker_processes_equals_final_in_threads() {
    let _one = serial();
    let threads = final_in_threads();
    let out = scratch("final-local").join("out");
    let report = final_eval(&out, &["--executor", "local"]);
    assert_eq!(seed_results(&report), threads);
    assert!(
        !out.join("jobs.jsonl").exists(),
        "local jobs are not Slurm jobs"
    );
}

#[test]
fn final_on_slurm_equals_final_in_threads_and_logs_its_jobs() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let threads = final_in_threads();
    let out = scratch("final-slurm").join("out");
    let report = final_eval(&out, &["--executor", "slurm"]);
    assert_eq!(seed_results(&report), threads);
    let log = job_log(&out);
    let prefix = format!("morphogen-{}-final-top1-", run_id(&out));
    let mut names: Vec<&str> = log.iter().map(|r| r.name.as_str()).collect();
    names.sort();
    assert_eq!(names.len(), 2, "{log:?}");
    for (name, seed) in names.iter().zip(["seed0", "seed1"]) {
        assert!(
            name.starts_with(&prefix) && name.ends_with(seed),
            "{name}: {log:?}"
        );
    }
    assert!(log.iter().all(|r| r.state == "COMPLETED"), "{log:?}");
    no_jobs_left(&out);
}
