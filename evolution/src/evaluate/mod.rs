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

use crate::config::ProxyKind;
use crate::stats::RolloutStats;

fn default_proxy() -> ProxyKind {
    ProxyKind::Reuse
}

fn default_stage1_episodes() -> usize {
    2
}

/// One evaluation of one candidate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalRequest {
    /// Individual id (for logs).
    pub id: u64,
    /// The task (an evaluator refuses a request for another task than its own).
    pub task: TaskId,
    /// The design (canonical XML).
    pub xml: String,
    /// How the fitness is computed (reuse: stage 1 and 2 from `parent_policy`; scratch: a
    /// fresh MLP).
    #[serde(default = "default_proxy")]
    pub proxy: ProxyKind,
    /// The policy stage 1 runs zero-shot and stage 2 fine-tunes (π0, or the parent's).
    pub parent_policy: Option<PathBuf>,
    /// The parent's fitness, for the stage-1 threshold (`None`: no screening, as for seeds).
    pub parent_fitness: Option<f64>,
    /// Stage-1 threshold as a fraction of the parent's fitness.
    pub stage1_threshold: f64,
    /// Fine-tuning steps of stage 2.
    pub finetune_steps: u64,
    /// Evaluation episodes of the stage-2 score (each as long as the evaluator's task's horizon).
    pub episodes: usize,
    /// Evaluation episodes of the stage-1 score.
    #[serde(default = "default_stage1_episodes")]
    pub stage1_episodes: usize,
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
    /// Training one policy on all seed designs interleaved failed.
    #[error("training π0 on the seed designs: {0}")]
    Interleaved(String),
    /// The checkpoint (or its pretraining log) could not be written.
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
    /// Evaluates a whole generation, results in request order, calling `done` with the
    /// request's index and its result after each evaluation (from any thread; the engine
    /// starts the critique of a candidate there). `workers` is `evaluation.workers`: at most this many at
    /// once, 0 for the evaluator's default. Default: [`pool::evaluate_all`] in this process,
    /// one per core for 0.
    fn evaluate_batch(
        &self,
        requests: &[EvalRequest],
        workers: usize,
        done: &(dyn Fn(usize, &EvalResult) + Sync),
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
/// `stage1` goes on to stage 2. A parent that made no forward progress (fitness ≤ 0) sets no
/// bar: a fraction of a negative score would screen out children that do better than it.
pub fn passes_stage1(stage1: f64, parent_fitness: Option<f64>, threshold: f64) -> bool {
    match parent_fitness {
        Some(p) if p > 0.0 => stage1 >= threshold * p,
        _ => true,
    }
}
