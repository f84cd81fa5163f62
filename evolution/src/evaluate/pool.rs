//! Runs a batch of evaluations in parallel on a bounded number of workers, in request order,
//! surviving panics.

use std::panic::AssertUnwindSafe;

use rayon::prelude::*;

use super::executor::panic_text;
use super::{EvalRequest, EvalResult, Evaluator};

/// Evaluates every request with at most `workers` at once; results come back in request
/// order. A panicking evaluation becomes a failed result naming the panic. `done` is called
/// with each request's index and result after its evaluation (from worker threads).
pub fn evaluate_all<E: Evaluator + ?Sized>(
    evaluator: &E,
    requests: &[EvalRequest],
    workers: usize,
    done: &(dyn Fn(usize, &EvalResult) + Sync),
) -> Vec<EvalResult> {
    let run = || {
        requests
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(i, req)| {
                let r = std::panic::catch_unwind(AssertUnwindSafe(|| evaluator.evaluate(req)))
                    .unwrap_or_else(|panic| {
                        EvalResult::failed(format!("evaluation panicked: {}", panic_text(&panic)))
                    });
                done(i, &r);
                r
            })
            .collect()
    };
    match rayon::ThreadPoolBuilder::new()
        .num_threads(workers.max(1))
        .build()
    {
        Ok(pool) => pool.install(run),
        Err(_) => run(),
    }
}
