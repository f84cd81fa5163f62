//! Local evaluation workers never outlive their engine, and share the cores: the real
//! `morphogen evolve` with real worker processes (each evaluation a long PPO fine-tune, so the
//! workers are busy when the engine goes):
//! * SIGKILL of the engine: the kernel's death signal ends every worker (checked in /proc);
//! * Ctrl-C (SIGINT to the engine's process group, as a terminal sends it) and SIGTERM to the
//!   engine alone: the engine kills its workers' groups and exits with 128 + the signal;
//! * each of `workers` workers runs cores ÷ workers threads.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Evaluations that run for minutes (a 10⁷-step fine-tune) after a few seconds of π0.
const CONFIG: &str = r#"{
  "task": "hopper", "seed": 3, "islands": 1, "island_size": 5, "generations": 1, "offspring": 2,
  "fitness": {"proxy": "reuse", "pretrain_steps": 256, "finetune_steps": 10000000, "episodes": 1, "horizon": 50,
              "ppo": {"num_envs": 2, "num_steps": 64, "update_epochs": 1, "num_minibatches": 2}},
  "validation": {"stability_steps": 10},
  "evaluation": {"workers": 2, "timeout_seconds": 600}
}"#;

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("workers", name)
}

/// Starts `evolve` on CONFIG in its own process group (as a shell starts a foreground job).
fn start(root: &Path) -> (Child, PathBuf) {
    let config = root.join("config.json");
    std::fs::write(&config, CONFIG).unwrap();
    let out = root.join("run");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_morphogen"));
    cmd.args(["evolve", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--seeds-dir")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper"))
        .arg("-q")
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    (cmd.spawn().unwrap(), out)
}

/// A process's state letter from /proc (`None`: gone).
fn state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // the command name is in parentheses and may contain spaces: the state follows the last ')'
    stat.rsplit(')').next()?.trim().chars().next()
}

fn running(pid: u32) -> bool {
    state(pid).is_some_and(|s| s != 'Z' && s != 'X')
}

/// Evaluation workers of the run in `out` that are running now (found by their command line,
/// which names the run's config file).
fn workers(out: &Path) -> Vec<u32> {
    let needle = out.join("config.json").display().to_string();
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if args.iter().any(|a| a == "--eval-worker") && args.contains(&needle) && running(pid) {
            found.push(pid);
        }
    }
    found
}

/// Waits until two evaluation workers run at once (π0's pretraining worker runs alone).
fn two_workers(child: &mut Child, out: &Path) -> Vec<u32> {
    let t0 = Instant::now();
    loop {
        let w = workers(out);
        if w.len() >= 2 {
            return w;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its workers started"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "two workers never ran at once"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Asserts every pid in `pids` stops running within 10 s.
fn all_end(pids: &[u32]) {
    let t0 = Instant::now();
    while pids.iter().any(|&p| running(p)) {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "workers still running: {:?}",
            pids.iter()
                .filter(|&&p| running(p))
                .map(|&p| (p, state(p)))
                .collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(target: i32, sig: &str) {
    let status = Command::new("kill")
        .args([format!("-{sig}"), "--".into(), target.to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill -{sig} {target}");
}

#[test]
fn sigkill_of_the_engine_leaves_no_worker() {
    let root = scratch("workers-sigkill");
    let (mut engine, out) = start(&root);
    let pids = two_workers(&mut engine, &out);
    engine.kill().unwrap(); // SIGKILL: no handler runs, only the kernel's death signal
    engine.wait().unwrap();
    all_end(&pids);
    assert!(workers(&out).is_empty(), "{:?}", workers(&out));
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn ctrl_c_to_the_process_group_ends_the_workers() {
    let root = scratch("workers-sigint");
    let (mut engine, out) = start(&root);
    let pids = two_workers(&mut engine, &out);
    let group = i32::try_from(engine.id()).unwrap();
    signal(-group, "INT");
    let status = engine.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status}");
    all_end(&pids);
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn sigterm_to_the_engine_alone_ends_the_workers() {
    let root = scratch("workers-sigterm");
    let (mut engine, out) = start(&root);
    let pids = two_workers(&mut engine, &out);
    signal(i32::try_from(engine.id()).unwrap(), "TERM");
    let status = engine.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status}");
    all_end(&pids);
    let _ = std::fs::remove_dir_all(root);
}

/// The number of threads of a process (/proc/PID/status).
fn threads(pid: u32) -> Option<usize> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("Threads:"))
        .and_then(|n| n.trim().parse().ok())
}

#[test]
fn each_worker_runs_cores_over_workers_threads() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let per_worker = (cores / 2).max(1);
    let root = scratch("workers-threads");
    let (mut engine, out) = start(&root);
    let pids = two_workers(&mut engine, &out);
    // the main thread plus the rayon pool, once the pool has started (during the first
    // rollout); sampled for two seconds, the most ever seen
    let mut most = vec![0usize; pids.len()];
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        for (m, &p) in most.iter_mut().zip(&pids) {
            *m = (*m).max(threads(p).unwrap_or(0));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    engine.kill().unwrap();
    engine.wait().unwrap();
    all_end(&pids);
    for m in most {
        assert_eq!(
            m,
            1 + per_worker,
            "a worker ran {m} threads; expected the main thread and {per_worker} rayon threads ({cores} cores, 2 workers)"
        );
    }
    let _ = std::fs::remove_dir_all(root);
}
