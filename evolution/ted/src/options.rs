//! Limits for the distance computations ([`TedOptions`]).

/// Options for the distance algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TedOptions {
    /// Largest number of `f64`-sized table cells a computation may allocate; above it the
    /// computation returns [`TedError::TooLarge`](crate::TedError::TooLarge) instead of
    /// exhausting memory. APTED needs about 1.5·n·m cells, Zhang–Shasha 2·n·m
    /// (default: 2²⁷ ≈ 134 M cells ≈ 1 GiB).
    pub max_cells: usize,
}

impl Default for TedOptions {
    fn default() -> Self {
        TedOptions { max_cells: 1 << 27 }
    }
}
