//! When an episode ends early: the root height leaves its healthy range or the root tilts too
//! far (T2A: `min_height < h < max_height and |angle| < max_angle`, strict inequalities).

/// Resolved healthy ranges.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Health {
    /// `(min, max)` root height above the ground reference (m), exclusive.
    pub height: Option<(f64, f64)>,
    /// Largest tilt (rad), exclusive.
    pub max_tilt: Option<f64>,
}

impl Health {
    /// Whether a state with this root height and tilt is healthy. Non-finite values never are.
    pub fn is_healthy(&self, height: f64, tilt: f64) -> bool {
        if !height.is_finite() || !tilt.is_finite() {
            return false;
        }
        let h_ok = self
            .height
            .is_none_or(|(lo, hi)| lo < height && height < hi);
        let t_ok = self.max_tilt.is_none_or(|m| tilt.abs() < m);
        h_ok && t_ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t2a_hopper_bounds_are_strict() {
        let h = Health {
            height: Some((0.7, 2.0)),
            max_tilt: Some(20f64.to_radians()),
        };
        assert!(h.is_healthy(1.25, 0.0));
        assert!(!h.is_healthy(0.7, 0.0));
        assert!(h.is_healthy(0.7001, 0.0));
        assert!(!h.is_healthy(2.0, 0.0));
        assert!(h.is_healthy(1.0, 19.9f64.to_radians()));
        assert!(h.is_healthy(1.0, -19.9f64.to_radians()));
        assert!(!h.is_healthy(1.0, 20.0f64.to_radians()));
        assert!(!h.is_healthy(1.0, -20.1f64.to_radians()));
        assert!(!h.is_healthy(f64::NAN, 0.0));
    }

    #[test]
    fn swimmer_is_always_healthy() {
        let h = Health::default();
        assert!(h.is_healthy(-100.0, 3.0));
    }
}
