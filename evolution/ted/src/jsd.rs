//! Jensen–Shannon divergence (Lin 1991) of limb-length distributions (paper Appendix E,
//! "JSD (parameter diversity)").
//!
//! **Binning.** Fixed bins, the same for every robot and every run, so values compare across
//! runs: `count` bins of `width` metres starting at 0; a length `x` falls in bin
//! `min(⌊x / width⌋, count − 1)`, so the last bin also holds everything longer
//! ([`Bins::default`]: 30 bins of 5 cm, the last one [1.45 m, ∞)). A robot's distribution is
//! its limb-length histogram divided by its number of limbs.
//!
//! **Divergence.** `JSD(P, Q) = ½ KL(P ‖ M) + ½ KL(Q ‖ M)` with `M = ½ (P + Q)` and base-2
//! logarithms, so it lies in [0, 1]: 0 for equal distributions, 1 for disjoint ones.

use crate::error::DiversityError;

/// Histogram bins for limb lengths.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bins {
    /// Bin width in metres (default: 0.05).
    pub width: f64,
    /// Number of bins; the last is open-ended (default: 30).
    pub count: usize,
}

impl Default for Bins {
    fn default() -> Self {
        Bins {
            width: 0.05,
            count: 30,
        }
    }
}

impl Bins {
    fn check(&self) -> Result<(), DiversityError> {
        if self.count == 0 {
            return Err(DiversityError::InvalidBins(
                "at least one bin is needed".into(),
            ));
        }
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(DiversityError::InvalidBins(format!(
                "width must be > 0, got {}",
                self.width
            )));
        }
        Ok(())
    }

    /// The bin of length `x` (>= 0, finite).
    pub fn index(&self, x: f64) -> usize {
        ((x / self.width).floor() as usize).min(self.count - 1)
    }

    /// The normalised histogram of `lengths`. `robot` (its position in the caller's list)
    /// only labels errors.
    pub fn distribution(&self, lengths: &[f64], robot: usize) -> Result<Vec<f64>, DiversityError> {
        self.check()?;
        if lengths.is_empty() {
            return Err(DiversityError::NoLimbs { index: robot });
        }
        let mut hist = vec![0.0; self.count];
        for &x in lengths {
            if !(x.is_finite() && x >= 0.0) {
                return Err(DiversityError::InvalidLength {
                    index: robot,
                    value: x,
                });
            }
            hist[self.index(x)] += 1.0;
        }
        let n = lengths.len() as f64;
        hist.iter_mut().for_each(|h| *h /= n);
        Ok(hist)
    }
}

/// `JSD(P, Q)` in bits, for two distributions over the same bins (each summing to 1).
///
/// ```
/// assert_eq!(ted::jsd::divergence(&[0.5, 0.5], &[0.5, 0.5]), 0.0);
/// assert_eq!(ted::jsd::divergence(&[1.0, 0.0], &[0.0, 1.0]), 1.0);
/// ```
pub fn divergence(p: &[f64], q: &[f64]) -> f64 {
    let mut total = 0.0;
    for (&a, &b) in p.iter().zip(q) {
        let m = 0.5 * (a + b);
        if a > 0.0 {
            total += 0.5 * a * (a / m).log2();
        }
        if b > 0.0 {
            total += 0.5 * b * (b / m).log2();
        }
    }
    total.clamp(0.0, 1.0)
}

/// JSD between the limb-length distributions of two robots.
pub fn length_jsd(a: &[f64], b: &[f64], bins: &Bins) -> Result<f64, DiversityError> {
    Ok(divergence(
        &bins.distribution(a, 0)?,
        &bins.distribution(b, 1)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_are_fixed_and_the_last_is_open() {
        let b = Bins::default();
        assert_eq!(b.index(0.0), 0);
        assert_eq!(b.index(0.049), 0);
        assert_eq!(b.index(0.05), 1);
        assert_eq!(b.index(1.44), 28);
        assert_eq!(b.index(7.0), 29);
        let d = b.distribution(&[0.1, 0.12, 3.0, 0.4], 0).unwrap();
        assert_eq!(d[2], 0.5);
        assert_eq!(d[8], 0.25);
        assert_eq!(d[29], 0.25);
        assert!((d.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn divergence_properties() {
        let p = [0.2, 0.3, 0.5, 0.0];
        let q = [0.1, 0.0, 0.4, 0.5];
        let d = divergence(&p, &q);
        assert!(d > 0.0 && d < 1.0);
        assert_eq!(d, divergence(&q, &p));
        assert_eq!(divergence(&p, &p), 0.0);
        // one limb of 0.3 m vs one of 0.9 m: disjoint
        assert_eq!(length_jsd(&[0.3], &[0.9], &Bins::default()).unwrap(), 1.0);
        // half the limbs shared: JSD = 1 − ½·log2(… ) computed by hand = 0.3113
        let h = length_jsd(&[0.3, 0.9], &[0.3, 0.3], &Bins::default()).unwrap();
        let want = 0.5 * (0.5 * (0.5f64 / 0.75).log2() + 0.5 * (0.5f64 / 0.25).log2())
            + 0.5 * (1.0f64 / 0.75).log2();
        assert!((h - want).abs() < 1e-12, "{h} vs {want}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let b = Bins::default();
        assert!(matches!(
            b.distribution(&[], 3),
            Err(DiversityError::NoLimbs { index: 3 })
        ));
        assert!(matches!(
            b.distribution(&[f64::NAN], 1),
            Err(DiversityError::InvalidLength { .. })
        ));
        assert!(matches!(
            b.distribution(&[-0.1], 1),
            Err(DiversityError::InvalidLength { .. })
        ));
        let zero = Bins {
            width: 0.0,
            count: 3,
        };
        assert!(matches!(
            zero.distribution(&[0.1], 0),
            Err(DiversityError::InvalidBins(_))
        ));
        let none = Bins {
            width: 0.1,
            count: 0,
        };
        assert!(matches!(
            none.distribution(&[0.1], 0),
            Err(DiversityError::InvalidBins(_))
        ));
    }
}
