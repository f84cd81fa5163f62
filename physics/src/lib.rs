//! Simulation of MJCF robots behind one backend-neutral interface, and the locomotion tasks.
//!
//! Data flows one way: an immutable [`mjcf::Model`] goes in, a [`Simulator`] (the mutable
//! state) comes out; tasks wrap a simulator and nothing here reaches back into XML.

#![warn(missing_docs)]

pub mod articulated;
pub mod bench;
pub mod crosscheck;
pub mod mujoco;
pub mod rapier;
pub mod sim;
pub mod task;
pub mod tasks;

pub use sim::{Backend, Contact, Energy, SimError, SimOptions, Simulator, build};
pub use task::{
    EnvSpec, GraphSpec, MAX_ACTUATORS_PER_NODE, Observation, StepInfo, Task, TaskKind, Transition,
};
