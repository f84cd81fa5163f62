//! MJCF (MuJoCo XML) for MorphoGen: parse a robot file into a typed, defaults-resolved
//! [`Model`], view it as a kinematic tree, and write it back canonically.
//!
//! This crate parses and writes; it never simulates (see the `physics` crate).
//!
//! ```no_run
//! let model = mjcf::parse_file("assets/hopper.xml")?;
//! println!("{} bodies, nq = {}", model.nbody(), model.nq);
//! # Ok::<(), mjcf::MjcfError>(())
//! ```

#![warn(missing_docs)]

mod attrs;
mod defaults;
pub mod error;
pub mod inertia;
mod loader;
pub mod math;
pub mod model;
mod writer;
mod xml;

use std::path::Path;

pub use error::{Diagnostic, MjcfError};
pub use model::*;

/// Loads an MJCF file: includes and height-field files resolve relative to its directory.
pub fn parse_file(path: impl AsRef<Path>) -> Result<Model, MjcfError> {
    let path = path.as_ref();
    let text = xml::read_limited(path).map_err(|source| MjcfError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| ".".into());
    parse_str(&text, &dir, &path.display().to_string())
}

/// Loads MJCF text. `base_dir` is where `<include>` and height-field files are looked up;
/// `source_label` names the text in error messages (e.g. its path, or `"<llm output>"`).
pub fn parse_str(
    xml: &str,
    base_dir: impl AsRef<Path>,
    source_label: &str,
) -> Result<Model, MjcfError> {
    let (root, sources) = xml::load_document(xml.to_string(), base_dir.as_ref(), source_label)?;
    loader::compile(&root, &sources)
}
