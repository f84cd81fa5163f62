//! Normalised tree edit distance and similarity in [0, 1] ([`Normalized`]).
//!
//! The paper reports a "TED-based similarity" (Table 3) and a normalised "TED (structural
//! diversity)" (Table 4) without defining the normalisation. We use the bound every edit
//! distance respects: deleting all of T1 and inserting all of T2 is always a valid edit script,
//! so `TED(T1, T2) <= B = Σ_{x∈T1} del(x) + Σ_{y∈T2} ins(y)`. Then
//!
//! * normalised distance `δ = TED / B` (0 when B = 0), in [0, 1]; 0 for equal trees, 1 when
//!   nothing can be mapped more cheaply than deleted and re-inserted;
//! * similarity `1 − δ`.
//!
//! With unit costs `B = |T1| + |T2|`. `δ` is symmetric whenever TED is, and it compares
//! across sizes; it is not itself a metric (the bound depends on the pair).

use crate::cost::{CostModel, check};
use crate::error::TedError;
use crate::tree::Tree;

/// A distance together with its normalisation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Normalized {
    /// The tree edit distance.
    pub distance: f64,
    /// The bound `B`: all of T1 deleted plus all of T2 inserted.
    pub bound: f64,
    /// `distance / bound` in [0, 1] (0 when the bound is 0).
    pub normalized: f64,
    /// `1 − normalized`.
    pub similarity: f64,
}

impl Normalized {
    /// Normalises `distance` by `bound` (clamped into [0, 1] against rounding).
    pub fn new(distance: f64, bound: f64) -> Self {
        let normalized = if bound > 0.0 {
            (distance / bound).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Normalized {
            distance,
            bound,
            normalized,
            similarity: 1.0 - normalized,
        }
    }
}

/// The bound `B = Σ del(T1) + Σ ins(T2)`.
pub fn bound<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
) -> Result<f64, TedError> {
    let mut b = 0.0;
    for l in t1.labels() {
        b += check("delete", cost.del(l))?;
    }
    for l in t2.labels() {
        b += check("insert", cost.ins(l))?;
    }
    Ok(b)
}

/// The APTED distance with its normalisation.
///
/// ```
/// let a = ted::parse_bracket("{a{b}{c}}").unwrap();
/// let b = ted::parse_bracket("{a{b}}").unwrap();
/// let n = ted::normalized(&a, &b, &ted::UnitCost).unwrap();
/// assert_eq!(n.distance, 1.0);
/// assert_eq!(n.bound, 5.0);
/// assert!((n.similarity - 0.8).abs() < 1e-12);
/// ```
pub fn normalized<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
) -> Result<Normalized, TedError> {
    let d = crate::apted::apted(t1, t2, cost)?;
    Ok(Normalized::new(d, bound(t1, t2, cost)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_bound_and_clamping() {
        let n = Normalized::new(0.0, 0.0);
        assert_eq!((n.normalized, n.similarity), (0.0, 1.0));
        let n = Normalized::new(5.000000001, 5.0);
        assert_eq!(n.normalized, 1.0);
        assert_eq!(n.similarity, 0.0);
    }
}
