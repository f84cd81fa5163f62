//! The task interface: a locomotion benchmark wrapped around a [`physics::Simulator`].
//!
//! A task owns frame skip, reward, termination, reset noise and observations. It must work for
//! any valid robot, not only its starting robot: evolution hands it designs with other body
//! counts, limbs and roots. Observations come in two forms from one source:
//!
//! * a per-body **graph** observation ([`EnvSpec::graph`]): one row of `node_dim` features per
//!   body (the world body excluded), with `node_dim` fixed per task kind, so one set of graph
//!   policy weights fits every morphology;
//! * a **flat** vector of `flat_dim` features for a plain MLP on a fixed robot.
//!
//! Actions are one `f32` per actuator, in actuator order (the policy's Gaussian mean lives in
//! ctrl units; the simulator clamps to ctrlrange).

use physics::{SimError, Simulator};

use crate::id::TaskId;

/// The kinematic graph the graph observation is laid out on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GraphSpec {
    /// Number of nodes = bodies except the world body, in model body order.
    pub n_nodes: usize,
    /// Features per node (fixed for a task kind, whatever the robot).
    pub node_dim: usize,
    /// Parent node of each node (`None` for nodes attached to the world).
    pub parent: Vec<Option<usize>>,
    /// Depth of each node (roots 0).
    pub depth: Vec<usize>,
    /// Maximum number of actuators on one node (the width of a per-node action head);
    /// at most [`MAX_ACTUATORS_PER_NODE`].
    pub max_actuators_per_node: usize,
    /// For each actuator: (node, slot) it is read from in a per-node action head.
    pub actuator_slot: Vec<(usize, usize)>,
}

/// The widest per-node action head any robot may need (a body with more actuated joints is an
/// error for the graph policy).
pub const MAX_ACTUATORS_PER_NODE: usize = 3;

/// What a policy sees and does for one robot on one task.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSpec {
    /// The task.
    pub task: TaskId,
    /// Graph layout.
    pub graph: GraphSpec,
    /// Width of the flat observation.
    pub flat_dim: usize,
    /// Number of actions (= actuators, nu).
    pub action_dim: usize,
    /// Control steps per episode before truncation (default 1000).
    pub horizon: usize,
    /// Seconds of simulated time per control step (timestep × frame skip).
    pub control_dt: f64,
}

/// One observation, both forms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observation {
    /// Row-major `n_nodes × node_dim` graph features.
    pub nodes: Vec<f32>,
    /// `flat_dim` features.
    pub flat: Vec<f32>,
}

/// Reward terms and progress, reported with every step.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepInfo {
    /// Forward-velocity term of the reward.
    pub forward_reward: f64,
    /// Alive bonus paid this step.
    pub alive_bonus: f64,
    /// Control cost subtracted this step (≥ 0).
    pub ctrl_cost: f64,
    /// Euclidean distance of the root body from where the episode started, in the ground
    /// plane (m), in any direction (diagnostics; falling and going backwards count).
    pub distance: f64,
    /// Signed displacement of the root body along the task's forward direction
    /// ([`TaskId::forward`]) since the episode started (m). This is the score everywhere —
    /// proxy fitness, final evaluation, reports and viewer: falling forward earns at most a
    /// body length, going backwards is negative.
    pub forward_displacement: f64,
    /// Control steps survived so far in this episode.
    pub steps: usize,
}

/// The outcome of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Reward for this step.
    pub reward: f64,
    /// The episode ended by a termination condition (fell, flipped, left the terrain).
    pub terminated: bool,
    /// The episode ended by the horizon.
    pub truncated: bool,
    /// Reward terms and progress.
    pub info: StepInfo,
}

/// A locomotion task on one robot.
pub trait Task: Send {
    /// Layout of observations and actions (constant for the task's lifetime).
    fn spec(&self) -> &EnvSpec;
    /// Starts a new episode with reset noise drawn from `seed`.
    fn reset(&mut self, seed: u64) -> Result<(), SimError>;
    /// The observation of the current state.
    fn observation(&self) -> &Observation;
    /// Applies `action` (action_dim) for one control step (frame skip physics steps).
    /// An unstable simulation is an error; the episode must then be reset.
    fn step(&mut self, action: &[f32]) -> Result<Transition, SimError>;
    /// The simulation underneath (read-only: for statistics, rollouts and pictures).
    fn sim(&self) -> &dyn Simulator;
}
