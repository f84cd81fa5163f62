//! `PpoConfig`: every PPO and network hyper-parameter in one place, with defaults for small
//! budgets (the paper's fine-tuned controller gets 0.3 M environment steps).
//!
//! Field names follow cleanrl's `ppo_continuous_action.py` where one exists.

use crate::error::{Result, RlError};

/// Hidden-layer non-linearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// `tanh` (cleanrl's choice; libm `tanhf` is the dominant CPU cost on burn-flex).
    Tanh,
    /// `max(0, x)` (several times cheaper per update on CPU).
    Relu,
}

impl std::str::FromStr for Activation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "tanh" => Ok(Activation::Tanh),
            "relu" => Ok(Activation::Relu),
            other => Err(format!(
                "unknown activation `{other}` (expected tanh or relu)"
            )),
        }
    }
}

/// Which network architecture a policy uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// A plain MLP on the flat observation: one fixed robot only.
    Mlp,
    /// A message-passing network over the kinematic tree: one set of weights for any tree.
    Graph,
}

impl PolicyKind {
    /// The lowercase name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Mlp => "mlp",
            PolicyKind::Graph => "graph",
        }
    }
}

impl std::fmt::Display for PolicyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PolicyKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mlp" => Ok(PolicyKind::Mlp),
            "graph" => Ok(PolicyKind::Graph),
            other => Err(format!("unknown policy `{other}` (expected graph or mlp)")),
        }
    }
}

/// PPO hyper-parameters and network sizes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct PpoConfig {
    /// Parallel environments in the rollout pool (default: 8).
    pub num_envs: usize,
    /// Control steps per environment per rollout; the batch is `num_envs × num_steps`
    /// (default: 256, so 2048 steps per update as in cleanrl).
    pub num_steps: usize,
    /// Adam learning rate (default: 3e-4).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the steps of one `train` call (default: true).
    pub anneal_lr: bool,
    /// Adam epsilon (default: 1e-5).
    pub adam_eps: f64,
    /// Discount factor γ (default: 0.99).
    pub gamma: f64,
    /// GAE λ (default: 0.95).
    pub gae_lambda: f64,
    /// Minibatches per epoch (default: 8, i.e. minibatches of 256 with the default batch).
    pub num_minibatches: usize,
    /// Passes over the batch per update (default: 10).
    pub update_epochs: usize,
    /// Normalise advantages per minibatch (default: true).
    pub norm_adv: bool,
    /// Surrogate clipping ε (default: 0.2).
    pub clip_coef: f64,
    /// Clip the value loss around the old value predictions (default: true).
    pub clip_vloss: bool,
    /// Entropy bonus coefficient (default: 0.0).
    pub ent_coef: f64,
    /// Value loss coefficient (default: 0.5).
    pub vf_coef: f64,
    /// Global gradient-norm clipping threshold (default: 0.5).
    pub max_grad_norm: f64,
    /// Shards each minibatch is split into for parallel gradient computation (gradients are
    /// summed in a fixed order, so results do not depend on the thread count) (default: 2).
    pub update_shards: usize,
    /// Stop the epochs of an update early once the approximate KL exceeds this (default: none).
    pub target_kl: Option<f64>,
    /// Normalise observations with running mean/std statistics (default: true).
    pub norm_obs: bool,
    /// Clip normalised observations to ±this (default: 10).
    pub clip_obs: f64,
    /// Scale rewards by the running std of the discounted return (default: true).
    pub norm_reward: bool,
    /// Clip scaled rewards to ±this (default: 10).
    pub clip_reward: f64,
    /// Initial log standard deviation of the Gaussian actions (default: −0.5, σ ≈ 0.61).
    pub init_log_std: f64,
    /// Width of every hidden layer (default: 64).
    pub hidden_size: usize,
    /// Hidden layers of the MLP actor and critic (default: 2).
    pub mlp_layers: usize,
    /// Message-passing rounds of the graph policy (default: 3).
    pub gnn_rounds: usize,
    /// Graph policy: every node's input also carries the root node's (normalised) features, so
    /// each joint sees the torso's height, orientation and velocities directly instead of
    /// only after `depth` rounds of message passing. Off by default: on the gym hopper (graph
    /// policy, 3 seeds, 150 k steps) it was not clearly better (BENCHMARKS.md) (default: false).
    pub gnn_root_input: bool,
    /// Graph policy: actor and critic share one message-passing trunk (heads stay separate)
    /// instead of each having its own (default: false).
    pub gnn_shared_trunk: bool,
    /// Hidden non-linearity (default: tanh).
    pub activation: Activation,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            num_envs: 8,
            num_steps: 256,
            learning_rate: 3e-4,
            anneal_lr: true,
            adam_eps: 1e-5,
            gamma: 0.99,
            gae_lambda: 0.95,
            num_minibatches: 8,
            update_epochs: 10,
            norm_adv: true,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            update_shards: 2,
            target_kl: None,
            norm_obs: true,
            clip_obs: 10.0,
            norm_reward: true,
            clip_reward: 10.0,
            init_log_std: -0.5,
            hidden_size: 64,
            mlp_layers: 2,
            gnn_rounds: 3,
            gnn_root_input: false,
            gnn_shared_trunk: false,
            activation: Activation::Tanh,
        }
    }
}

impl PpoConfig {
    /// Environment steps collected per update (`num_envs × num_steps`).
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Samples per minibatch (`batch_size / num_minibatches`, at least 1).
    pub fn minibatch_size(&self) -> usize {
        (self.batch_size() / self.num_minibatches.max(1)).max(1)
    }

    /// Checks every field for a usable value.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: String| Err(RlError::BadConfig(what));
        if self.num_envs == 0 || self.num_steps == 0 {
            return bad("num_envs and num_steps must be at least 1".into());
        }
        if self.num_minibatches == 0 || self.num_minibatches > self.batch_size() {
            return bad(format!(
                "num_minibatches must be in 1..={} (the batch size), got {}",
                self.batch_size(),
                self.num_minibatches
            ));
        }
        if self.update_shards == 0 {
            return bad("update_shards must be at least 1".into());
        }
        if self.update_epochs == 0 {
            return bad("update_epochs must be at least 1".into());
        }
        if self.hidden_size == 0 || self.mlp_layers == 0 {
            return bad("hidden_size and mlp_layers must be at least 1".into());
        }
        let unit = [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)];
        for (name, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return bad(format!("{name} must be in [0, 1], got {v}"));
            }
        }
        let positive = [
            ("learning_rate", self.learning_rate),
            ("adam_eps", self.adam_eps),
            ("clip_coef", self.clip_coef),
            ("max_grad_norm", self.max_grad_norm),
            ("clip_obs", self.clip_obs),
            ("clip_reward", self.clip_reward),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be a positive number, got {v}"));
            }
        }
        let finite = [
            ("ent_coef", self.ent_coef),
            ("vf_coef", self.vf_coef),
            ("init_log_std", self.init_log_std),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return bad(format!("{name} must be finite, got {v}"));
            }
        }
        if let Some(kl) = self.target_kl
            && !(kl.is_finite() && kl > 0.0)
        {
            return bad(format!("target_kl must be positive, got {kl}"));
        }
        Ok(())
    }
}
