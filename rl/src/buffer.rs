//! Rollout storage and generalised advantage estimation.
//!
//! Samples are stored step-major: sample `t·E + e` is step `t` of environment `e`.

/// One rollout of `num_steps × num_envs` samples.
#[derive(Debug, Clone, Default)]
pub struct RolloutBuffer {
    /// Environments.
    pub num_envs: usize,
    /// Steps per environment.
    pub num_steps: usize,
    /// Features per sample.
    pub feat_len: usize,
    /// Actions per sample.
    pub action_dim: usize,
    /// Normalised observation features `[T·E, feat_len]`.
    pub obs: Vec<f32>,
    /// Actions taken `[T·E, nu]`.
    pub actions: Vec<f32>,
    /// Log-probability of the action under the behaviour policy `[T·E]`.
    pub logp: Vec<f32>,
    /// Value predictions `[T·E]`.
    pub values: Vec<f32>,
    /// (Scaled) rewards `[T·E]`.
    pub rewards: Vec<f32>,
    /// The episode ended after this step (terminated or truncated) `[T·E]`.
    pub dones: Vec<bool>,
    /// The episode was truncated (hit the horizon) after this step `[T·E]`.
    pub truncated: Vec<bool>,
    /// Value of the final observation of an episode truncated after this step (0 elsewhere)
    /// `[T·E]`: truncation is not termination, so the return is bootstrapped with it.
    pub bootstrap: Vec<f32>,
    /// GAE advantages `[T·E]` (after [`RolloutBuffer::compute_gae`]).
    pub advantages: Vec<f32>,
    /// Value targets `[T·E]` (after [`RolloutBuffer::compute_gae`]).
    pub returns: Vec<f32>,
}

impl RolloutBuffer {
    /// An empty buffer with room for one rollout.
    pub fn new(num_envs: usize, num_steps: usize, feat_len: usize, action_dim: usize) -> Self {
        let n = num_envs * num_steps;
        RolloutBuffer {
            num_envs,
            num_steps,
            feat_len,
            action_dim,
            obs: Vec::with_capacity(n * feat_len),
            actions: Vec::with_capacity(n * action_dim),
            logp: Vec::with_capacity(n),
            values: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            dones: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            bootstrap: Vec::with_capacity(n),
            advantages: Vec::new(),
            returns: Vec::new(),
        }
    }

    /// Empties the buffer, keeping its allocations.
    pub fn clear(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.logp.clear();
        self.values.clear();
        self.rewards.clear();
        self.dones.clear();
        self.truncated.clear();
        self.bootstrap.clear();
        self.advantages.clear();
        self.returns.clear();
    }

    /// Samples stored.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether no sample is stored.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// GAE(γ, λ) over the stored steps; `last_values[e]` is the value of each environment's
    /// observation after the final step. An episode end cuts the advantage chain; a truncated
    /// one adds `γ·bootstrap` to its last step's TD error (`bootstrap` may be empty when no
    /// episode was truncated).
    pub fn compute_gae(&mut self, last_values: &[f32], gamma: f64, lambda: f64) {
        let (e_n, t_n) = (self.num_envs, self.len() / self.num_envs.max(1));
        self.advantages = vec![0.0; self.len()];
        self.returns = vec![0.0; self.len()];
        for (e, &last) in last_values.iter().enumerate().take(e_n) {
            let mut next_adv = 0.0f64;
            for t in (0..t_n).rev() {
                let i = t * e_n + e;
                let next_value = if t + 1 == t_n {
                    last as f64
                } else {
                    self.values[i + e_n] as f64
                };
                let nonterminal = if self.dones[i] { 0.0 } else { 1.0 };
                let tail = self.bootstrap.get(i).map_or(0.0, |&v| gamma * v as f64);
                let delta = self.rewards[i] as f64 + gamma * next_value * nonterminal + tail
                    - self.values[i] as f64;
                next_adv = delta + gamma * lambda * nonterminal * next_adv;
                self.advantages[i] = next_adv as f32;
                self.returns[i] = (next_adv + self.values[i] as f64) as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With λ = 1 the advantage is the discounted return minus the value; with λ = 0 it is
    /// the one-step TD error. Checked by hand on two environments with one episode end.
    #[test]
    fn gae_matches_hand_computation() {
        let mut b = RolloutBuffer::new(2, 3, 1, 1);
        // env 0: rewards 1, 2, 3 (no done); env 1: rewards 1, 1 (done after t=1), 5.
        b.rewards = vec![1.0, 1.0, 2.0, 1.0, 3.0, 5.0];
        b.values = vec![0.5, 0.2, 0.4, 0.3, 0.1, 0.7];
        b.dones = vec![false, false, false, true, false, false];
        let last = [2.0f32, 1.0];
        let g = 0.9f64;
        b.compute_gae(&last, g, 1.0);
        let ret0 = 1.0 + g * (2.0 + g * (3.0 + g * 2.0));
        assert!((b.advantages[0] as f64 - (ret0 - 0.5)).abs() < 1e-5);
        let ret1 = 1.0 + g * 1.0; // episode ends after t=1
        assert!((b.advantages[1] as f64 - (ret1 - 0.2)).abs() < 1e-5);
        let ret5 = 5.0 + g * 1.0;
        assert!((b.returns[5] as f64 - ret5).abs() < 1e-5);

        b.compute_gae(&last, g, 0.0);
        let td = 2.0 + g * 0.1 - 0.4;
        assert!((b.advantages[2] as f64 - td).abs() < 1e-5);
        let td_done = 1.0 - 0.3;
        assert!((b.advantages[3] as f64 - td_done).abs() < 1e-5);
    }

    /// A truncated episode end is bootstrapped with the value of its final observation: with
    /// λ = 1 the advantage is `r + γ·V(s_final) − V`, and the chain into the next episode
    /// stays cut.
    #[test]
    fn truncation_bootstraps_with_the_final_observations_value() {
        let mut b = RolloutBuffer::new(1, 3, 1, 1);
        b.rewards = vec![1.0, 2.0, 4.0];
        b.values = vec![0.5, 0.25, 0.75];
        b.dones = vec![false, true, false];
        b.truncated = vec![false, true, false];
        b.bootstrap = vec![0.0, 10.0, 0.0];
        let g = 0.5f64;
        b.compute_gae(&[3.0], g, 1.0);
        let ret1 = 2.0 + g * 10.0;
        assert!((b.returns[1] as f64 - ret1).abs() < 1e-6);
        assert!((b.returns[0] as f64 - (1.0 + g * ret1)).abs() < 1e-6);
        // The next episode starts fresh: 4 + γ·V(last).
        assert!((b.returns[2] as f64 - (4.0 + g * 3.0)).abs() < 1e-6);
        // A terminated end (not truncated) is not bootstrapped.
        b.truncated = vec![false; 3];
        b.bootstrap = vec![0.0; 3];
        b.compute_gae(&[3.0], g, 1.0);
        assert!((b.returns[1] as f64 - 2.0).abs() < 1e-6);
    }
}
