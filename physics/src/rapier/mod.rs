//! The rapier3d backend: one rapier multibody per robot tree, driven in MuJoCo's conventions.
//!
//! * Topology (`plan.rs`): free roots, planar and other hinge/slide root chains, world-attached
//!   and welded bodies.
//! * Joints: generic multibody joints with limits (soft, MuJoCo's `solref` dynamics, see
//!   `limits.rs`), rapier's implicit per-DoF damping and springs, armature on the mass-matrix
//!   diagonal, friction loss; rapier's default 0.1 angular damping is replaced by the model's
//!   values.
//! * Actuators: MuJoCo motors as true generalized forces, applied as equal-and-opposite torque
//!   (hinge) or force (slide, at a common point) pairs on the two links of the joint.
//! * Contacts: MuJoCo filtering, friction (max) and margins (summed, as MuJoCo 4.0.1 does)
//!   through physics hooks (`hooks.rs`); shapes in `shapes.rs`.
//! * Fluid: MuJoCo's inertia-box model (`fluid.rs`) as external forces, recomputed before every
//!   rapier pipeline step.
//! * Integration: each model step (`option timestep`) runs `ceil(timestep / max_step)` rapier
//!   pipeline steps (fresh collision detection each), each split into solver substeps of at
//!   most `max_substep` (rapier's semi-implicit Euler with implicit damping and linearly
//!   implicit Coriolis terms; first order, so the substep length sets the accuracy). See
//!   [`RapierConfig`].
//!
//! rapier computes in f32; states are converted to and from MuJoCo's f64 conventions at the
//! boundary. `docs/fidelity.md` compares the result with MuJoCo.

mod fluid;
mod hooks;
mod limits;
mod math;
mod plan;
mod shapes;
mod simulator;
mod state;
mod world;

use std::sync::Arc;

use mjcf::Model;

use crate::sim::{SimError, SimOptions, Simulator};

pub use simulator::RapierSim;

/// Solver settings of the rapier backend.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RapierConfig {
    /// Longest rapier pipeline step (s): a model step of `timestep` runs
    /// `ceil(timestep / max_step)` pipeline steps, each with fresh collision detection
    /// (default: 0.002).
    pub max_step: f64,
    /// Longest solver substep (s): each pipeline step runs `ceil(step / max_substep)` substeps
    /// (rapier's `num_solver_iterations`; each rebuilds and factorizes the multibody mass
    /// matrix, so cost is linear in it). The default is the longest that keeps the hinge
    /// chains within 1e-3 rad of MuJoCo over the first second (default: 0.00025).
    pub max_substep: f64,
    /// Projected Gauss–Seidel passes per substep (default: 2).
    pub pgs_iterations: usize,
    /// Stabilization passes per substep (rapier's `num_internal_stabilization_iterations`). With
    /// 0, soft constraints (joint limits, contacts) keep the momentum of their spring, as
    /// MuJoCo's soft constraints do; with ≥ 1 their position correction is momentum-free
    /// (default: 0).
    pub stabilization_iterations: usize,
    /// Factor on the natural frequency of joint-limit springs relative to MuJoCo's reference
    /// dynamics `√(d·k)` (see `limits.rs`); the damping ratio is kept (default: 1).
    pub limit_frequency_scale: f64,
    /// Contact constraint natural frequency in Hz; `None` keeps rapier's own (30 Hz, 60 Hz
    /// against fixed bodies) (default: None).
    pub contact_frequency: Option<f64>,
    /// Contact damping ratio used with `contact_frequency` (default: 1).
    pub contact_damping_ratio: f64,
}

impl Default for RapierConfig {
    fn default() -> Self {
        RapierConfig {
            max_step: 0.002,
            max_substep: 0.00025,
            pgs_iterations: 2,
            stabilization_iterations: 0,
            limit_frequency_scale: 1.0,
            contact_frequency: None,
            contact_damping_ratio: 1.0,
        }
    }
}

impl RapierConfig {
    /// Number of rapier pipeline steps per model step of length `timestep`.
    pub fn pipeline_steps(&self, timestep: f64) -> usize {
        if !positive(self.max_step) || !positive(timestep) {
            return 1;
        }
        // A relative slack keeps 0.002 / 0.002 at exactly one step.
        ((timestep / self.max_step) - 1e-9).ceil().max(1.0) as usize
    }

    /// Solver substeps per pipeline step for a model step of length `timestep`.
    pub fn substeps(&self, timestep: f64) -> usize {
        let step = timestep / self.pipeline_steps(timestep) as f64;
        if !positive(self.max_substep) || !positive(step) {
            return 1;
        }
        ((step / self.max_substep) - 1e-9).ceil().clamp(1.0, 1000.0) as usize
    }
}

/// `x > 0` (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Builds a simulation of `model` with this backend and the default [`RapierConfig`].
pub fn build(model: Arc<Model>, options: &SimOptions) -> Result<Box<dyn Simulator>, SimError> {
    build_with(model, options, &RapierConfig::default())
}

/// Builds a simulation of `model` with this backend and explicit solver settings.
pub fn build_with(
    model: Arc<Model>,
    options: &SimOptions,
    config: &RapierConfig,
) -> Result<Box<dyn Simulator>, SimError> {
    Ok(Box::new(RapierSim::new(model, options, config)?))
}

#[cfg(test)]
mod testing;
#[cfg(test)]
mod tests;
