//! The backend-neutral simulator interface.
//!
//! A [`Simulator`] owns the mutable state of one simulation (MuJoCo's `mjData`) and shares the
//! immutable [`mjcf::Model`] (MuJoCo's `mjModel`) through an `Arc`. Everything above `physics`
//! (tasks, training, evolution) talks to this trait only and never names a backend type; the
//! backend is chosen once, with [`Backend`], where a simulation is built.
//!
//! State follows MuJoCo's conventions exactly: `qpos` (nq) and `qvel` (nv) in joint order; a free
//! joint is position + quaternion `[w, x, y, z]` and linear velocity (world frame) + angular
//! velocity (body frame); a hinge is its angle (rad) and a slide its displacement (m), both
//! measured so that `qpos = ref` in the model's reference configuration.

use std::fmt;
use std::sync::Arc;

use mjcf::Model;

/// Which simulator implementation to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Our tree-structured articulated-body solver (MuJoCo-style soft constraints).
    Articulated,
    /// rapier3d multibodies (needs the `rapier` cargo feature, on by default).
    Rapier,
}

impl Backend {
    /// All backends this build has, default first.
    #[cfg(feature = "rapier")]
    pub const ALL: [Backend; 2] = [Backend::Articulated, Backend::Rapier];
    /// All backends this build has, default first (built without the `rapier` feature).
    #[cfg(not(feature = "rapier"))]
    pub const ALL: [Backend; 1] = [Backend::Articulated];

    /// The lowercase name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Articulated => "articulated",
            Backend::Rapier => "rapier",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "articulated" => Ok(Backend::Articulated),
            "rapier" => Ok(Backend::Rapier),
            other => Err(format!(
                "unknown backend `{other}` (expected `articulated` or `rapier`)"
            )),
        }
    }
}

/// Why a simulation cannot be built or cannot go on. A bad design yields one of these; it never
/// panics the process.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The model uses something this backend does not simulate.
    #[error("unsupported by the {backend} backend: {what}")]
    Unsupported {
        /// The backend.
        backend: Backend,
        /// What is unsupported (names the element).
        what: String,
    },
    /// The model is unusable for simulation (e.g. a body with zero mass and a joint).
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// A caller passed an array of the wrong size or a non-finite value.
    #[error("bad input: {0}")]
    BadInput(String),
    /// The state became NaN or infinite.
    #[error("unstable simulation at t = {time:.4} s: non-finite {what}")]
    NonFinite {
        /// Simulation time when it was detected (s).
        time: f64,
        /// Which quantity (e.g. `qvel[3] (joint thigh)`).
        what: String,
    },
    /// An outside simulator process (real MuJoCo through its driver, [`crate::mujoco`])
    /// failed or answered something unusable.
    #[error("{0}")]
    External(String),
    /// A velocity exceeded [`SimOptions::max_speed`].
    #[error("unstable simulation at t = {time:.4} s: {what} = {value:.3e} exceeds {limit:.3e}")]
    Runaway {
        /// Simulation time when it was detected (s).
        time: f64,
        /// Which quantity.
        what: String,
        /// Its value.
        value: f64,
        /// The limit it exceeded.
        limit: f64,
    },
}

/// Options common to every backend.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimOptions {
    /// Any |qvel| entry above this is reported as [`SimError::Runaway`] (default: 1e3).
    pub max_speed: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions { max_speed: 1e3 }
    }
}

/// One active contact after the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First geom index.
    pub geom1: usize,
    /// Second geom index.
    pub geom2: usize,
    /// Contact point, world frame (m).
    pub pos: [f64; 3],
    /// Contact normal from geom1 to geom2, world frame.
    pub normal: [f64; 3],
    /// Signed distance (negative = penetration) (m).
    pub dist: f64,
    /// Normal force magnitude (N), 0 if the backend does not report it.
    pub force: f64,
}

/// Potential and kinetic energy (J), as MuJoCo's `data.energy` (kinetic includes armature).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy {
    /// Gravitational plus spring potential energy (J).
    pub potential: f64,
    /// Kinetic energy (J).
    pub kinetic: f64,
}

/// A running simulation of one model.
///
/// Derived quantities (`xpos`, `xquat`, `com`, `energy`) always describe the current
/// `qpos`/`qvel` (like MuJoCo after `mj_forward`), also right after `set_state` and `reset`.
/// Stepping is deterministic: the same model, options, initial state and controls give
/// bit-identical trajectories.
pub trait Simulator: Send {
    /// The model this simulation runs.
    fn model(&self) -> &Arc<Model>;
    /// Which backend this is.
    fn backend(&self) -> Backend;
    /// Simulation time (s).
    fn time(&self) -> f64;
    /// Position coordinates (nq).
    fn qpos(&self) -> &[f64];
    /// Velocities (nv).
    fn qvel(&self) -> &[f64];
    /// Sets the state (time is kept). Errors on wrong lengths or non-finite values.
    fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SimError>;
    /// Back to `qpos0`, zero velocity, time 0.
    fn reset(&mut self);
    /// Advances one time step (`model.option.timestep`) with these controls (nu; clamped to
    /// each actuator's ctrlrange). Errors when the state becomes unstable; the simulation must
    /// then be reset or rebuilt before stepping again.
    fn step(&mut self, ctrl: &[f64]) -> Result<(), SimError>;
    /// World positions of the body frames (nbody, world included at 0) (m).
    fn xpos(&self) -> &[[f64; 3]];
    /// World orientations of the body frames (nbody) `[w, x, y, z]`.
    fn xquat(&self) -> &[[f64; 4]];
    /// Centre of mass of all bodies except the world (m).
    fn com(&self) -> [f64; 3];
    /// Potential and kinetic energy.
    fn energy(&self) -> Energy;
    /// Active contacts after the last step.
    fn contacts(&self) -> &[Contact];
    /// Joint-space force of each actuator in the last step (nu) (N·m or N): gear × MuJoCo's
    /// `actuator_force` (the control clamped to ctrlrange, then to forcerange).
    fn actuator_force(&self) -> &[f64];
}

/// Builds a simulation of `model` with the chosen backend.
pub fn build(
    backend: Backend,
    model: Arc<Model>,
    options: &SimOptions,
) -> Result<Box<dyn Simulator>, SimError> {
    match backend {
        Backend::Articulated => crate::articulated::build(model, options),
        #[cfg(feature = "rapier")]
        Backend::Rapier => crate::rapier::build(model, options),
        #[cfg(not(feature = "rapier"))]
        Backend::Rapier => {
            let _ = (model, options);
            Err(SimError::Unsupported {
                backend,
                what: "this build has no rapier backend (enable the `rapier` cargo feature of morphogen-physics)".into(),
            })
        }
    }
}
