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
//!
//! One generation on the hopper task from its starting robot, with the built-in components and
//! tiny training budgets (evaluated in this process):
//!
//! ```
//! use evolution::progress::NoProgress;
//! use evolution::{Engine, EvolutionConfig, SeedDesign, setup};
//! use tasks::TaskKind;
//!
//! let mut config = EvolutionConfig {
//!     task: TaskKind::Hopper.into(),
//!     islands: 1,
//!     island_size: 2,
//!     generations: 1,
//!     offspring: 1,
//!     ..Default::default()
//! };
//! config.fitness.pretrain_steps = 512;
//! config.fitness.finetune_steps = 256;
//! config.fitness.episodes = 1;
//! config.fitness.horizon = 100;
//! config.fitness.ppo.num_envs = 2;
//! config.fitness.ppo.num_steps = 128;
//! config.fitness.ppo.update_epochs = 2;
//! config.evaluation.subprocess = false;
//! let parts = setup::components(&config, setup::evaluator(&config, None)?)?;
//!
//! let dir = std::env::temp_dir().join(format!("evolution-doc-{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let mut engine = Engine::create(config, &dir, parts)?;
//! let seeds = [SeedDesign {
//!     name: "hopper.xml".into(),
//!     xml: tasks::starting_robot_xml(TaskKind::Hopper).into(),
//! }];
//! let state = engine.run(&seeds, &NoProgress)?.clone();
//! assert_eq!(state.generation, 1);
//! let candidates = engine.dir().read_individuals()?;
//! assert!(candidates.len() >= 2, "the seed and at least one child");
//! assert!(state.best.is_some_and(|b| b.fitness.is_some()));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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
