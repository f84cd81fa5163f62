//! `Policy`: a network (MLP or graph), the robot it is bound to and its observation
//! statistics. A graph policy can be re-bound to any robot of the same task; an MLP cannot.
//!
//! Training happens on the autodiff flex device; rollouts and evaluation use a plain copy
//! ([`Policy::inference`]) so no autodiff graph is recorded.

use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tasks::{EnvSpec, MAX_ACTUATORS_PER_NODE, Observation};

use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::nets::{GraphNet, MlpNet, TreeTensors, graph_input_dim};
use crate::normalizer::RunningMeanStd;

/// The CPU device training runs on (flex with autodiff).
pub fn train_device() -> Device {
    Device::flex().autodiff()
}

/// The CPU device inference runs on (flex, no autodiff).
pub fn infer_device() -> Device {
    Device::flex()
}

/// One of the two architectures. (Variant sizes differ, but a policy holds exactly one net
/// and clones are cheap handle copies, so boxing would buy nothing.)
#[derive(Module, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum PolicyNet {
    /// MLP on the flat observation.
    Mlp(MlpNet),
    /// Graph network on per-node observations.
    Graph(GraphNet),
}

impl PolicyNet {
    /// Which architecture this is.
    pub fn kind(&self) -> PolicyKind {
        match self {
            PolicyNet::Mlp(_) => PolicyKind::Mlp,
            PolicyNet::Graph(_) => PolicyKind::Graph,
        }
    }

    /// Runs the network on prepared features (see [`Features`]).
    pub(crate) fn forward(
        &self,
        x: Tensor<2>,
        tree: Option<&TreeTensors>,
        batch: usize,
    ) -> (Tensor<2>, Tensor<1>, Tensor<1>) {
        match (self, tree) {
            (PolicyNet::Mlp(net), _) => net.forward(x),
            (PolicyNet::Graph(net), Some(tree)) => net.forward(x, tree, batch),
            (PolicyNet::Graph(_), None) => unreachable!("graph policies always carry a tree"),
        }
    }
}

/// Checks that `spec` can be driven by a graph policy at all.
fn check_graph_spec(spec: &EnvSpec) -> Result<()> {
    let g = &spec.graph;
    let bad = |m: String| Err(RlError::Incompatible(m));
    if g.n_nodes == 0 {
        return bad("the robot has no bodies".into());
    }
    if g.parent.len() != g.n_nodes {
        return bad(format!(
            "graph spec lists {} parents for {} nodes",
            g.parent.len(),
            g.n_nodes
        ));
    }
    if g.parent.iter().flatten().any(|&p| p >= g.n_nodes) {
        return bad("graph spec has a parent index out of range".into());
    }
    if g.actuator_slot.len() != spec.action_dim {
        return bad(format!(
            "graph spec maps {} actuators but the robot has {}",
            g.actuator_slot.len(),
            spec.action_dim
        ));
    }
    for &(node, slot) in &g.actuator_slot {
        if node >= g.n_nodes || slot >= MAX_ACTUATORS_PER_NODE {
            return bad(format!(
                "actuator slot ({node}, {slot}) is outside {} nodes × {MAX_ACTUATORS_PER_NODE} slots \
                 (a body with more than {MAX_ACTUATORS_PER_NODE} actuated joints cannot be driven \
                 by the graph policy)",
                g.n_nodes
            ));
        }
    }
    if g.node_dim == 0 {
        return bad("node_dim is 0".into());
    }
    Ok(())
}

/// A policy bound to one robot.
#[derive(Debug, Clone)]
pub struct Policy {
    net: PolicyNet,
    spec: EnvSpec,
    tree: Option<TreeTensors>,
    obs_norm: RunningMeanStd,
    return_stats: RunningMeanStd,
    steps_trained: u64,
    config: PpoConfig,
}

