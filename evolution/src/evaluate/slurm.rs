//! Jobs on a Slurm cluster through the real Slurm commands. Each job (one candidate's
//! evaluation, one training run of a final evaluation) is one `srun` of the worker command:
//! a job step inside the engine's allocation when the engine itself runs under `sbatch` or
//! `salloc` (`SLURM_JOB_ID` is set), else a job of its own. Request and answer travel on the
//! step's stdin and stdout exactly as with a local worker, so the run directory (policies,
//! checkpoints) must be on a filesystem the compute nodes share with the engine.
//!
//! * Names: `morphogen-<run id>-<job>`; the run id is a hash of the run directory's absolute
//!   path, so a resumed run finds the jobs of the engine before it.
//! * Threads: `--cpus-per-task` (from the options, default 1) and the same number of rayon
//!   threads in the worker.
//! * Time: `--time` from the evaluation's wall-clock budget, unless the options give one.
//! * Failure: a job that ends in any state but COMPLETED without an answer (FAILED,
//!   CANCELLED, TIMEOUT, OUT_OF_MEMORY, NODE_FAIL, PREEMPTED, …) is run once more; a second
//!   failure rejects the job with its Slurm state. Every attempt is a line of the job log.
//! * States come from `squeue --states=all` (finished jobs stay visible there for the
//!   cluster's MinJobAge, 300 s by default) and, for steps, which `squeue` forgets at once,
//!   from `srun`'s own report of how the step ended; no accounting database is needed.
//! * Cancelling: [`SlurmExecutor::cancel_run`] `scancel`s every job and step of the run
//!   (Ctrl-C and SIGTERM through [`super::process::interrupt`]; stale jobs of a killed engine
//!   on `--resume`). The `srun` clients also get SIGTERM when the engine dies (they forward it
//!   to their step).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::process::{self, Cancel, DeathSignal, WorkerCommand};

/// How a Slurm job or step ended (Slurm's own state names).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JobState {
    /// Exited 0.
    Completed,
    /// Exited non-zero.
    Failed,
    /// Cancelled (scancel, or by an administrator).
    Cancelled,
    /// Killed at its time limit.
    Timeout,
    /// Killed for exceeding its memory.
    OutOfMemory,
    /// Its node failed.
    NodeFail,
    /// Preempted by a higher-priority job.
    Preempted,
    /// Any other state Slurm reports.
    Other(String),
}

impl JobState {
    /// Reads a state as `squeue` or `sacct` print it (`CANCELLED by 0` counts as CANCELLED).
    pub fn parse(s: &str) -> JobState {
        let word = s
            .split_whitespace()
            .next()
            .unwrap_or("")
            .trim_end_matches('+');
        match word {
            "COMPLETED" | "CD" => JobState::Completed,
            "FAILED" | "F" => JobState::Failed,
            "CANCELLED" | "CA" => JobState::Cancelled,
            "TIMEOUT" | "TO" => JobState::Timeout,
            "OUT_OF_MEMORY" | "OOM" => JobState::OutOfMemory,
            "NODE_FAIL" | "NF" => JobState::NodeFail,
            "PREEMPTED" | "PR" => JobState::Preempted,
            other => JobState::Other(other.to_string()),
        }
    }

    /// Whether the job is over (nothing of it runs or waits any more).
    pub fn is_final(&self) -> bool {
        match self {
            JobState::Other(s) => !matches!(
                s.as_str(),
                "PENDING"
                    | "RUNNING"
                    | "COMPLETING"
                    | "CONFIGURING"
                    | "SUSPENDED"
                    | "REQUEUED"
                    | "RESIZING"
                    | "SIGNALING"
                    | "STAGE_OUT"
                    | "STOPPED"
                    | ""
            ),
            _ => true,
        }
    }
}

impl std::fmt::Display for JobState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            JobState::Completed => "COMPLETED",
            JobState::Failed => "FAILED",
            JobState::Cancelled => "CANCELLED",
            JobState::Timeout => "TIMEOUT",
            JobState::OutOfMemory => "OUT_OF_MEMORY",
            JobState::NodeFail => "NODE_FAIL",
            JobState::Preempted => "PREEMPTED",
            JobState::Other(s) => s,
        })
    }
}

