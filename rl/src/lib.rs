//! PPO on CPU: an MLP policy for a fixed robot and a morphology-agnostic graph policy,
//! checkpoints, evaluation and fine-tuning. Training and rollouts run hand-written fused
//! kernels over one flat parameter buffer; burn's modules are the reference and the
//! checkpoint format.
//!
//! A graph policy trained briefly on the hopper task's starting robot, evaluated, saved and
//! loaded back:
//!
//! ```
//! use std::sync::Arc;
//! use rl::{Checkpoint, Flow, PolicyKind, PpoConfig, RobotSetup};
//! use tasks::{BuiltinTask, TaskKind};
//!
//! let model = Arc::new(tasks::starting_robot(TaskKind::Hopper)?);
//! let factory = Arc::new(BuiltinTask::new(TaskKind::Hopper, physics::Backend::Articulated));
//! let robot = RobotSetup::new(factory, model.clone());
//! let config = PpoConfig {
//!     num_envs: 2,
//!     num_steps: 128,
//!     num_minibatches: 2,
//!     update_epochs: 2,
//!     hidden_size: 32,
//!     ..PpoConfig::default()
//! };
//! let (policy, report) =
//!     rl::train_new(&robot, PolicyKind::Graph, &config, 1024, 0, &mut |_, _| Ok(Flow::Continue))?;
//! assert!(report.steps >= 1024);
//! let stats = rl::evaluate_robot(&policy, &robot, 2, 2, 0)?;
//! assert_eq!(stats.episodes, 2);
//!
//! let dir = std::env::temp_dir().join(format!("rl-doc-{}", std::process::id()));
//! let hash = mjcf::canonical_hash(&model);
//! Checkpoint::new(policy, hash.clone(), 0).save(&dir)?;
//! let spec = robot.tasks(1)?.remove(0).spec().clone();
//! let back = Checkpoint::load(&dir)?.policy_for(&spec, &hash)?;
//! assert_eq!(rl::evaluate_robot(&back, &robot, 2, 2, 0)?, stats); // deterministic
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod adam;
pub mod arch;
pub mod buffer;
pub mod checkpoint;
pub mod config;
pub mod error;
pub mod evaluate;
pub mod font;
pub mod fused;
pub mod init;
pub mod kernel;
pub mod linalg;
pub mod loss;
pub mod metrics;
pub mod mujoco;
pub mod multi;
pub mod nets;
pub mod normalizer;
pub mod policy;
pub mod ppo;
pub mod reference;
pub mod robot;
pub mod run;
pub mod trainer;

pub use checkpoint::{Checkpoint, CheckpointMeta};
pub use config::{Activation, PolicyKind, PpoConfig};
pub use error::{Result, RlError};
pub use evaluate::{EpisodeResult, EvalStats, evaluate};
pub use policy::{Inference, Policy, PolicyOutput};
pub use robot::{RobotSetup, evaluate_robot, fine_tune, train_new};
pub use run::{RunOptions, RunProgress, RunSummary, Start, TrainDir, train_run};
pub use trainer::{Flow, IterationStats, TrainReport, Trainer};
