//! The four locomotion benchmarks (hopper, ant, swimmer, gap crosser) for any robot, the
//! observation and action layout policies are built on, and the vectorized pool PPO samples
//! from. Tasks wrap a [`physics::Simulator`]; nothing here reads XML text.
//!
//! Entry points: a [`TaskFactory`] builds the [`Task`] for a robot ([`BuiltinTask`] for the
//! four benchmarks, or [`make`] directly); [`VecEnv`] steps N of them in parallel. The
//! interface is in [`spec`] ([`Task`], [`EnvSpec`], [`GraphSpec`], [`Observation`]) and [`id`]
//! ([`TaskKind`], [`TaskId`]). Each benchmark is a small definition module
//! ([`hopper`], [`ant`], [`swimmer`], [`gap`]: the task's own numbers, from Transform2Act); the
//! shared machinery is split by concern: [`robot`] (which robots a task accepts and their graph
//! layout), [`terrain`] (the world and the gap terrain), [`observation`], [`reward`],
//! [`termination`], [`reset`], [`env`](mod@env) (the one `Task` implementation), [`starting`]
//! (the starting robots) and [`trajectory`] (recorded rollouts). `docs/tasks.md` describes
//! every rule and feature.
//!
//! The hopper task's starting robot with its motors off, one episode:
//!
//! ```
//! use std::sync::Arc;
//! use tasks::{BuiltinTask, TaskFactory, TaskKind};
//!
//! let robot = Arc::new(tasks::starting_robot(TaskKind::Hopper)?);
//! let factory = BuiltinTask::new(TaskKind::Hopper, physics::Backend::Articulated);
//! let mut task = factory.make(robot)?;
//! task.reset(7)?;
//! let zero = vec![0.0; task.spec().action_dim];
//! let (mut ret, mut steps) = (0.0, 0);
//! loop {
//!     let t = task.step(&zero)?;
//!     (ret, steps) = (ret + t.reward, steps + 1);
//!     if t.terminated || t.truncated {
//!         break;
//!     }
//! }
//! // an unpowered hopper falls over long before the 1000-step horizon
//! assert!(steps < task.spec().horizon, "{steps} steps, return {ret:.1}");
//! assert_eq!(task.observation().flat.len(), task.spec().flat_dim);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

use std::sync::Arc;

use mjcf::Model;

use observation::{ObsLayout, RootBlock};
use physics::mujoco::{DriverTask, MujocoDriver, MujocoSim, SharedDriver};
use physics::{Backend, SimError};

pub mod ant;
pub mod env;
pub mod factory;
pub mod gap;
pub mod geometry;
pub mod hopper;
pub mod id;
pub mod observation;
pub mod options;
pub mod reset;
pub mod reward;
pub mod robot;
pub mod spec;
pub mod starting;
pub mod swimmer;
pub mod termination;
pub mod terrain;
pub mod trajectory;
pub mod vec_env;

pub use env::{LocomotionTask, Setup};
pub use factory::{BuiltinTask, TaskFactory};
pub use id::{ParseTaskError, TaskId, TaskKind};
pub use options::{HeightBounds, TaskOptions, TaskParams, WorldPhysics};
pub use robot::RootKind;
pub use spec::{
    EnvSpec, GraphSpec, MAX_ACTUATORS_PER_NODE, Observation, StepInfo, Task, Transition,
};
pub use starting::{starting_robot, starting_robot_path, starting_robot_xml};
pub use terrain::{GapTerrain, WorldKind};
pub use trajectory::{Controller, Trajectory};
pub use vec_env::{EpisodeStats, VecEnv, VecEnvOptions};

/// Why a task cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The robot does not fit the task (wrong root, unsupported joints, no actuators, ...).
    #[error("the {task} task cannot run this robot: {reason}")]
    UnsupportedRobot {
        /// The task.
        task: TaskKind,
        /// What is wrong, naming the body or joint.
        reason: String,
    },
    /// The options are unusable.
    #[error("bad task options: {0}")]
    BadOptions(String),
    /// The simulator refused the model or failed while placing the robot.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The task has no MuJoCo twin (only the built-in benchmarks do).
    #[error("the task `{0}` cannot run in MuJoCo (only the built-in benchmarks can)")]
    NoMujocoTwin(String),
}

