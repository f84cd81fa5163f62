//! Worker processes: a hung evaluation is killed at its wall-clock budget, a crashing one is a
//! rejection with its stderr, garbage output is a rejection, and a well-behaved worker's answer
//! comes through. The workers are real processes (`sh`).

mod common;

use std::time::{Duration, Instant};

use evolution::evaluate::subprocess::SubprocessEvaluator;
use evolution::evaluate::worker::WorkerResponse;
use evolution::evaluate::{EvalRequest, EvalResult, Evaluator};

fn request() -> EvalRequest {
    common::scripted_request(1)
}

fn sh(script: &str, timeout: f64) -> SubprocessEvaluator {
    SubprocessEvaluator {
        pretrain_timeout: Some(Duration::from_secs_f64(timeout)),
        ..SubprocessEvaluator::local(
            "sh",
            vec!["-c".into(), script.into()],
            Duration::from_secs_f64(timeout),
        )
    }
}

#[test]
fn a_hung_worker_is_killed_at_its_budget() {
    let t0 = Instant::now();
    let r = sh("cat > /dev/null; sleep 30", 0.5).evaluate(&request());
    let took = t0.elapsed();
    assert!(took < Duration::from_secs(10), "took {took:?}");
    let e = r.error.unwrap();
    assert!(e.contains("wall-clock budget"), "{e}");
    assert_eq!(r.fitness, None);
}

#[test]
fn a_worker_that_ignores_stdin_and_hangs_is_killed_too() {
    let r = sh("sleep 30", 0.3).evaluate(&request());
    assert!(r.error.unwrap().contains("wall-clock budget"));
}

#[test]
fn a_crashing_worker_is_a_rejection_with_its_stderr() {
    let r = sh(
        "cat > /dev/null; echo 'thread main panicked: boom' >&2; exit 101",
        5.0,
    )
    .evaluate(&request());
    let e = r.error.unwrap();
    assert!(e.contains("boom") && e.contains("101"), "{e}");
}

#[test]
fn garbage_output_is_a_rejection() {
    let r = sh("cat > /dev/null; echo 'not json'", 5.0).evaluate(&request());
    assert!(r.error.unwrap().contains("not valid"));
}

#[test]
fn a_well_behaved_worker_answers() {
    let answer = WorkerResponse::Evaluate(Box::new(EvalResult {
        stage1: Some(1.5),
        stage2: Some(2.5),
        fitness: Some(2.5),
        ..Default::default()
    }));
    let json = serde_json::to_string(&answer).unwrap();
    let script = format!("grep -q '\"job\":\"evaluate\"' && echo '{json}'");
    let r = sh(&script, 5.0).evaluate(&request());
    assert_eq!(r.error, None);
    assert_eq!(r.fitness, Some(2.5));
    assert_eq!(r.stage1, Some(1.5));
}

#[test]
fn a_missing_worker_program_is_a_rejection() {
    let e = SubprocessEvaluator::local("/nonexistent/worker", vec![], Duration::from_secs(1))
        .evaluate(&request())
        .error
        .unwrap();
    assert!(e.contains("cannot start worker"), "{e}");
}

#[test]
fn a_timeout_kills_what_the_worker_started() {
    let pidfile = std::env::temp_dir().join(format!("morphogen-grandchild-{}", std::process::id()));
    let script = format!("sleep 30 & echo $! > {}; wait", pidfile.display());
    let r = sh(&script, 0.5).evaluate(&request());
    assert!(r.error.unwrap().contains("wall-clock budget"));
    let pid = std::fs::read_to_string(&pidfile)
        .unwrap()
        .trim()
        .to_string();
    let _ = std::fs::remove_file(&pidfile);
    std::thread::sleep(Duration::from_millis(200));
    // gone, or a zombie waiting to be reaped: either way not running
    let state = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let running = state
        .split_whitespace()
        .nth(2)
        .is_some_and(|s| s != "Z" && s != "X");
    assert!(!running, "grandchild {pid} still running: {state}");
}
