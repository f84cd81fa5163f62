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

/// Why a candidate was rejected before evaluation (recorded as `invalid: <this>`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ValidationError {
    /// The XML does not parse as MJCF.
    #[error("does not parse: {0}")]
    Parse(String),
    /// It parses but breaks a model rule (e.g. an actuator on no joint).
    #[error("fails validation: {0}")]
    Invalid(String),
    /// It leaves the design bounds.
    #[error("out of bounds: {0}")]
    OutOfBounds(String),
    /// The canonical form written from it does not parse back.
    #[error("canonical form does not parse: {0}")]
    Canonical(String),
    /// The task cannot be built on the robot.
    #[error("the task refuses the robot: {0}")]
    TaskRefuses(String),
    /// The simulation failed when the task was reset.
    #[error("unstable at reset: {0}")]
    UnstableAtReset(String),
    /// The simulation failed during the stability rollout.
    #[error("unstable in the stability rollout (step {step}): {reason}")]
    UnstableAtStep {
        /// The control step that failed.
        step: usize,
        /// The simulator's error.
        reason: String,
    },
    /// Any other reason (a custom validator's own).
    #[error("{0}")]
    Other(String),
}

impl From<String> for ValidationError {
    fn from(reason: String) -> Self {
        ValidationError::Other(reason)
    }
}

impl From<&str> for ValidationError {
    fn from(reason: &str) -> Self {
        ValidationError::Other(reason.to_string())
    }
}

/// Checks candidates.
pub trait Validator: Send + Sync {
    /// Validates one candidate; `Err` says why it is rejected.
    fn validate(&self, xml: &str) -> Result<Validated, ValidationError>;
}

/// Hex SHA-256 of a text (the canonical-hash function for designs).
pub fn sha256_hex(text: &str) -> String {
    mjcf::sha256_hex(text.as_bytes())
}