/// One line of the job log (`jobs.jsonl` in the run directory).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JobRecord {
    /// The Slurm job name.
    pub name: String,
    /// The job (or `job.step`) id, when known.
    pub id: Option<String>,
    /// 1 for the first attempt, 2 for the retry; 0 for a job cancelled by the engine.
    pub attempt: u32,
    /// How it ended (Slurm's state name).
    pub state: String,
    /// Whether the job runs again after this line.
    pub retried: bool,
    /// What happened, in words (the tail of srun's report, or why it was cancelled).
    pub detail: String,
    /// Wall-clock seconds from `srun` to its end, queueing included.
    pub seconds: f64,
}

/// Runs jobs with `srun`; see the module documentation.
#[derive(Debug)]
pub struct SlurmExecutor {
    run: String,
    options: Vec<String>,
    cpus: usize,
    /// The options set `--time`: the jobs' budgets are not passed.
    own_time: bool,
    in_allocation: bool,
    log: Option<PathBuf>,
    log_lock: Mutex<()>,
}

/// The run id of a run directory: 8 hex digits of a hash of its absolute path.
pub fn run_id(dir: &Path) -> String {
    use sha2::{Digest, Sha256};
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let digest = Sha256::digest(abs.as_os_str().as_encoded_bytes());
    digest[..4].iter().map(|b| format!("{b:02x}")).collect()
}

/// Splits `--executor-opts` text into options (separated by white space; no quoting).
pub fn split_options(text: &str) -> Vec<String> {
    text.split_whitespace().map(str::to_string).collect()
}

/// The value of option `long` (`--long=V`, `--long V`) or `short` (`-sV`, `-s V`) in `opts`;
/// the last one wins, as in Slurm.
fn option_value<'a>(opts: &'a [String], long: &str, short: &str) -> Option<&'a str> {
    let mut found = None;
    let mut it = opts.iter().peekable();
    while let Some(o) = it.next() {
        if let Some(v) = o.strip_prefix(&format!("{long}=")) {
            found = Some(v);
        } else if o == long || o == short {
            found = it.peek().map(|s| s.as_str());
        } else if !o.starts_with("--")
            && let Some(v) = o.strip_prefix(short).filter(|v| !v.is_empty())
        {
            found = Some(v);
        }
    }
    found
}

/// `--time` for a wall-clock budget: whole minutes and seconds (`M:SS`), at least one second.
fn time_limit(budget: Duration) -> String {
    let s = budget.as_secs_f64().ceil().max(1.0) as u64;
    format!("{}:{:02}", s / 60, s % 60)
}