impl Policy {
    /// A freshly initialised policy of `kind` for `spec`, with network sizes from `config` and
    /// weights drawn from `seed`.
    pub fn new(kind: PolicyKind, spec: &EnvSpec, config: &PpoConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let device = train_device();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
        let (net, tree, dim) = match kind {
            PolicyKind::Mlp => {
                if spec.flat_dim == 0 || spec.action_dim == 0 {
                    return Err(RlError::Incompatible(format!(
                        "flat_dim {} / action_dim {}: nothing to control",
                        spec.flat_dim, spec.action_dim
                    )));
                }
                let net = MlpNet::new(spec.flat_dim, spec.action_dim, config, &mut rng, &device);
                (PolicyNet::Mlp(net), None, spec.flat_dim)
            }
            PolicyKind::Graph => {
                check_graph_spec(spec)?;
                let net = GraphNet::new(spec.graph.node_dim, config, &mut rng, &device);
                let tree = TreeTensors::new(&spec.graph, &device);
                (PolicyNet::Graph(net), Some(tree), spec.graph.node_dim)
            }
        };
        let mut obs_norm = RunningMeanStd::new(dim);
        if kind == PolicyKind::Graph
            && let Some(floor) = spec.task.kind().and_then(|k| tasks::node_std_floor(k, dim))
        {
            obs_norm = obs_norm.with_floor(floor);
        }
        Ok(Policy {
            net,
            spec: spec.clone(),
            tree,
            obs_norm,
            return_stats: RunningMeanStd::new(1),
            steps_trained: 0,
            config: config.clone(),
        })
    }

    /// Assembles a policy from parts (used by checkpoint loading).
    pub(crate) fn from_parts(
        net: PolicyNet,
        spec: EnvSpec,
        stats: (RunningMeanStd, RunningMeanStd),
        steps_trained: u64,
        config: PpoConfig,
    ) -> Result<Self> {
        let (obs_norm, return_stats) = stats;
        let tree = match &net {
            PolicyNet::Graph(_) => {
                check_graph_spec(&spec)?;
                Some(TreeTensors::new(&spec.graph, &train_device()))
            }
            PolicyNet::Mlp(_) => None,
        };
        let policy = Policy {
            net,
            spec,
            tree,
            obs_norm,
            return_stats,
            steps_trained,
            config,
        };
        policy.check_fits(&policy.spec)?;
        Ok(policy)
    }

    /// The architecture.
    pub fn kind(&self) -> PolicyKind {
        self.net.kind()
    }

    /// The robot/task layout this policy is bound to.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The configuration the network was built with.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// Observation statistics (per flat feature for the MLP, per node feature for the graph).
    pub fn obs_normalizer(&self) -> &RunningMeanStd {
        &self.obs_norm
    }

    pub(crate) fn obs_normalizer_mut(&mut self) -> &mut RunningMeanStd {
        &mut self.obs_norm
    }

    /// Statistics of the discounted return used to scale rewards (carried into fine-tuning).
    pub fn return_stats(&self) -> &RunningMeanStd {
        &self.return_stats
    }

    pub(crate) fn set_return_stats(&mut self, stats: RunningMeanStd) {
        self.return_stats = stats;
    }

    /// Environment steps this policy has been trained for, over all runs.
    pub fn steps_trained(&self) -> u64 {
        self.steps_trained
    }

    pub(crate) fn add_steps(&mut self, n: u64) {
        self.steps_trained += n;
    }

    pub(crate) fn net(&self) -> &PolicyNet {
        &self.net
    }

    pub(crate) fn set_net(&mut self, net: PolicyNet) {
        self.net = net;
    }

    pub(crate) fn tree(&self) -> Option<&TreeTensors> {
        self.tree.as_ref()
    }

    /// Whether this policy's weights can drive a robot with layout `spec`.
    pub fn check_fits(&self, spec: &EnvSpec) -> Result<()> {
        if spec.task != self.spec.task {
            return Err(RlError::Incompatible(format!(
                "policy was trained on the {} task, not {}",
                self.spec.task, spec.task
            )));
        }
        match &self.net {
            PolicyNet::Mlp(net) => {
                if spec.flat_dim != net.input_dim() || spec.action_dim != net.action_dim() {
                    return Err(RlError::Incompatible(format!(
                        "this MLP policy takes {} observations and gives {} actions; the robot has \
                         {} and {} (an MLP policy only fits the robot it was trained on; use the \
                         graph policy to transfer between morphologies)",
                        net.input_dim(),
                        net.action_dim(),
                        spec.flat_dim,
                        spec.action_dim
                    )));
                }
                if spec.graph != self.spec.graph {
                    return Err(RlError::Incompatible(
                        "this MLP policy was trained on a robot with a different kinematic tree \
                         (an MLP policy only fits the robot it was trained on; use the graph \
                         policy to transfer between morphologies)"
                            .into(),
                    ));
                }
            }
            PolicyNet::Graph(net) => {
                check_graph_spec(spec)?;
                let want = graph_input_dim(spec.graph.node_dim, self.config.gnn_root_input);
                if want != net.input_dim() {
                    return Err(RlError::Incompatible(format!(
                        "graph policy takes {} inputs per node, the task gives {} ({} features \
                         per node{})",
                        net.input_dim(),
                        want,
                        spec.graph.node_dim,
                        if self.config.gnn_root_input {
                            ", doubled by the root's"
                        } else {
                            ""
                        }
                    )));
                }
            }
        }
        Ok(())
    }

