//! The canonical MJCF writer (see [`crate::write`]).

/// Shortest text that parses back to exactly `x` (Rust's round-trip `Display`), with `-0`
/// written as `0`.
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    format!("{x}")
}
