//! Simulation of MJCF robots behind one backend-neutral interface.
//!
//! Data flows one way: an immutable [`mjcf::Model`] goes in, a [`Simulator`] (the mutable
//! state) comes out. Two backends: [`articulated`] (ours, the default) and `rapier` (rapier3d
//! multibodies, behind the default-on cargo feature `rapier`). [`crosscheck`] replays MuJoCo
//! reference rollouts through either; [`bench`](mod@bench) measures throughput. The locomotion tasks built
//! on top live in the `tasks` crate.

#![warn(missing_docs)]

pub mod articulated;
pub mod bench;
pub mod crosscheck;
pub mod mujoco;
#[cfg(feature = "rapier")]
pub mod rapier;
pub mod sim;

pub use sim::{Backend, Contact, Energy, SimError, SimOptions, Simulator, build};
