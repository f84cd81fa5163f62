//! The validation interface: every candidate is checked before it costs simulation time.
//! [`Validator`] turns raw XML into its canonical form, hash and structure tree, or explains
//! why it is rejected. The MJCF implementation is [`crate::mjcf_validator::MjcfValidator`].

/// A candidate that passed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Validated {
    /// Canonical XML (stored as the genotype).
    pub xml: String,
    /// Hash of the canonical XML (dedupe and fitness-cache key).
    pub hash: String,
    /// Structure tree text.
    pub tree: String,
}

/// Checks candidates.
pub trait Validator: Send + Sync {
    /// Validates one candidate; `Err` carries the rejection reason.
    fn validate(&self, xml: &str) -> Result<Validated, String>;
}

/// Hex SHA-256 of a text (the canonical-hash function for designs).
pub fn sha256_hex(text: &str) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}
