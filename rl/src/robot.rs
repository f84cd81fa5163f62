//! The entry points the evolution engine and the CLI use: train, fine-tune and evaluate a
//! policy on a robot given as an [`mjcf::Model`] (this crate never reads XML).
//!
//! * π0: [`train_new`] a graph policy on the starting robot;
//! * stage 1 (zero-shot): [`evaluate_robot`] with the parent's policy on the child;
//! * stage 2: [`fine_tune`] a copy of the parent's policy on the child for N steps;
//! * [`Checkpoint`](crate::Checkpoint) saves and loads policies between processes.

use std::sync::Arc;

use mjcf::Model;
use physics::Backend;
use tasks::{BuiltinTask, Task, TaskFactory, TaskId, TaskKind, VecEnv, VecEnvOptions};

use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::evaluate::{EvalStats, evaluate};
use crate::policy::Policy;
use crate::trainer::{Flow, IterationStats, TrainReport, Trainer};

/// Which robot and task a call works on: the robot's compiled model and the factory that
/// builds its task (any [`TaskFactory`]: a built-in benchmark or a program's own task).
#[derive(Clone)]
pub struct RobotSetup {
    /// Builds the task (and its simulator) for the robot.
    pub tasks: Arc<dyn TaskFactory>,
    /// The robot (and world) as compiled MJCF.
    pub model: Arc<Model>,
}

impl std::fmt::Debug for RobotSetup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotSetup")
            .field("task", &self.tasks.id())
            .field("model", &self.model.name)
            .finish()
    }
}

impl RobotSetup {
    /// The robot in `model` on the tasks `tasks` builds.
    pub fn new(tasks: Arc<dyn TaskFactory>, model: Arc<Model>) -> Self {
        RobotSetup { tasks, model }
    }

    /// Built-in benchmark `kind` on `backend` with the default task options.
    pub fn builtin(kind: TaskKind, model: Arc<Model>, backend: Backend) -> Self {
        RobotSetup::new(Arc::new(BuiltinTask::new(kind, backend)), model)
    }

    /// The task's id.
    pub fn task(&self) -> TaskId {
        self.tasks.id()
    }

    /// A pool of `n` environments whose episode seeds derive from `seed`.
    pub fn pool(&self, n: usize, seed: u64) -> Result<VecEnv> {
        self.tasks
            .pool(Arc::clone(&self.model), &VecEnvOptions { n_envs: n, seed })
            .map_err(RlError::from)
    }

    /// `n` independent tasks (for evaluation; at least one).
    pub fn tasks(&self, n: usize) -> Result<Vec<Box<dyn Task>>> {
        (0..n.max(1))
            .map(|_| {
                self.tasks
                    .make(Arc::clone(&self.model))
                    .map_err(RlError::from)
            })
            .collect()
    }
}

/// Seed of the environment pool of a training run with `seed` (kept apart from the seed of
/// the action noise and minibatch order).
pub(crate) fn pool_seed(seed: u64) -> u64 {
    seed.wrapping_mul(0x2545_f491_4f6c_dd1d).wrapping_add(1)
}

/// Trains a fresh policy of `kind` on `robot` for at least `steps` environment steps.
/// `observer` sees every iteration (and may stop the run).
pub fn train_new(
    robot: &RobotSetup,
    kind: PolicyKind,
    config: &PpoConfig,
    steps: u64,
    seed: u64,
    observer: &mut dyn FnMut(&IterationStats, &Policy) -> Result<Flow>,
) -> Result<(Policy, TrainReport)> {
    let env = robot.pool(config.num_envs, pool_seed(seed))?;
    let policy = Policy::new(kind, env.spec(), config, seed)?;
    let mut trainer = Trainer::new(policy, env, config.clone(), seed)?;
    let report = trainer.train(steps, observer)?;
    Ok((trainer.into_policy(), report))
}

/// Continues training a copy of `policy` on `robot` (re-bound to its tree: the paper's stage
/// 2). The original is untouched. Errors if the policy cannot drive this robot (an MLP trained
/// on another robot).
pub fn fine_tune(
    policy: &Policy,
    robot: &RobotSetup,
    config: &PpoConfig,
    steps: u64,
    seed: u64,
    observer: &mut dyn FnMut(&IterationStats, &Policy) -> Result<Flow>,
) -> Result<(Policy, TrainReport)> {
    let env = robot.pool(config.num_envs, pool_seed(seed))?;
    let bound = policy.rebind(env.spec())?;
    let mut trainer = Trainer::new(bound, env, config.clone(), seed)?;
    let report = trainer.train(steps, observer)?;
    Ok((trainer.into_policy(), report))
}

/// Evaluates `policy` zero-shot on `robot` (re-bound to its tree) with deterministic actions:
/// `episodes` episodes over up to `parallel` environments (the paper's stage 1).
pub fn evaluate_robot(
    policy: &Policy,
    robot: &RobotSetup,
    episodes: usize,
    parallel: usize,
    seed: u64,
) -> Result<EvalStats> {
    let mut tasks = robot.tasks(parallel.clamp(1, episodes.max(1)))?;
    let bound = policy.rebind(tasks[0].spec())?;
    evaluate(&bound, &mut tasks, episodes, seed)
}
