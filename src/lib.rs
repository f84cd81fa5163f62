//! MorphoGen-rs: the library crates under one roof, for users who embed the whole pipeline.
//!
//! XML → [`mjcf`] model → [`physics`] simulator → [`tasks`] task → [`rl`] trainer → [`evolution`].
//! [`lab`] runs experiments and final evaluations over them, [`report`] renders run directories,
//! [`assets`] holds the built-in seed designs.
//!
//! Every stage from a Rust program (the README's "Use as a library" section is this example,
//! which `tests/readme_library.rs` keeps identical):
//!
//! ```
//! use std::sync::Arc;
//! use morphogen::{evolution, mjcf, physics, rl, tasks};
//! use physics::Simulator;
//! use tasks::{BuiltinTask, TaskKind};
//!
//! // parse → simulate: a built-in seed design (`mjcf::parse_file("my_robot.xml")` reads a file)
//! let seeds = morphogen::assets::builtin_seeds(TaskKind::Hopper);
//! let model = Arc::new(mjcf::parse_str(&seeds[0].xml, ".", &seeds[0].name)?);
//! let mut sim = physics::build(physics::Backend::Articulated, model.clone(), &Default::default())?;
//! sim.step(&vec![0.0; model.nu])?;
//! // train a graph policy on the hopper task (a tiny budget), evaluate it
//! let factory = Arc::new(BuiltinTask::new(TaskKind::Hopper, physics::Backend::Articulated));
//! let robot = rl::RobotSetup::new(factory, model);
//! let ppo = rl::PpoConfig { num_envs: 2, num_steps: 128, update_epochs: 2, ..Default::default() };
//! let (policy, _) = rl::train_new(&robot, rl::PolicyKind::Graph, &ppo, 1024, 0,
//!                                 &mut |_, _| Ok(rl::Flow::Continue))?;
//! let stats = rl::evaluate_robot(&policy, &robot, 2, 2, 0)?;
//! // evolve two seed designs for one generation (tiny budgets, evaluated in this process)
//! let config: evolution::EvolutionConfig = serde_json::from_str(r#"{"task": "hopper",
//!   "islands": 1, "island_size": 2, "generations": 1, "offspring": 1,
//!   "fitness": {"pretrain_steps": 512, "finetune_steps": 256, "episodes": 1, "horizon": 100,
//!               "ppo": {"num_envs": 2, "num_steps": 128, "update_epochs": 2}},
//!   "evaluation": {"subprocess": false}}"#)?;
//! let parts = evolution::setup::components(&config, evolution::setup::evaluator(&config, None)?)?;
//! let dir = std::env::temp_dir().join(format!("morphogen-library-{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! let mut engine = evolution::Engine::create(config, &dir, parts)?;
//! let state = engine.run(&seeds[..2], &evolution::progress::NoProgress)?;
//! println!("return {:.1}; best fitness {:?}", stats.return_mean, state.best.as_ref().map(|b| b.fitness));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use evolution;
pub use lab;
pub use llm;
pub use mjcf;
pub use physics;
pub use report;
pub use rl;
pub use tasks;

pub mod assets;
pub use ted;
