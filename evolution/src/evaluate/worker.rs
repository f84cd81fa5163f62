//! The worker side of subprocess evaluation: read one [`WorkerRequest`] as JSON from stdin,
//! run it with an [`Evaluator`], write one [`WorkerResponse`] as JSON to stdout. The
//! `morphogen` binary serves this with `morphogen evolve --eval-worker`; a program embedding
//! the engine with its own evaluator calls [`serve`] from its own entry point.

use std::io::{Read, Write};
use std::path::PathBuf;

use super::{EvalRequest, EvalResult, Evaluator, PretrainRequest};

/// A job for a worker process.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "job", rename_all = "lowercase")]
pub enum WorkerRequest {
    /// Train π0.
    Pretrain(PretrainRequest),
    /// Evaluate a candidate.
    Evaluate(EvalRequest),
}

/// A worker's answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "job", rename_all = "lowercase")]
pub enum WorkerResponse {
    /// π0 was written here, or training failed.
    Pretrain {
        /// The written path, or why it failed.
        result: Result<PathBuf, String>,
    },
    /// The evaluation result.
    Evaluate(Box<EvalResult>),
}

/// Serves one request from `input` to `output`. A request that does not parse is answered
/// with an error response (and an `Err` for the caller's exit status).
pub fn serve(
    evaluator: &dyn Evaluator,
    mut input: impl Read,
    mut output: impl Write,
) -> std::io::Result<()> {
    let mut text = String::new();
    input.read_to_string(&mut text)?;
    let response = match serde_json::from_str::<WorkerRequest>(&text) {
        Ok(WorkerRequest::Pretrain(req)) => WorkerResponse::Pretrain {
            result: evaluator.pretrain(&req).map_err(|e| e.to_string()),
        },
        Ok(WorkerRequest::Evaluate(req)) => {
            WorkerResponse::Evaluate(Box::new(evaluator.evaluate(&req)))
        }
        Err(e) => {
            let r = WorkerResponse::Evaluate(Box::new(EvalResult::failed(format!(
                "worker got a bad request: {e}"
            ))));
            serde_json::to_writer(&mut output, &r)?;
            output.flush()?;
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                e.to_string(),
            ));
        }
    };
    serde_json::to_writer(&mut output, &response)?;
    output.flush()
}
