//! [`TaskFactory`]: the one way everything above this crate builds tasks for a robot —
//! training (`rl`), validation and fitness evaluation (`evolution`), final evaluations and the
//! command line. [`BuiltinTask`] gives the four benchmarks; a program with its own task
//! implements the trait and hands it to the same places.

use std::path::Path;
use std::sync::Arc;

use mjcf::Model;
use physics::Backend;
use physics::mujoco::SharedDriver;

use crate::TaskError;
use crate::id::{TaskId, TaskKind};
use crate::options::TaskOptions;
use crate::spec::Task;
use crate::vec_env::{VecEnv, VecEnvOptions};

/// Builds the task for a robot.
pub trait TaskFactory: Send + Sync {
    /// The task's id (as in configs, checkpoints and run directories).
    fn id(&self) -> TaskId;

    /// The built-in benchmark whose robot rules this task follows (root joint, motion plane),
    /// when it follows one: evolution takes design bounds and edit planes from it. Default:
    /// the id's benchmark.
    fn family(&self) -> Option<TaskKind> {
        self.id().kind()
    }

    /// A fresh task for the robot in `model` (call [`Task::reset`] before the first step).
    /// A robot the task cannot run is an error that says why.
    fn make(&self, model: Arc<Model>) -> Result<Box<dyn Task>, TaskError>;

    /// A pool of `options.n_envs` tasks for `model`, all reset. The default builds them one by
    /// one with [`TaskFactory::make`]; a factory may share work between them.
    fn pool(&self, model: Arc<Model>, options: &VecEnvOptions) -> Result<VecEnv, TaskError> {
        let tasks = (0..options.n_envs)
            .map(|_| self.make(Arc::clone(&model)))
            .collect::<Result<Vec<_>, _>>()?;
        VecEnv::from_tasks(tasks, options.seed)
    }

    /// The same task with real MuJoCo as its simulator, through the driver process `python`
    /// runs ([`physics::mujoco`]), for checking a trained policy in MuJoCo itself. Returns the
    /// task and the driver, whose episodes are MuJoCo's own account. Default: an error (only
    /// the built-in benchmarks have a MuJoCo twin).
    fn make_in_mujoco(
        &self,
        model: Arc<Model>,
        python: &Path,
    ) -> Result<(Box<dyn Task>, SharedDriver), TaskError> {
        let _ = (model, python);
        Err(TaskError::NoMujocoTwin(self.id().to_string()))
    }
}

/// One of the four paper benchmarks on a backend, with its options.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltinTask {
    /// Which benchmark.
    pub kind: TaskKind,
    /// Simulator backend.
    pub backend: Backend,
    /// Task options (horizon, frame skip, ...) (default: `TaskOptions::default()`).
    pub options: TaskOptions,
}

impl BuiltinTask {
    /// Benchmark `kind` on `backend` with the default options.
    pub fn new(kind: TaskKind, backend: Backend) -> BuiltinTask {
        BuiltinTask {
            kind,
            backend,
            options: TaskOptions::default(),
        }
    }

    /// The same with episodes of `horizon` control steps.
    #[must_use]
    pub fn with_horizon(mut self, horizon: usize) -> BuiltinTask {
        self.options.horizon = horizon;
        self
    }
}

impl TaskFactory for BuiltinTask {
    fn id(&self) -> TaskId {
        TaskId::Builtin(self.kind)
    }

    fn make(&self, model: Arc<Model>) -> Result<Box<dyn Task>, TaskError> {
        crate::make(self.kind, model, self.backend, &self.options)
    }

    /// Shares the prepared world between the environments.
    fn pool(&self, model: Arc<Model>, options: &VecEnvOptions) -> Result<VecEnv, TaskError> {
        VecEnv::new(self.kind, model, self.backend, &self.options, options)
    }

    fn make_in_mujoco(
        &self,
        model: Arc<Model>,
        python: &Path,
    ) -> Result<(Box<dyn Task>, SharedDriver), TaskError> {
        crate::make_in_mujoco(self.kind, model, &self.options, python)
    }
}
