//! The one error type of the orchestration layer: every failure names the run, file or design
//! it is about.

use std::path::{Path, PathBuf};

/// Result alias of this crate.
pub type Result<T, E = LabError> = std::result::Result<T, E>;

/// What went wrong while selecting, training, evolving or writing results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The run has nothing to work on, or holds another run than expected.
    #[error("{0}")]
    BadRun(String),
    /// A design does not parse or cannot run the task.
    #[error("design {design}: {message}")]
    Design {
        /// The design's label.
        design: String,
        /// Why.
        message: String,
    },
    /// Training or evaluating a controller failed.
    #[error("training {design}, seed {seed}: {source}")]
    Train {
        /// The design's label.
        design: String,
        /// The training seed.
        seed: u64,
        /// The cause.
        source: rl::RlError,
    },
    /// The evolution engine or a run directory failed.
    #[error(transparent)]
    Evolution(#[from] evolution::EvolutionError),
    /// Rendering results failed.
    #[error(transparent)]
    Report(#[from] report::ReportError),
    /// A configuration value is unusable.
    #[error("bad configuration: {0}")]
    Config(String),
}

impl LabError {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        LabError::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }
}