impl SlurmExecutor {
    /// An executor for the run in `run_dir` with these `srun` options. Each job's wall-clock
    /// budget becomes its `--time` unless the options set one. Jobs are logged to
    /// `run_dir/jobs.jsonl`.
    pub fn new(run_dir: &Path, options: Vec<String>) -> Result<Self, String> {
        let cpus = match option_value(&options, "--cpus-per-task", "-c") {
            None => 1,
            Some(v) => v.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
                format!("executor option --cpus-per-task `{v}` is not a positive integer")
            })?,
        };
        if let Some(o) = options.first().filter(|o| !o.starts_with('-')) {
            return Err(format!(
                "executor option `{o}` is not an srun option (options start with `-`)"
            ));
        }
        if options.iter().any(|o| o == "--") {
            return Err(
                "executor options must not contain `--` (the worker command follows it)".into(),
            );
        }
        let own_time = option_value(&options, "--time", "-t").is_some();
        Ok(SlurmExecutor {
            run: run_id(run_dir),
            options,
            cpus,
            own_time,
            in_allocation: std::env::var_os("SLURM_JOB_ID").is_some(),
            log: Some(run_dir.join("jobs.jsonl")),
            log_lock: Mutex::new(()),
        })
    }

    /// Checks that a cluster answers (`sinfo`), so a run fails at its start, not candidate by
    /// candidate.
    pub fn check(&self) -> Result<(), String> {
        slurm_command("sinfo", &["-h", "-o", "%P"])
            .map(|_| ())
            .map_err(|e| format!("no Slurm cluster answers: {e}"))
    }

    /// The run id in every job name.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// CPUs (and worker threads) of each job.
    pub fn cpus(&self) -> usize {
        self.cpus
    }

    /// Whether jobs are steps of the engine's own allocation.
    pub fn in_allocation(&self) -> bool {
        self.in_allocation
    }

    /// The Slurm name of job `job` of this run.
    pub fn job_name(&self, job: &str) -> String {
        format!("{}{job}", self.prefix())
    }

    fn prefix(&self) -> String {
        format!("morphogen-{}-", self.run)
    }

    /// The `srun` command that runs `worker` as job `name`. The worker is started through
    /// `sh`, which first reports the job and step ids on stderr.
    fn srun(&self, worker: &WorkerCommand, name: &str, budget: Option<Duration>) -> WorkerCommand {
        let mut args = vec![
            format!("--job-name={name}"),
            "--ntasks=1".to_string(),
            format!("--cpus-per-task={}", self.cpus),
        ];
        if self.in_allocation {
            // only the requested CPUs, so steps run side by side
            args.push("--exact".into());
        }
        if let Some(b) = budget.filter(|_| !self.own_time) {
            args.push(format!("--time={}", time_limit(b)));
        }
        args.extend(self.options.iter().cloned());
        args.extend([
            "sh".to_string(),
            "-c".to_string(),
            format!("echo \"{MARKER} $SLURM_JOB_ID.$SLURM_STEP_ID\" >&2; exec \"$@\""),
            "morphogen-worker".to_string(),
            worker.program.display().to_string(),
        ]);
        args.extend(worker.args.iter().cloned());
        WorkerCommand {
            program: PathBuf::from("srun"),
            args,
            threads: Some(self.cpus),
            death_signal: DeathSignal::Terminate,
        }
    }

    /// Runs `worker` with `input` as job `job` within `budget` (retried once on failure); its
    /// stdout, or why it failed twice (with the Slurm state).
    pub fn run_job(
        &self,
        worker: &WorkerCommand,
        job: &str,
        input: &str,
        budget: Option<Duration>,
    ) -> Result<String, String> {
        let name = self.job_name(job);
        let mut first: Option<JobState> = None;
        for attempt in 1..=2u32 {
            let t0 = Instant::now();
            let (state, id, detail, answer) =
                self.attempt(&self.srun(worker, &name, budget), input);
            let retried = answer.is_none() && attempt == 1 && !process::interrupted();
            self.log(&JobRecord {
                name: name.clone(),
                id,
                attempt,
                state: state.to_string(),
                retried,
                detail: detail.clone(),
                seconds: t0.elapsed().as_secs_f64(),
            });
            if let Some(out) = answer {
                return Ok(out);
            }
            if !retried {
                return Err(match first {
                    Some(f) => format!(
                        "Slurm job {name} {state} (its first attempt {f}, retried once): {detail}"
                    ),
                    None => format!("Slurm job {name} {state}: {detail}"),
                });
            }
            first = Some(state);
        }
        Err(format!("Slurm job {name} did not run"))
    }

    /// One `srun`: (state, job id, detail, the answer when it completed with one).
    fn attempt(
        &self,
        srun: &WorkerCommand,
        input: &str,
    ) -> (JobState, Option<String>, String, Option<String>) {
        let done = match process::run(srun, input, None) {
            Ok(d) => d,
            Err(e) => return (JobState::Other("NOT_SUBMITTED".into()), None, e, None),
        };
        let id = step_id(&done.stderr);
        let ok = done.status.is_some_and(|s| s.success());
        if ok && !done.stdout.trim().is_empty() {
            return (JobState::Completed, id, String::new(), Some(done.stdout));
        }
        let reported = state_from_srun(&done.stderr, ok);
        let state = match (&id, self.in_allocation) {
            // a job of its own: squeue still knows how it ended
            (Some(id), false) => {
                queue_state(id.split('.').next().unwrap_or(id)).unwrap_or(reported)
            }
            _ => reported,
        };
        let detail = if ok {
            "the worker exited 0 without an answer".to_string()
        } else {
            let tail = done.stderr_tail(4);
            let status = done
                .status
                .map_or("no exit status".into(), |s| s.to_string());
            format!("srun {status}: {tail}")
        };
        (state, id, detail, None)
    }

    fn log(&self, record: &JobRecord) {
        let Some(path) = &self.log else { return };
        let Ok(line) = serde_json::to_string(record) else {
            return;
        };
        let _guard = self.log_lock.lock();
        // the log is a record for people; a failed write costs nothing else
        if let Ok(mut f) = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
        {
            let _ = writeln!(f, "{line}");
        }
    }

    /// Jobs and steps of this run that Slurm knows as pending or running: (id, name).
    pub fn live_jobs(&self) -> Result<Vec<(String, String)>, String> {
        let prefix = self.prefix();
        let mut found = Vec::new();
        // jobs, then steps (steps of the engine's allocation carry the name too)
        for args in [
            &["-h", "--me", "-o", "%i|%j"][..],
            &["-h", "--me", "-s", "-o", "%i|%j"][..],
        ] {
            let out = slurm_command("squeue", args)?;
            for line in out.lines() {
                if let Some((id, name)) = line.trim().split_once('|')
                    && name.starts_with(&prefix)
                {
                    found.push((id.to_string(), name.to_string()));
                }
            }
        }
        Ok(found)
    }

    /// Cancels every pending or running job and step of this run and logs each with `why`;
    /// returns the names cancelled.
    pub fn cancel_run(&self, why: &str) -> Result<Vec<String>, String> {
        let live = self.live_jobs()?;
        if live.is_empty() {
            return Ok(Vec::new());
        }
        let ids: Vec<&str> = live.iter().map(|(id, _)| id.as_str()).collect();
        slurm_command("scancel", &ids)?;
        for (id, name) in &live {
            self.log(&JobRecord {
                name: name.clone(),
                id: Some(id.clone()),
                attempt: 0,
                state: JobState::Cancelled.to_string(),
                retried: false,
                detail: why.to_string(),
                seconds: 0.0,
            });
        }
        Ok(live.into_iter().map(|(_, n)| n).collect())
    }
}

