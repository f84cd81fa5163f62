//! Designs as text and back, in one place: parsing (with the loader's diagnostics as the
//! rejection reason), the canonical writer, the canonical hash and the structure-tree text.
//! Everything here delegates to the `mjcf` crate.

use mjcf::Model;

/// Parses MJCF text (no file access: designs are self-contained).
pub fn parse(xml: &str) -> Result<Model, String> {
    mjcf::parse_str(xml, ".", "<design>").map_err(|e| e.to_string())
}

/// The canonical XML of a model.
pub fn write(model: &Model) -> String {
    mjcf::write(model)
}

/// The canonical hash of a model (SHA-256 of its canonical XML).
pub fn hash(model: &Model) -> String {
    mjcf::canonical_hash(model)
}

/// The structure-tree text shown in prompts and logs.
pub fn structure_tree(model: &Model) -> String {
    mjcf::tree::structure_tree(model)
}

/// Recompiles an edited model (masses, inertias, addresses) through the writer and loader,
/// with the loader's structural validation and the rules for designs (every hinge/slide below
/// the root has a motor).
pub fn recompile(model: &Model) -> Result<Model, String> {
    let m = model.recompile().map_err(|e| e.to_string())?;
    mjcf::validate(&m, &mjcf::ValidateOptions::design()).map_err(|e| e.to_string())?;
    Ok(m)
}
