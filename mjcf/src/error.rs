//! Errors of the MJCF loader: each rejection carries the file, line, column and element path of
//! the offending element and says what was expected. Several problems of one file are reported
//! together where the loader can continue past them.

use std::fmt;

/// One problem found in an MJCF file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Diagnostic {
    /// File label (the path given to the loader, or the label passed to [`crate::parse_str`]).
    pub file: String,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// 1-based column in characters (0 when unknown).
    pub column: usize,
    /// Element path such as `worldbody/body[torso]/geom[2]` (names in brackets when the element
    /// has one, otherwise the 0-based index among same-tag siblings); empty for file-level
    /// problems.
    pub path: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        if !self.file.is_empty() {
            if self.line > 0 {
                parts.push(format!("{}:{}:{}", self.file, self.line, self.column));
            } else {
                parts.push(self.file.clone());
            }
        }
        if !self.path.is_empty() {
            parts.push(self.path.clone());
        }
        parts.push(self.message.clone());
        write!(f, "{}", parts.join(": "))
    }
}

/// Why an MJCF file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MjcfError {
    /// The file (or an included file) could not be read.
    #[error("{path}: cannot read file: {source}")]
    Io {
        /// The path that failed.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file was read but is not a valid model of the supported subset (one or more problems,
    /// in document order).
    #[error("{}", render_list(.0))]
    Invalid(Vec<Diagnostic>),
}

fn render_list(list: &[Diagnostic]) -> String {
    let mut out = String::new();
    for (i, d) in list.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&d.to_string());
    }
    if list.is_empty() {
        out.push_str("invalid model");
    }
    out
}

impl MjcfError {
    /// The individual problems (empty for I/O errors).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            MjcfError::Io { .. } => &[],
            MjcfError::Invalid(list) => list,
        }
    }

    /// A one-problem error that is not tied to a place in a file (used by validation of models
    /// built in code).
    pub fn model(path: impl Into<String>, message: impl Into<String>) -> Self {
        MjcfError::Invalid(vec![Diagnostic {
            file: String::new(),
            line: 0,
            column: 0,
            path: path.into(),
            message: message.into(),
        }])
    }
}
