//! Cost models: what deleting, inserting and renaming a node costs ([`CostModel`]), with the
//! unit model ([`UnitCost`]), fixed per-operation costs ([`PerOpCost`]) and closures
//! ([`FnCost`]).
//!
//! Every cost must be finite and `>= 0` (the algorithms report anything else as
//! [`TedError::InvalidCost`](crate::TedError::InvalidCost)); `ren(a, a)` should be 0. The
//! distance is symmetric when `del == ins` and `ren` is symmetric, and it is a metric when,
//! in addition, the costs form a metric on labels plus the empty label (`ren(a, c) <=
//! ren(a, b) + ren(b, c)`, `ren(a, b) <= del(a) + ins(b)`, `del(a) <= ren(a, b) + del(b)`).
//! `ren` runs in the innermost loops: keep it cheap.

/// The costs of the three edit operations on labels of type `L`.
pub trait CostModel<L: ?Sized> {
    /// Cost of deleting a node labelled `a` from the first tree.
    fn del(&self, a: &L) -> f64;
    /// Cost of inserting a node labelled `b` of the second tree.
    fn ins(&self, b: &L) -> f64;
    /// Cost of renaming `a` (first tree) to `b` (second tree); 0 when they are equal.
    fn ren(&self, a: &L, b: &L) -> f64;
}

impl<L: ?Sized, C: CostModel<L> + ?Sized> CostModel<L> for &C {
    fn del(&self, a: &L) -> f64 {
        (**self).del(a)
    }
    fn ins(&self, b: &L) -> f64 {
        (**self).ins(b)
    }
    fn ren(&self, a: &L, b: &L) -> f64 {
        (**self).ren(a, b)
    }
}

/// Unit costs: delete 1, insert 1, rename 1 when the labels differ (by `==`), else 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UnitCost;

impl<L: PartialEq + ?Sized> CostModel<L> for UnitCost {
    #[inline]
    fn del(&self, _: &L) -> f64 {
        1.0
    }
    #[inline]
    fn ins(&self, _: &L) -> f64 {
        1.0
    }
    #[inline]
    fn ren(&self, a: &L, b: &L) -> f64 {
        if a == b { 0.0 } else { 1.0 }
    }
}

/// Fixed costs per operation; renaming equal labels (by `==`) costs 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerOpCost {
    /// Cost of a deletion (default: 1).
    pub del: f64,
    /// Cost of an insertion (default: 1).
    pub ins: f64,
    /// Cost of renaming to a different label (default: 1).
    pub ren: f64,
}

impl Default for PerOpCost {
    fn default() -> Self {
        PerOpCost {
            del: 1.0,
            ins: 1.0,
            ren: 1.0,
        }
    }
}

impl<L: PartialEq + ?Sized> CostModel<L> for PerOpCost {
    #[inline]
    fn del(&self, _: &L) -> f64 {
        self.del
    }
    #[inline]
    fn ins(&self, _: &L) -> f64 {
        self.ins
    }
    #[inline]
    fn ren(&self, a: &L, b: &L) -> f64 {
        if a == b { 0.0 } else { self.ren }
    }
}

/// A cost model from three closures.
///
/// ```
/// use ted::{FnCost, Tree};
/// let cost = FnCost::new(|_: &u32| 2.0, |_: &u32| 2.0, |a: &u32, b: &u32| a.abs_diff(*b) as f64);
/// let d = ted::distance(&Tree::leaf(3u32), &Tree::leaf(5u32), &cost).unwrap();
/// assert_eq!(d, 2.0);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FnCost<D, I, R> {
    del: D,
    ins: I,
    ren: R,
}

impl<D, I, R> FnCost<D, I, R> {
    /// Wraps the three cost functions.
    pub fn new(del: D, ins: I, ren: R) -> Self {
        FnCost { del, ins, ren }
    }
}

impl<L: ?Sized, D, I, R> CostModel<L> for FnCost<D, I, R>
where
    D: Fn(&L) -> f64,
    I: Fn(&L) -> f64,
    R: Fn(&L, &L) -> f64,
{
    #[inline]
    fn del(&self, a: &L) -> f64 {
        (self.del)(a)
    }
    #[inline]
    fn ins(&self, b: &L) -> f64 {
        (self.ins)(b)
    }
    #[inline]
    fn ren(&self, a: &L, b: &L) -> f64 {
        (self.ren)(a, b)
    }
}

/// Whether `c` is an acceptable cost.
#[inline]
pub(crate) fn valid(c: f64) -> bool {
    c.is_finite() && c >= 0.0
}

/// Checks a cost, naming the operation in the error.
#[inline]
pub(crate) fn check(op: &'static str, value: f64) -> Result<f64, crate::TedError> {
    if valid(value) {
        Ok(value)
    } else {
        Err(crate::TedError::InvalidCost { op, value })
    }
}
