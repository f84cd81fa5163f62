//! Where worker jobs run: the seam between "a batch of independent jobs" (a generation's
//! evaluations, π0's pretraining, the training runs of a final evaluation) and the machine
//! that runs them. A job is a worker command fed one request on stdin that answers on stdout;
//! an [`Executor`] runs it as a child process of the engine ([`LocalExecutor`]) or as a
//! cluster job ([`super::slurm::SlurmExecutor`]). Callers encode and decode their own
//! requests, so any job type can use any executor.

use std::panic::AssertUnwindSafe;
use std::time::Duration;

use rayon::prelude::*;

use super::process::{self, WorkerCommand};
use super::slurm::SlurmExecutor;

/// One job: `worker` with `input` on its stdin.
#[derive(Debug, Clone, PartialEq)]
pub struct Job<'a> {
    /// Unique within the run (the candidate id, `pi0`, `final-<design>-seed<k>`); names the
    /// cluster job.
    pub name: String,
    /// The request.
    pub input: String,
    /// The worker command.
    pub worker: &'a WorkerCommand,
    /// Wall-clock budget: a local job is killed at it, a cluster job gets it as its time
    /// limit.
    pub timeout: Option<Duration>,
}

/// Why a job gave no answer, or why a run's stale jobs could not be cancelled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The worker process could not be started or talked to.
    #[error("{0}")]
    Process(String),
    /// The job ran past its wall-clock budget and was killed.
    #[error("the job exceeded its wall-clock budget of {seconds:.0} s and was killed")]
    Timeout {
        /// The budget (s).
        seconds: f64,
    },
    /// The worker exited without an answer (its exit status and the end of its stderr).
    #[error("{0}")]
    Worker(String),
    /// A cluster job (after its retry) or cluster command failed: Slurm's account of it.
    #[error("{0}")]
    Cluster(String),
    /// Running the job panicked.
    #[error("job panicked: {0}")]
    Panicked(String),
    /// No answer came back for the job.
    #[error("no answer")]
    NoAnswer,
}

/// Runs worker jobs somewhere.
pub trait Executor: Send + Sync + std::fmt::Debug {
    /// Runs one job while `concurrent` jobs (this one included) run at once: its stdout when
    /// it exited 0 with an answer, else why not (the executor's retries included). A local
    /// job gets cores ÷ `concurrent` threads.
    fn run(&self, job: &Job<'_>, concurrent: usize) -> Result<String, JobError>;

    /// Jobs at once for a batch of `n` when `workers` were asked for (0: this executor's
    /// default).
    fn parallelism(&self, n: usize, workers: usize) -> usize;

    /// Cancels what an earlier engine of the same run left running (cluster jobs of a killed
    /// engine) before new jobs start; the names cancelled.
    fn cancel_stale(&self) -> Result<Vec<String>, JobError> {
        Ok(Vec::new())
    }
}

/// Runs every job in `jobs`, at most `executor.parallelism(len, workers)` at once; results
/// in job order. `done` is called with each job's index and result after it ran (from worker
/// threads). A panic while running a job becomes that job's failure.
pub fn run_batch(
    executor: &dyn Executor,
    jobs: &[Job<'_>],
    workers: usize,
    done: &(dyn Fn(usize, &Result<String, JobError>) + Sync),
) -> Vec<Result<String, JobError>> {
    let n = executor.parallelism(jobs.len(), workers).max(1);
    let run = || {
        jobs.par_iter()
            .enumerate()
            .with_max_len(1)
            .map(|(i, job)| {
                let r = std::panic::catch_unwind(AssertUnwindSafe(|| executor.run(job, n)))
                    .unwrap_or_else(|panic| Err(JobError::Panicked(panic_text(&panic))));
                done(i, &r);
                r
            })
            .collect()
    };
    match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
        Ok(pool) => pool.install(run),
        Err(_) => run(),
    }
}

/// The message of a caught panic.
pub fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into())
}

/// Jobs as child processes of the engine, `workers` at once (0: one per core), each with
/// cores ÷ (jobs at once) threads.
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalExecutor;

impl Executor for LocalExecutor {
    fn run(&self, job: &Job<'_>, concurrent: usize) -> Result<String, JobError> {
        let worker = WorkerCommand {
            threads: Some(process::threads_per_worker(concurrent)),
            ..job.worker.clone()
        };
        let done = process::run(&worker, &job.input, job.timeout).map_err(JobError::Process)?;
        match done.status {
            None => Err(JobError::Timeout {
                seconds: job.timeout.map_or(0.0, |t| t.as_secs_f64()),
            }),
            Some(s) if !s.success() && done.stdout.trim().is_empty() => {
                Err(JobError::Worker(format!(
                    "worker process failed ({s}){}",
                    if done.stderr.trim().is_empty() {
                        String::new()
                    } else {
                        format!(": {}", done.stderr_tail(5))
                    }
                )))
            }
            Some(s) if done.stdout.trim().is_empty() => Err(JobError::Worker(format!(
                "worker process ({s}) gave no answer"
            ))),
            Some(_) => Ok(done.stdout),
        }
    }

    fn parallelism(&self, n: usize, workers: usize) -> usize {
        let w = if workers > 0 {
            workers
        } else {
            std::thread::available_parallelism().map_or(1, |c| c.get())
        };
        w.min(n.max(1))
    }
}

impl Executor for SlurmExecutor {
    /// Threads are the job's `--cpus-per-task`, wherever it runs.
    fn run(&self, job: &Job<'_>, _concurrent: usize) -> Result<String, JobError> {
        self.run_job(job.worker, &job.name, &job.input, job.timeout)
            .map_err(JobError::Cluster)
    }

    /// Every job of the batch at once unless `workers` limits it: Slurm queues what does not
    /// fit.
    fn parallelism(&self, n: usize, workers: usize) -> usize {
        if workers > 0 {
            workers.min(n.max(1))
        } else {
            n.max(1)
        }
    }

    fn cancel_stale(&self) -> Result<Vec<String>, JobError> {
        self.cancel_run("left running by an earlier engine of this run; cancelled on start")
            .map_err(JobError::Cluster)
    }
}
