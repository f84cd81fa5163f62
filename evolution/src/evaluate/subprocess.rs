//! Evaluations in child processes with a wall-clock budget. A thread cannot be stopped from
//! outside, so an in-process timeout would leave a hung evaluation running forever (the
//! OpenEvolve failure in `evo_frameworks.md` §2.5); a process can be killed. Each evaluation
//! spawns the worker command, sends the request on stdin, and waits for the response on
//! stdout until the budget runs out; then the child is killed and the candidate rejected with
//! the reason. A crash (non-zero exit, no answer) is a rejection too, with the tail of stderr.
//! Workers never outlive the engine and get their share of the cores ([`super::process`]).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use super::executor::{Executor, Job, JobError, LocalExecutor, run_batch};
use super::process::WorkerCommand;
use super::worker::{WorkerRequest, WorkerResponse};
use super::{EvalRequest, EvalResult, Evaluator, PretrainError, PretrainRequest};

/// Runs every job in a fresh worker process — `worker`, speaking the [`super::worker`]
/// protocol — wherever its [`Executor`] puts it (a child process, a Slurm job).
#[derive(Debug, Clone)]
pub struct SubprocessEvaluator {
    /// The worker program and its arguments.
    pub worker: WorkerCommand,
    /// Where workers run.
    pub executor: Arc<dyn Executor>,
    /// Wall-clock budget of one evaluation.
    pub timeout: Duration,
    /// Wall-clock budget of pretraining π0 (`None`: unlimited).
    pub pretrain_timeout: Option<Duration>,
}

impl SubprocessEvaluator {
    /// Workers `program args…` as local child processes, `timeout` per evaluation, no limit
    /// on pretraining.
    pub fn local(program: impl Into<PathBuf>, args: Vec<String>, timeout: Duration) -> Self {
        SubprocessEvaluator {
            worker: WorkerCommand::new(program, args),
            executor: Arc::new(LocalExecutor),
            timeout,
            pretrain_timeout: None,
        }
    }

    fn job(
        &self,
        name: String,
        request: &WorkerRequest,
        timeout: Option<Duration>,
    ) -> Result<Job<'_>, String> {
        let input = serde_json::to_string(request)
            .map_err(|e| format!("cannot encode the request: {e}"))?;
        Ok(Job {
            name,
            input,
            worker: &self.worker,
            timeout,
        })
    }

    fn evaluation_job(&self, req: &EvalRequest) -> Result<Job<'_>, String> {
        self.job(
            req.id.to_string(),
            &WorkerRequest::Evaluate(req.clone()),
            Some(self.timeout),
        )
    }
}

/// The evaluation result in a worker's answer.
fn decode_evaluation(answer: Result<String, JobError>) -> EvalResult {
    match answer {
        Err(e) => EvalResult::failed(e.to_string()),
        Ok(text) => match serde_json::from_str::<WorkerResponse>(&text) {
            Ok(WorkerResponse::Evaluate(r)) => *r,
            Ok(WorkerResponse::Pretrain { .. }) => {
                EvalResult::failed("worker answered the wrong job")
            }
            Err(e) => EvalResult::failed(format!("worker answer is not valid: {e}")),
        },
    }
}

impl Evaluator for SubprocessEvaluator {
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, PretrainError> {
        let job = self
            .job(
                "pi0".into(),
                &WorkerRequest::Pretrain(req.clone()),
                self.pretrain_timeout,
            )
            .map_err(PretrainError::Worker)?;
        let text = self
            .executor
            .run(&job, 1)
            .map_err(|e| PretrainError::Worker(e.to_string()))?;
        match serde_json::from_str::<WorkerResponse>(&text) {
            Ok(WorkerResponse::Pretrain { result }) => result.map_err(PretrainError::Worker),
            Ok(WorkerResponse::Evaluate(r)) => Err(PretrainError::Worker(
                r.error
                    .unwrap_or_else(|| "worker answered the wrong job".into()),
            )),
            Err(e) => Err(PretrainError::Worker(format!(
                "worker answer is not valid: {e}"
            ))),
        }
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        decode_evaluation(
            self.evaluation_job(req)
                .map_err(JobError::Process)
                .and_then(|job| self.executor.run(&job, 1)),
        )
    }

    /// The whole batch through the executor: `workers` local processes at once (0: one per
    /// core) with cores ÷ workers threads each, or every candidate as its own cluster job.
    fn evaluate_batch(
        &self,
        requests: &[EvalRequest],
        workers: usize,
        done: &(dyn Fn(usize, &EvalResult) + Sync),
    ) -> Vec<EvalResult> {
        let jobs: Vec<Result<Job<'_>, String>> =
            requests.iter().map(|r| self.evaluation_job(r)).collect();
        // the request index of each runnable job
        let (index, runnable): (Vec<usize>, Vec<Job<'_>>) = jobs
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.as_ref().ok().map(|j| (i, j.clone())))
            .unzip();
        let job_done = |k: usize, answer: &Result<String, JobError>| {
            done(index[k], &decode_evaluation(answer.clone()));
        };
        let mut answers =
            run_batch(self.executor.as_ref(), &runnable, workers, &job_done).into_iter();
        jobs.into_iter()
            .enumerate()
            .map(|(i, j)| match j {
                Ok(_) => decode_evaluation(answers.next().unwrap_or(Err(JobError::NoAnswer))),
                Err(e) => {
                    let r = EvalResult::failed(e);
                    done(i, &r);
                    r
                }
            })
            .collect()
    }
}
