//! Progress reporting: the engine calls a [`Progress`] so the CLI can draw a bar; libraries
//! never print.

/// Receives progress events (from several threads; implementations must be `Sync`).
pub trait Progress: Send + Sync {
    /// A phase begins (`pretraining π0`, `evaluating seeds`, ...).
    fn phase(&self, _message: &str) {}
    /// A generation begins with `evaluations` evaluations to run.
    fn generation_started(&self, _generation: u32, _of: u32, _evaluations: usize) {}
    /// One evaluation finished.
    fn evaluation_done(&self) {}
    /// A generation finished; `best` is the population's best fitness so far.
    fn generation_done(&self, _generation: u32, _best: Option<f64>) {}
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}