    /// A copy of this policy bound to another robot of the same task (same weights and
    /// statistics). Works for graph policies; for an MLP only if the layout is identical.
    pub fn rebind(&self, spec: &EnvSpec) -> Result<Policy> {
        self.check_fits(spec)?;
        let tree = match &self.net {
            PolicyNet::Graph(_) => Some(TreeTensors::new(&spec.graph, &train_device())),
            PolicyNet::Mlp(_) => None,
        };
        Ok(Policy {
            net: self.net.clone(),
            spec: spec.clone(),
            tree,
            obs_norm: self.obs_norm.clone(),
            return_stats: self.return_stats.clone(),
            steps_trained: self.steps_trained,
            config: self.config.clone(),
        })
    }

    /// A plain (no-autodiff) copy for rollouts and evaluation.
    pub fn inference(&self) -> Inference {
        let device = infer_device();
        Inference {
            net: self.net.valid(),
            tree: self
                .tree
                .as_ref()
                .map(|_| TreeTensors::new(&self.spec.graph, &device)),
            kind: self.kind(),
            spec: self.spec.clone(),
            obs_norm: self.obs_norm.clone(),
            clip_obs: self.config.clip_obs,
            normalize: self.config.norm_obs,
            config: self.config.clone(),
            device,
        }
    }

    /// Number of scalar weights.
    pub fn num_params(&self) -> usize {
        self.net.num_params()
    }
}

/// The raw features a policy reads from one observation.
pub(crate) fn raw_features(kind: PolicyKind, obs: &Observation) -> &[f32] {
    match kind {
        PolicyKind::Mlp => &obs.flat,
        PolicyKind::Graph => &obs.nodes,
    }
}

/// Length of one sample's features.
pub(crate) fn feature_len(kind: PolicyKind, spec: &EnvSpec) -> usize {
    match kind {
        PolicyKind::Mlp => spec.flat_dim,
        PolicyKind::Graph => spec.graph.n_nodes * spec.graph.node_dim,
    }
}

/// Builds the network input from `batch` samples stored one after another in `samples`
/// (each `feature_len` long): `[B, flat]` for the MLP, node-major `[N·B, input_dim]` for the
/// graph network (see [`graph_rows`]).
pub(crate) fn input_tensor(
    kind: PolicyKind,
    spec: &EnvSpec,
    config: &PpoConfig,
    samples: &[f32],
    batch: usize,
    device: &Device,
) -> Tensor<2> {
    match kind {
        PolicyKind::Mlp => Tensor::from_data(
            TensorData::new(samples.to_vec(), [batch, spec.flat_dim]),
            device,
        ),
        PolicyKind::Graph => {
            let (n, f) = (spec.graph.n_nodes, spec.graph.node_dim);
            let (rows, width) = graph_rows(n, f, config.gnn_root_input, samples, batch);
            Tensor::from_data(TensorData::new(rows, [n * batch, width]), device)
        }
    }
}

/// Node-major rows of a graph network's input from `batch` samples of `n` nodes × `f`
/// features: row `node·B + b` holds node `node` of sample `b`, followed (with `root_input`) by
/// the features of that sample's root node (node 0, the first body below the world). Returns
/// the rows and their width.
pub(crate) fn graph_rows(
    n: usize,
    f: usize,
    root_input: bool,
    samples: &[f32],
    batch: usize,
) -> (Vec<f32>, usize) {
    let w = graph_input_dim(f, root_input);
    let mut rows = vec![0.0f32; n * batch * w];
    for b in 0..batch {
        let sample = &samples[b * n * f..(b + 1) * n * f];
        for node in 0..n {
            let dst = &mut rows[(node * batch + b) * w..(node * batch + b + 1) * w];
            dst[..f].copy_from_slice(&sample[node * f..(node + 1) * f]);
            if root_input {
                dst[f..].copy_from_slice(&sample[..f]);
            }
        }
    }
    (rows, w)
}

