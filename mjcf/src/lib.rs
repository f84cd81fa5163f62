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
pub mod fsio;
pub mod inertia;
mod loader;
pub mod math;
pub mod model;
pub mod source;
pub mod tree;
pub mod validate;
mod writer;
mod xml;

use std::path::Path;

pub use error::{Diagnostic, MjcfError};
pub use model::*;
pub use source::{Location, SourceLocations};
pub use tree::{ElementRef, KinematicTree, Limb, TreeBody, element_path, structure_tree};
pub use validate::{ValidateOptions, validate};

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
    loader::compile(&root, &sources, loader::Reuse::default())
}

/// The canonical XML of a model (see `docs/mjcf.md`, "Writer format"): deterministic, local
/// coordinates, radians, no default classes, passthrough elements kept. For a model `m`
/// produced by the loader, `parse(write(m)) == m` exactly and `write` is idempotent.
pub fn write(model: &Model) -> String {
    writer::write(model)
}

/// A stable identity of a model: the SHA-256 (hex) of its canonical XML. Equal models have
/// equal hashes; the hash does not depend on how the source file was formatted or which
/// default classes it used.
pub fn canonical_hash(model: &Model) -> String {
    sha256_hex(writer::write(model).as_bytes())
}

/// The SHA-256 of `bytes` as 64 lowercase hex digits (the one hash function for designs).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    let digest = sha2::Sha256::digest(bytes);
    let mut hex = String::with_capacity(64);
    for b in digest.iter() {
        hex.push_str(&format!("{b:02x}"));
    }
    hex
}

impl Model {
    /// Recompiles an edited model: writes it canonically and loads the text again, so masses,
    /// inertias, COM frames, `fromto`-derived frames, qpos/dof addresses, `qpos0` and
    /// `nq`/`nv`/`nu` are recomputed with the loader's checks, then runs [`validate()`] with
    /// default options. Height-field data are reused (no files are read).
    ///
    /// Edit rules: body/joint/geom/site/actuator indices and the `children`/`joints`/`geoms`/
    /// `sites` lists must stay consistent (validation reports it otherwise); for a geom whose
    /// `fromto` is `Some`, the `fromto` (with `size[0]`) defines its frame and length, so edit
    /// it, or set it to `None` and edit `pos`/`quat`/`size`.
    pub fn recompile(&self) -> Result<Model, MjcfError> {
        let text = writer::write(self);
        let (root, sources) =
            xml::load_document(text, Path::new("."), &format!("<recompile {}>", self.name))?;
        let m = loader::compile(
            &root,
            &sources,
            loader::Reuse {
                hfields: self.hfields.clone(),
                skip_file_checks: true,
            },
        )?;
        validate(&m, &ValidateOptions::default())?;
        Ok(m)
    }
}
