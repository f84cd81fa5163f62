//! The reward terms, as T2A computes them: forward velocity of the root over the control step,
//! an alive bonus paid every step, and a control cost on the mean squared action.

/// One step's reward terms.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTerms {
    /// `(x_after − x_before) / dt` of the root body (m/s).
    pub forward: f64,
    /// Alive bonus.
    pub alive: f64,
    /// `weight · mean(u²)` over the actions as given (T2A and Gym use the unclamped action).
    pub ctrl_cost: f64,
}

impl RewardTerms {
    /// The reward: forward + alive − ctrl_cost.
    pub fn total(&self) -> f64 {
        self.forward + self.alive - self.ctrl_cost
    }
}

/// Forward velocity over one control step.
pub fn forward_velocity(x_before: f64, x_after: f64, dt: f64) -> f64 {
    (x_after - x_before) / dt
}

/// `weight · mean(u²)`; 0 for an empty action.
pub fn ctrl_cost(weight: f64, action: &[f32]) -> f64 {
    if action.is_empty() || weight == 0.0 {
        return 0.0;
    }
    let sum: f64 = action.iter().map(|&u| f64::from(u) * f64::from(u)).sum();
    weight * sum / action.len() as f64
}

/// All terms of one step.
pub fn terms(
    x_before: f64,
    x_after: f64,
    dt: f64,
    alive_bonus: f64,
    ctrl_weight: f64,
    action: &[f32],
) -> RewardTerms {
    RewardTerms {
        forward: forward_velocity(x_before, x_after, dt),
        alive: alive_bonus,
        ctrl_cost: ctrl_cost(ctrl_weight, action),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hopper_step_by_hand() {
        // 2 cm forward in one 0.008 s control step: 2.5 m/s, plus the 1.0 alive bonus.
        let t = terms(0.10, 0.12, 0.008, 1.0, 0.0, &[0.7]);
        assert!((t.forward - 2.5).abs() < 1e-12);
        assert_eq!(t.ctrl_cost, 0.0);
        assert!((t.total() - 3.5).abs() < 1e-12);
    }

    #[test]
    fn gap_step_by_hand() {
        let t = terms(1.0, 0.996, 0.008, 0.1, 0.0, &[1.0, -1.0]);
        assert!((t.forward + 0.5).abs() < 1e-12);
        assert!((t.total() + 0.4).abs() < 1e-12);
    }

    #[test]
    fn ant_step_by_hand() {
        // 0.04 s step, 6 cm forward = 1.5 m/s; u = (1, -0.5, 0, 2): mean u² = 5.25 / 4.
        let t = terms(0.0, 0.06, 0.04, 0.0, 1e-4, &[1.0, -0.5, 0.0, 2.0]);
        assert!((t.forward - 1.5).abs() < 1e-12);
        assert!((t.ctrl_cost - 1e-4 * 1.3125).abs() < 1e-15);
        assert!((t.total() - (1.5 - 1.3125e-4)).abs() < 1e-12);
    }

    #[test]
    fn swimmer_step_by_hand() {
        // Moving backwards costs: −0.25 m/s and u = (0.5, 0.5).
        let t = terms(2.0, 1.99, 0.04, 0.0, 1e-4, &[0.5, 0.5]);
        assert!((t.total() - (-0.25 - 0.25e-4)).abs() < 1e-12);
    }

    #[test]
    fn empty_action_costs_nothing() {
        assert_eq!(ctrl_cost(1e-4, &[]), 0.0);
    }
}
