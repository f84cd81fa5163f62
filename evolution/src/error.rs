//! The crate's error type: everything that can stop a run (as opposed to a bad candidate,
//! which is recorded as a rejection and never stops anything).

use std::path::PathBuf;

/// Why the engine, a run directory or a configuration failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvolutionError {
    /// A configuration value is out of range or inconsistent.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A run-directory file is not what this version wrote.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The directory is not a run directory (or does not exist).
    #[error("{path} {reason}")]
    NotARun {
        /// The directory.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// No seed design could be loaded or none survived validation.
    #[error("seed designs: {0}")]
    Seeds(String),
    /// Training the base controller π0 failed.
    #[error("pretraining the base controller failed: {0}")]
    Pretrain(#[from] crate::evaluate::PretrainError),
    /// The run directory already holds a run and neither resume nor overwrite was asked for.
    #[error(
        "{0} already holds a run (state.json exists); use --resume to continue it or choose another --out"
    )]
    RunExists(PathBuf),
    /// A service the operators need gave up during the run (the LLM client after too many
    /// consecutive setup failures); the run stopped at its last checkpoint.
    #[error(
        "{reason}. The run stopped at its checkpoint after generation {generation}; fix the \
         cause, then continue with `morphogen evolve --resume {}`",
        .dir.display()
    )]
    Stopped {
        /// Generations completed at the checkpoint.
        generation: u32,
        /// Why the service stopped.
        reason: String,
        /// The run directory.
        dir: PathBuf,
    },
}

impl EvolutionError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        EvolutionError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias for this crate.
pub type Result<T, E = EvolutionError> = std::result::Result<T, E>;