impl Cancel for SlurmExecutor {
    fn cancel(&self) {
        let _ = self.cancel_run("the engine was interrupted (Ctrl-C or SIGTERM)");
    }
}

/// The first stderr line of every job: `MARKER job.step`.
const MARKER: &str = "morphogen-slurm-step";

/// The `job.step` id a worker reported on stderr.
fn step_id(stderr: &str) -> Option<String> {
    stderr.lines().find_map(|l| {
        l.trim()
            .strip_prefix(MARKER)
            .map(|id| id.trim().to_string())
            .filter(|id| !id.is_empty() && id != ".")
    })
}

/// How a step ended, from `srun`'s report on stderr (`*** STEP 5.0 ON node CANCELLED AT …
/// DUE TO TIME LIMIT ***`, `task 0: Exited with exit code 3`, `oom-kill`).
fn state_from_srun(stderr: &str, exited_zero: bool) -> JobState {
    let has = |s: &str| stderr.lines().any(|l| l.contains(s));
    if has("DUE TO TIME LIMIT") {
        JobState::Timeout
    } else if has("DUE TO PREEMPTION") {
        JobState::Preempted
    } else if has("oom-kill") || has("OUT_OF_MEMORY") {
        JobState::OutOfMemory
    } else if has("DUE TO NODE FAILURE") || has("NODE_FAIL") {
        JobState::NodeFail
    } else if has(" CANCELLED AT ") || has("Job step aborted") || has("cancelled") {
        JobState::Cancelled
    } else if exited_zero {
        JobState::Completed
    } else {
        JobState::Failed
    }
}

/// The final state of job `id` from `squeue --states=all`, waiting up to 15 s for it to
/// leave COMPLETING; `None` when squeue does not know it.
fn queue_state(id: &str) -> Option<JobState> {
    let t0 = Instant::now();
    loop {
        let out = slurm_command("squeue", &["-h", "--states=all", "-j", id, "-o", "%T"]).ok()?;
        let state = JobState::parse(out.lines().next()?.trim());
        if state.is_final() || t0.elapsed() > Duration::from_secs(15) {
            return Some(state);
        }
        std::thread::sleep(Duration::from_millis(250));
    }
}

