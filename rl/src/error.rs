//! The error type of the `rl` crate: every way training, evaluation or checkpoint I/O can fail.

use std::path::PathBuf;

use physics::SimError;

/// Why a training, evaluation or checkpoint operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RlError {
    /// A configuration value is out of its valid range.
    #[error("invalid PPO configuration: {0}")]
    BadConfig(String),
    /// The policy does not fit the robot/task it is asked to run on.
    #[error("policy does not fit this robot: {0}")]
    Incompatible(String),
    /// The simulation failed in a way training cannot recover from (e.g. a reset failed).
    #[error("simulation failed: {0}")]
    Sim(#[from] SimError),
    /// The task cannot run this robot, or its options are bad.
    #[error(transparent)]
    Task(#[from] tasks::TaskError),
    /// Every environment kept failing: the design is unusable.
    #[error("simulation unstable: {0}")]
    Unstable(String),
    /// The network produced a non-finite number (diverged training).
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint's metadata is malformed.
    #[error("{}: bad checkpoint metadata: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// A checkpoint's weights could not be written, read or applied.
    #[error("{}: bad checkpoint weights: {message}", path.display())]
    Weights {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The tensor backend reported an error.
    #[error("tensor backend: {0}")]
    Backend(String),
}

/// Shorthand for results of this crate.
pub type Result<T, E = RlError> = std::result::Result<T, E>;
