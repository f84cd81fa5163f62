//! The one error type of the results layer: every failure names the file or design it is about.

use std::path::{Path, PathBuf};

/// Result alias of this crate.
pub type Result<T, E = ReportError> = std::result::Result<T, E>;

/// What went wrong while reading a run, plotting or writing a page.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file is not what it should be (bad JSON, bad CSV row, wrong format tag).
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line when known.
        message: String,
    },
    /// The directory is not a run directory, or the run has nothing to work on.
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
    /// A run directory could not be read.
    #[error(transparent)]
    Evolution(#[from] evolution::EvolutionError),
    /// Drawing a picture failed.
    #[error("drawing {path}: {message}")]
    Plot {
        /// The picture.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A configuration value is unusable.
    #[error("bad configuration: {0}")]
    Config(String),
}

impl ReportError {
    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// A format error in `path`.
    pub fn format(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        ReportError::Format {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }
}

/// Reads a file to a string.
pub(crate) fn read_to_string(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))
}

/// Writes a file, creating its directory.
pub fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    }
    std::fs::write(path, bytes).map_err(|e| ReportError::io(path, e))
}

/// Creates a directory and its parents.
pub fn create_dir(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(|e| ReportError::io(path, e))
}
