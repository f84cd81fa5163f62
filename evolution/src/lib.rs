//! MorphoGen's evolution engine (paper §4): islands and comprehensive sampling, variation
//! operators (built-in semantic, NGE blind, RGS; LLM operators plug into the same traits),
//! the built-in critic, validation before simulation, two-stage proxy fitness evaluated in
//! parallel and in killable worker processes, and resumable run directories.
//!
//! The pieces, top down:
//! * [`engine::Engine`] runs generations over [`engine::Components`] (all trait objects);
//! * [`config::EvolutionConfig`] is the one configuration struct (`config.json`);
//! * [`population`], [`sampling`], [`migration`]: islands, parent pools, ring migration;
//! * [`operators`] (traits), [`critic`], [`validate`], [`evaluate`] (requests, pool,
//!   subprocess workers);
//! * [`design`] and [`geometry`]: the editable kinematic tree operators work on;
//! * tasks come from a [`tasks::TaskFactory`] (the validator's stability rollout and the PPO
//!   evaluator take the same one);
//! * [`rundir`]: `individuals.jsonl`, `generations.csv`, checkpoints and resume.

#![warn(missing_docs)]

pub mod bounds;
pub mod codec;
pub mod config;
pub mod critic;
pub mod design;
pub mod edits;
pub mod engine;
pub mod error;
pub mod evaluate;
pub mod geometry;
pub mod individual;
pub mod llm_operators;
pub mod migration;
pub mod mjcf_validator;
pub mod operators;
pub mod population;
pub mod progress;
pub mod resume;
pub mod rl_evaluator;
pub mod rng;
pub mod rundir;
pub mod sampling;
pub mod seeds;
pub mod setup;
pub mod stats;
pub mod ted_distance;
pub mod validate;
pub mod variants;

pub use config::{EvolutionConfig, OperatorKind};
pub use engine::{Components, Distance, Engine, ModelSource, SeedDesign};
pub use error::{EvolutionError, Result};
pub use individual::{Individual, IndividualId, Origin};
pub use rundir::{RunData, RunDir};