/// A task's own values; one constant per task module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskDef {
    /// The root the task requires.
    pub root: RootKind,
    /// The world it runs in.
    pub world: WorldKind,
    /// Reset noise half-width.
    pub reset_noise: f64,
    /// Alive bonus per step.
    pub alive_bonus: f64,
    /// Control-cost weight.
    pub ctrl_cost_weight: f64,
    /// Healthy root-height range.
    pub height_bounds: Option<HeightBounds>,
    /// Largest healthy tilt (degrees).
    pub max_tilt_deg: Option<f64>,
    /// Lift the robot clear of the ground at reset.
    pub lift_until_clear: bool,
    /// Free root placed this far above touching the ground at reset.
    pub reset_clearance: Option<f64>,
    /// Gap phase period.
    pub phase_period: Option<f64>,
    /// World physics.
    pub physics: WorldPhysics,
}

/// The definition of `kind`.
pub fn definition(kind: TaskKind) -> &'static TaskDef {
    match kind {
        TaskKind::Hopper => &hopper::DEF,
        TaskKind::Ant => &ant::DEF,
        TaskKind::Swimmer => &swimmer::DEF,
        TaskKind::Gap => &gap::DEF,
    }
}

/// [`ObsLayout::std_floor`] of task `kind`'s node features (`node_dim` wide: the gap phase is
/// included when the task observes it), or `None` when `node_dim` is not one of the task's
/// layouts.
pub fn node_std_floor(kind: TaskKind, node_dim: usize) -> Option<Vec<f64>> {
    let root = match definition(kind).root {
        RootKind::PlanarXZ => RootBlock::PlanarXZ,
        RootKind::PlanarXY => RootBlock::PlanarXY,
        RootKind::Free => RootBlock::Free,
    };
    [false, true]
        .into_iter()
        .map(|phase| ObsLayout { root, phase })
        .find(|l| l.node_dim() == node_dim)
        .map(|l| l.std_floor())
}

/// Builds task `kind` for the robot in `model` on `backend`. The model is copied into the task's
/// world (see [`TaskOptions::task_physics`] and `docs/tasks.md`); the robot is checked (a robot
/// the task cannot run is [`TaskError::UnsupportedRobot`] with the reason). Call
/// [`Task::reset`] before the first step.
pub fn make(
    kind: TaskKind,
    model: Arc<Model>,
    backend: Backend,
    options: &TaskOptions,
) -> Result<Box<dyn Task>, TaskError> {
    let (setup, sim) = Setup::new(kind, model, backend, options)?;
    Ok(Box::new(LocomotionTask::new(setup, sim)))
}

/// Task `kind` for the robot in `model` with real MuJoCo as its simulator (through the driver
/// process `python` runs, [`physics::mujoco`]): the same world, placement, observations, reward
/// and termination as [`make`], computed from MuJoCo's states. Returns the task and the
/// driver, whose [`MujocoDriver::episodes`] are MuJoCo's own account of the episodes run.
pub fn make_in_mujoco(
    kind: TaskKind,
    model: Arc<Model>,
    options: &TaskOptions,
    python: &std::path::Path,
) -> Result<(Box<dyn Task>, SharedDriver), TaskError> {
    let (setup, mirror) = Setup::new(kind, model, Backend::Articulated, options)?;
    let driver_task = DriverTask {
        root_body: setup.robot.root_body,
        frame_skip: setup.params.frame_skip,
        control_dt: setup.control_dt,
        alive_bonus: setup.params.alive_bonus,
        ctrl_cost_weight: setup.params.ctrl_cost_weight,
    };
    let driver = Arc::new(std::sync::Mutex::new(MujocoDriver::spawn(
        python,
        &setup.model,
        &driver_task,
    )?));
    let sim = MujocoSim::new(Arc::clone(&driver), mirror);
    Ok((Box::new(LocomotionTask::new(setup, Box::new(sim))), driver))
}