/// Runs a Slurm client command; its stdout, or what went wrong.
fn slurm_command(program: &str, args: &[&str]) -> Result<String, String> {
    let out = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {program}: {e} (is Slurm installed?)"))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(format!(
            "{program} {}: {} {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(s: &str) -> Vec<String> {
        split_options(s)
    }

    #[test]
    fn options_are_read_in_every_spelling_and_the_last_wins() {
        for text in [
            "-c 4",
            "-c4",
            "--cpus-per-task=4",
            "--cpus-per-task 4",
            "-c 2 --cpus-per-task=4",
        ] {
            assert_eq!(
                option_value(&opts(text), "--cpus-per-task", "-c"),
                Some("4"),
                "{text}"
            );
        }
        assert_eq!(
            option_value(&opts("--partition=cpu"), "--cpus-per-task", "-c"),
            None
        );
        assert_eq!(
            option_value(&opts("--comment=x"), "--cpus-per-task", "-c"),
            None
        );
    }

    #[test]
    fn cpus_and_time_come_from_the_options_or_the_budget() {
        let dir = Path::new("/tmp/run");
        let worker = WorkerCommand::new("w", vec![]);
        let ten_minutes = Some(Duration::from_secs(600));
        let e = SlurmExecutor::new(dir, opts("-p debug -c 3")).unwrap();
        assert_eq!(e.cpus(), 3);
        let srun = e.srun(&worker, "n", ten_minutes);
        assert!(
            srun.args.contains(&"--time=10:00".to_string()),
            "{:?}",
            srun.args
        );
        assert!(
            srun.args.contains(&"--cpus-per-task=3".to_string()),
            "{:?}",
            srun.args
        );
        assert_eq!(srun.threads, Some(3));
        let e = SlurmExecutor::new(dir, opts("--time=5")).unwrap();
        let srun = e.srun(&worker, "n", ten_minutes);
        assert_eq!(e.cpus(), 1);
        assert!(
            !srun.args.iter().any(|a| a.starts_with("--time=1")),
            "{:?}",
            srun.args
        );
        let err = SlurmExecutor::new(dir, opts("-c zero")).unwrap_err();
        assert!(err.contains("--cpus-per-task `zero`"), "{err}");
        assert_eq!(time_limit(Duration::from_secs_f64(61.2)), "1:02");
        assert!(SlurmExecutor::new(dir, opts("debug")).is_err());
        assert!(SlurmExecutor::new(dir, opts("-p debug --")).is_err());
    }

    #[test]
    fn run_ids_are_stable_per_directory() {
        assert_eq!(run_id(Path::new("/a/run")), run_id(Path::new("/a/run")));
        assert_ne!(run_id(Path::new("/a/run")), run_id(Path::new("/b/run")));
        assert_eq!(run_id(Path::new("/a/run")).len(), 8);
    }

    #[test]
    fn srun_reports_are_read() {
        let cancelled = "srun: Job step aborted: Waiting up to 7 seconds for job step to finish.\n\
            slurmstepd-vm: error: *** STEP 5.0 ON vm CANCELLED AT 2026-12-18T12:21:09 ***\n\
            srun: error: vm: task 0: Terminated";
        assert_eq!(state_from_srun(cancelled, false), JobState::Cancelled);
        let timeout = "slurmstepd-vm: error: *** STEP 7.0 ON vm CANCELLED AT 2026-12-18T12:22:53 DUE TO TIME LIMIT ***";
        assert_eq!(state_from_srun(timeout, false), JobState::Timeout);
        let failed = "srun: error: vm: task 0: Exited with exit code 3";
        assert_eq!(state_from_srun(failed, false), JobState::Failed);
        assert_eq!(
            step_id("morphogen-slurm-step 12.0\nother"),
            Some("12.0".into())
        );
        assert_eq!(step_id("morphogen-slurm-step .\n"), None);
        assert_eq!(JobState::parse("CANCELLED by 0"), JobState::Cancelled);
        assert!(!JobState::parse("COMPLETING").is_final());
        assert!(JobState::parse("TIMEOUT").is_final());
    }
}
