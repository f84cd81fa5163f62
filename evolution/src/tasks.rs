//! Where designs are simulated: a [`TaskFactory`] builds the locomotion task for a compiled
//! design. [`BuiltinTask`] gives the four paper benchmarks from `tasks`; a program
//! with its own task implements the trait (see `examples/custom_task.rs`).

use std::sync::Arc;

use mjcf::Model;
use physics::Backend;
use tasks::{Task, TaskKind, TaskOptions};

/// Builds a task for a design.
pub trait TaskFactory: Send + Sync {
    /// The task's name (as in the config and run directory).
    fn name(&self) -> &str;
    /// A fresh task for `model`; `Err` names why the design cannot run it.
    fn make(&self, model: Arc<Model>) -> Result<Box<dyn Task>, String>;
}

/// One of the four paper benchmarks.
#[derive(Debug, Clone)]
pub struct BuiltinTask {
    /// Which benchmark.
    pub kind: TaskKind,
    /// Simulator backend.
    pub backend: Backend,
    /// Task options (horizon, frame skip, ...).
    pub options: TaskOptions,
}

impl BuiltinTask {
    /// The benchmark `name` (hopper, ant, swimmer, gap) with default options.
    pub fn new(name: &str, backend: Backend) -> Result<BuiltinTask, String> {
        Ok(BuiltinTask {
            kind: name.parse()?,
            backend,
            options: TaskOptions::default(),
        })
    }
}

impl TaskFactory for BuiltinTask {
    fn name(&self) -> &str {
        self.kind.name()
    }

    fn make(&self, model: Arc<Model>) -> Result<Box<dyn Task>, String> {
        tasks::make(self.kind, model, self.backend, &self.options).map_err(|e| e.to_string())
    }
}
