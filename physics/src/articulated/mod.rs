//! The articulated backend: a reduced-coordinate, tree-structured rigid-body simulator written
//! for kinematic trees, following MuJoCo's formulation wherever it changes the numbers
//! (state layout, com-based spatial algebra, composite-rigid-body mass matrix with a
//! tree-sparse `LᵀDL` factorisation, RNE bias forces, soft constraints with `solref`/`solimp`,
//! pyramidal friction cones, the primal Newton solver, the inertia-box fluid model, Euler with
//! implicit damping and RK4). `docs/physics.md` describes the formulation and where it
//! differs from MuJoCo.
//!
//! Modules: `spatial` (small vector algebra), `layout` (the compiled model), `data`
//! (per-simulation arrays), `kinematics`, `mass_matrix` (CRBA + sparse factorisation),
//! `forces` (RNE, passive, motors, energy), `fluid`, `collision`, `constraint`,
//! `solver`, `integrator` and `engine` (the [`Simulator`] implementation).

// The numeric kernels below index several parallel arrays (rows, DoFs, bodies) with one loop
// variable; iterator chains would obscure them, so this lint is off for the backend.
#![allow(clippy::needless_range_loop)]

mod collision;
mod constraint;
mod data;
mod engine;
mod fluid;
mod forces;
mod integrator;
mod kinematics;
mod layout;
mod mass_matrix;
mod solver;
mod spatial;
mod tree;

use std::sync::Arc;

use mjcf::Model;

pub use engine::{ArticulatedSim, LinearAlgebra, TREE_MIN_NV};

use crate::sim::{SimError, SimOptions, Simulator};

/// Builds a simulation of `model` with this backend.
pub fn build(model: Arc<Model>, options: &SimOptions) -> Result<Box<dyn Simulator>, SimError> {
    Ok(Box::new(ArticulatedSim::new(model, options)?))
}
