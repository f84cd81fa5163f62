//! PPO on CPU: an MLP policy for a fixed robot and a morphology-agnostic graph policy,
//! checkpoints, evaluation and fine-tuning. Training and rollouts run hand-written fused
//! kernels over one flat parameter buffer; burn's modules are the reference and the
//! checkpoint format.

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
