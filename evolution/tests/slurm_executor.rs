//! The Slurm executor on a real cluster (`tests/slurm/setup.sh` starts a one-node one) with
//! real worker processes (`sh`): an answer comes back through `srun` and its job is logged; a
//! failing job is retried once and then rejected with its Slurm state; a job cancelled from
//! outside is retried; a job past its time limit is rejected as TIMEOUT; a stale job of the run
//! is cancelled. Without Slurm each test prints SKIPPED (and fails under CI). The tests share
//! one 2-CPU node and run one at a time.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use evolution::evaluate::executor::Executor;
use evolution::evaluate::process::WorkerCommand;
use evolution::evaluate::slurm::{JobRecord, SlurmExecutor, split_options};
use evolution::evaluate::subprocess::SubprocessEvaluator;
use evolution::evaluate::worker::WorkerResponse;
use evolution::evaluate::{EvalRequest, EvalResult, Evaluator};

fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

/// Whether a Slurm cluster answers; a SKIPPED line (or, under CI, a failure) when not.
fn slurm() -> bool {
    testkit::slurm().is_some()
}

fn run_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "morphogen-slurm-exec-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn request(id: u64) -> EvalRequest {
    common::scripted_request(id)
}

fn answer(fitness: f64) -> String {
    serde_json::to_string(&WorkerResponse::Evaluate(Box::new(EvalResult {
        fitness: Some(fitness),
        stage1: Some(fitness),
        ..Default::default()
    })))
    .unwrap()
}

fn evaluator(
    dir: &Path,
    script: &str,
    timeout: Duration,
) -> (SubprocessEvaluator, Arc<SlurmExecutor>) {
    let slurm = Arc::new(SlurmExecutor::new(dir, split_options("--partition=debug")).unwrap());
    let e = SubprocessEvaluator {
        worker: WorkerCommand::new("sh", vec!["-c".into(), script.into()]),
        executor: slurm.clone(),
        timeout,
        pretrain_timeout: None,
    };
    (e, slurm)
}

fn log(dir: &Path) -> Vec<JobRecord> {
    std::fs::read_to_string(dir.join("jobs.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `(id, state)` of a job of this name that Slurm lists as pending or running.
fn queued(name: &str) -> Option<(String, String)> {
    let out = Command::new("squeue")
        .args(["-h", "-o", "%i|%j|%T"])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout).lines().find_map(|l| {
        let f: Vec<&str> = l.trim().split('|').collect();
        (f.len() == 3 && f[1] == name).then(|| (f[0].to_string(), f[2].to_string()))
    })
}

#[test]
fn an_answer_comes_back_through_srun_and_the_job_is_logged() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let dir = run_dir("answer");
    let script = format!("grep -q '\"job\":\"evaluate\"' && echo '{}'", answer(2.5));
    let (e, slurm) = evaluator(&dir, &script, Duration::from_secs(60));
    let r = e.evaluate(&request(7));
    assert_eq!(r.error, None);
    assert_eq!(r.fitness, Some(2.5));
    let log = log(&dir);
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].name, slurm.job_name("7"));
    assert_eq!((log[0].attempt, log[0].state.as_str()), (1, "COMPLETED"));
    // a job of its own (the test is not inside an allocation): step 0 of a fresh job
    assert!(
        log[0].id.as_deref().is_some_and(|id| id.ends_with(".0")),
        "{log:?}"
    );
}

#[test]
fn a_failing_job_is_retried_once_then_rejected_with_its_state() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let dir = run_dir("fail");
    let (e, _) = evaluator(
        &dir,
        "cat > /dev/null; echo boom >&2; exit 3",
        Duration::from_secs(60),
    );
    let r = e.evaluate(&request(1));
    let err = r.error.unwrap();
    assert!(
        err.contains("FAILED") && err.contains("retried once"),
        "{err}"
    );
    assert!(err.contains("exit code 3"), "{err}");
    let log = log(&dir);
    let states: Vec<(u32, &str, bool)> = log
        .iter()
        .map(|r| (r.attempt, r.state.as_str(), r.retried))
        .collect();
    assert_eq!(states, vec![(1, "FAILED", true), (2, "FAILED", false)]);
}

#[test]
fn a_job_cancelled_from_outside_is_retried() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let dir = run_dir("cancel");
    // the first attempt hangs; the retry answers
    let flag = dir.join("first-attempt");
    let script = format!(
        "cat > /dev/null; if [ -e {f} ]; then echo '{a}'; else touch {f}; sleep 300; fi",
        f = flag.display(),
        a = answer(1.25)
    );
    let (e, slurm) = evaluator(&dir, &script, Duration::from_secs(600));
    let name = slurm.job_name("4");
    let canceller = std::thread::spawn(move || {
        let t0 = Instant::now();
        loop {
            if let Some((id, state)) = queued(&name)
                && state == "RUNNING"
                && flag.exists()
            {
                assert!(Command::new("scancel").arg(&id).status().unwrap().success());
                return;
            }
            assert!(t0.elapsed() < Duration::from_secs(120), "the job never ran");
            std::thread::sleep(Duration::from_millis(100));
        }
    });
    let r = e.evaluate(&request(4));
    canceller.join().unwrap();
    assert_eq!(r.error, None);
    assert_eq!(r.fitness, Some(1.25));
    let log = log(&dir);
    let states: Vec<(u32, &str, bool)> = log
        .iter()
        .map(|r| (r.attempt, r.state.as_str(), r.retried))
        .collect();
    assert_eq!(
        states,
        vec![(1, "CANCELLED", true), (2, "COMPLETED", false)],
        "{log:?}"
    );
}

#[test]
fn a_job_past_its_time_limit_is_rejected_as_timeout() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let dir = run_dir("timeout");
    // a 1 s limit: Slurm enforces it on its own schedule (about a minute here)
    let (e, _) = evaluator(&dir, "cat > /dev/null; sleep 600", Duration::from_secs(1));
    let r = e.evaluate(&request(2));
    let err = r.error.unwrap();
    assert!(
        err.contains("TIMEOUT") && err.contains("its first attempt TIMEOUT"),
        "{err}"
    );
    let states: Vec<String> = log(&dir).into_iter().map(|r| r.state).collect();
    assert_eq!(states, vec!["TIMEOUT", "TIMEOUT"]);
}

#[test]
fn stale_jobs_of_the_run_are_cancelled_and_no_others() {
    let _one = serial();
    if !slurm() {
        return;
    }
    let dir = run_dir("stale");
    let other = run_dir("stale-other");
    let (_, slurm) = evaluator(&dir, "true", Duration::from_secs(60));
    let (_, bystander) = evaluator(&other, "true", Duration::from_secs(60));
    let submit = |name: String| {
        let out = Command::new("sbatch")
            .args(["--parsable", "--output=/dev/null", "--wrap=sleep 600"])
            .arg(format!("--job-name={name}"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    submit(slurm.job_name("31"));
    submit(bystander.job_name("31"));
    let cancelled = slurm.cancel_stale().unwrap();
    assert_eq!(cancelled, vec![slurm.job_name("31")]);
    let t0 = Instant::now();
    while queued(&slurm.job_name("31")).is_some() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the stale job is still queued"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    assert!(
        queued(&bystander.job_name("31")).is_some(),
        "another run's job was cancelled"
    );
    let record = &log(&dir)[0];
    assert_eq!((record.attempt, record.state.as_str()), (0, "CANCELLED"));
    assert!(record.detail.contains("earlier engine"), "{record:?}");
    assert_eq!(
        bystander.cancel_stale().unwrap(),
        vec![bystander.job_name("31")]
    );
}
