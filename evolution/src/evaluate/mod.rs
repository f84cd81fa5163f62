//! Fitness evaluation as a pure function of a serialisable request (§4.2): the design's XML,
//! the parent's policy, the budget and a seed go in; the two stage scores, the fine-tuned
//! policy and rollout statistics come out. Because requests and results are plain data, an
//! evaluation can run in this thread ([`Evaluator`] implementations), in a killable child
//! process ([`subprocess::SubprocessEvaluator`]), or later on another machine.

pub mod executor;
pub mod pool;
pub mod process;
pub mod slurm;
pub mod subprocess;
pub mod worker;

use std::path::PathBuf;

use tasks::TaskId;

use crate::stats::RolloutStats;

/// One evaluation of one candidate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalRequest {
    /// Individual id (for logs).
    pub id: u64,
    /// The task (an evaluator refuses a request for another task than its own).
    pub task: TaskId,
    /// The design (canonical XML).
    pub xml: String,
    /// The policy stage 1 runs zero-shot and stage 2 fine-tunes (the parent's, or π0).
    pub parent_policy: Option<PathBuf>,
    /// The parent's fitness, for the stage-1 threshold (`None`: no screening, as for seeds).
    pub parent_fitness: Option<f64>,
    /// Stage-1 threshold as a fraction of the parent's fitness.
    pub stage1_threshold: f64,
    /// Fine-tuning steps of stage 2.
    pub finetune_steps: u64,
    /// Evaluation episodes per score (each as long as the evaluator's task's horizon).
    pub episodes: usize,
    /// Where to write the fine-tuned policy.
    pub policy_out: PathBuf,
    /// Seed of all randomness in this evaluation.
    pub seed: u64,
}

/// What an evaluation found.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalResult {
    /// Stage-1 (zero-shot) score.
    pub stage1: Option<f64>,
    /// Stage-2 (fine-tuned) score, when stage 2 ran.
    pub stage2: Option<f64>,
    /// Proxy fitness: stage 2 when it ran, else stage 1; `None` on failure.
    pub fitness: Option<f64>,
    /// The policy this design's children start from: the fine-tuned one, or the parent's
    /// when the design stopped after stage 1.
    pub policy: Option<PathBuf>,
    /// Statistics of the final scored rollout.
    pub stats: Option<RolloutStats>,
    /// Why the evaluation failed (unstable simulation, timeout, crash, ...).
    pub error: Option<String>,
    /// Seconds in stage 1.
    pub stage1_seconds: f64,
    /// Seconds in stage 2.
    pub stage2_seconds: f64,
}

impl EvalResult {
    /// A failed evaluation with this reason.
    pub fn failed(reason: impl Into<String>) -> Self {
        EvalResult {
            error: Some(reason.into()),
            ..Default::default()
        }
    }
}

/// Training the base controller π0 on the seed designs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PretrainRequest {
    /// The task.
    pub task: TaskId,
    /// Seed designs (canonical XML).
    pub seeds: Vec<String>,
    /// Training environment steps.
    pub steps: u64,
    /// Seed.
    pub seed: u64,
    /// Where to write π0.
    pub out: PathBuf,
}

/// Why training the base controller π0 failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PretrainError {
    /// The request has no seed designs.
    #[error("no seed designs to train on")]
    NoSeeds,
    /// A seed design cannot be set up as a robot of the request's task.
    #[error("seed design {index}: {reason}")]
    Robot {
        /// Its index in the request.
        index: usize,
        /// Why.
        reason: String,
    },
    /// Training on a seed design failed.
    #[error("training on seed design {index}: {reason}")]
    Training {
        /// Its index in the request.
        index: usize,
        /// The trainer's error.
        reason: String,
    },
    /// The checkpoint could not be written.
    #[error("saving π0 to {path}: {reason}")]
    Save {
        /// Where it was to be written.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// The worker process (or cluster job) that pretrains failed or gave no valid answer.
    #[error("{0}")]
    Worker(String),
    /// Any other reason (a custom evaluator's own).
    #[error("{0}")]
    Other(String),
}

impl From<String> for PretrainError {
    fn from(reason: String) -> Self {
        PretrainError::Other(reason)
    }
}

impl From<&str> for PretrainError {
    fn from(reason: &str) -> Self {
        PretrainError::Other(reason.to_string())
    }
}

/// Scores designs. Implementations must be deterministic in the request and must not panic
/// on bad designs (return [`EvalResult::failed`]); the engine also survives panics and, with
/// the subprocess evaluator, hangs and crashes.
pub trait Evaluator: Send + Sync {
    /// Trains π0 and writes it to `req.out`; returns the path written.
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, PretrainError>;
    /// Evaluates one candidate.
    fn evaluate(&self, req: &EvalRequest) -> EvalResult;
    /// Evaluates a whole generation, results in request order, calling `done` after each
    /// evaluation (from any thread). `workers` is `evaluation.workers`: at most this many at
    /// once, 0 for the evaluator's default. Default: [`pool::evaluate_all`] in this process,
    /// one per core for 0.
    fn evaluate_batch(
        &self,
        requests: &[EvalRequest],
        workers: usize,
        done: &(dyn Fn() + Sync),
    ) -> Vec<EvalResult> {
        let workers = if workers > 0 {
            workers
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        };
        pool::evaluate_all(self, requests, workers, done)
    }
}

/// The two-stage rule shared by evaluators (§4.2): whether a child with stage-1 score
/// `stage1` goes on to stage 2.
pub fn passes_stage1(stage1: f64, parent_fitness: Option<f64>, threshold: f64) -> bool {
    match parent_fitness {
        None => true,
        Some(p) => stage1 >= threshold * p,
    }
}