/// Reads a float tensor back into a `Vec<f32>`.
pub(crate) fn to_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| RlError::Backend(format!("{e:?}")))
}

/// What the network says about a batch of observations.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyOutput {
    /// Gaussian means, row-major `[B, nu]`.
    pub mean: Vec<f32>,
    /// Log standard deviation per action `[nu]`.
    pub log_std: Vec<f32>,
    /// State values `[B]`.
    pub value: Vec<f32>,
}

/// A plain-device snapshot of a [`Policy`] for fast rollouts and evaluation.
#[derive(Debug, Clone)]
pub struct Inference {
    net: PolicyNet,
    tree: Option<TreeTensors>,
    kind: PolicyKind,
    spec: EnvSpec,
    obs_norm: RunningMeanStd,
    clip_obs: f64,
    normalize: bool,
    config: PpoConfig,
    device: Device,
}

impl Inference {
    /// The layout this snapshot is bound to.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The architecture.
    pub fn kind(&self) -> PolicyKind {
        self.kind
    }

    /// Features of one sample.
    pub fn feature_len(&self) -> usize {
        feature_len(self.kind, &self.spec)
    }

    /// Copies one observation's features into `out` (appending), normalised.
    pub fn push_features(&self, obs: &Observation, out: &mut Vec<f32>) -> Result<()> {
        let raw = raw_features(self.kind, obs);
        if raw.len() != self.feature_len() {
            return Err(RlError::Incompatible(format!(
                "observation has {} features, the policy expects {}",
                raw.len(),
                self.feature_len()
            )));
        }
        let start = out.len();
        out.extend_from_slice(raw);
        if self.normalize {
            self.obs_norm.normalize(&mut out[start..], self.clip_obs);
        }
        Ok(())
    }

    /// Runs the network on `batch` normalised samples laid out one after another.
    pub fn forward(&self, samples: &[f32], batch: usize) -> Result<PolicyOutput> {
        if batch == 0 {
            return Ok(PolicyOutput {
                mean: Vec::new(),
                log_std: Vec::new(),
                value: Vec::new(),
            });
        }
        let x = input_tensor(
            self.kind,
            &self.spec,
            &self.config,
            samples,
            batch,
            &self.device,
        );
        let (mean, log_std, value) = self.net.forward(x, self.tree.as_ref(), batch);
        Ok(PolicyOutput {
            mean: to_vec(mean)?,
            log_std: to_vec(log_std)?,
            value: to_vec(value)?,
        })
    }

    /// Deterministic (mean) actions for a batch of observations, row-major `[B, nu]`.
    pub fn act_mean(&self, observations: &[&Observation]) -> Result<Vec<f32>> {
        let mut samples = Vec::with_capacity(observations.len() * self.feature_len());
        for obs in observations {
            self.push_features(obs, &mut samples)?;
        }
        let out = self.forward(&samples, observations.len())?;
        if out.mean.iter().any(|v| !v.is_finite()) {
            return Err(RlError::NonFinite("policy actions".into()));
        }
        Ok(out.mean)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two samples of a 3-node tree with 2 features per node; feature value =
    /// 100·sample + 10·node + feature.
    fn samples() -> Vec<f32> {
        let mut v = Vec::new();
        for b in 0..2 {
            for node in 0..3 {
                for k in 0..2 {
                    v.push((100 * b + 10 * node + k) as f32);
                }
            }
        }
        v
    }

    #[test]
    fn graph_rows_are_node_major() {
        let (rows, w) = graph_rows(3, 2, false, &samples(), 2);
        assert_eq!(w, 2);
        #[rustfmt::skip]
        let want = [0.0, 1.0,    100.0, 101.0,
                    10.0, 11.0,  110.0, 111.0,
                    20.0, 21.0,  120.0, 121.0];
        assert_eq!(rows, want);
    }

    #[test]
    fn graph_rows_with_root_input_append_each_samples_root() {
        let (rows, w) = graph_rows(3, 2, true, &samples(), 2);
        assert_eq!(w, 4);
        #[rustfmt::skip]
        let want = [0.0, 1.0, 0.0, 1.0,      100.0, 101.0, 100.0, 101.0,
                    10.0, 11.0, 0.0, 1.0,    110.0, 111.0, 100.0, 101.0,
                    20.0, 21.0, 0.0, 1.0,    120.0, 121.0, 100.0, 101.0];
        assert_eq!(rows, want);
    }
}
