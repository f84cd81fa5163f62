//! `Policy`: a network (MLP or graph) as one flat parameter buffer, the robot it is bound to
//! and its observation statistics. A graph policy can be re-bound to any robot of the same
//! task; an MLP cannot.
//!
//! Training and rollouts run the fused kernels ([`crate::kernel`]); the burn modules
//! ([`crate::nets`]) are built from the parameters only for checkpoints and as the reference.

use burn::tensor::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tasks::{EnvSpec, MAX_ACTUATORS_PER_NODE, Observation};

use crate::arch::{Layout, NetShape};
use crate::config::{Activation, PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::kernel::{Heads, Net, Tree, Workspace};
use crate::nets::{PolicyNet, graph_input_dim};
use crate::normalizer::RunningMeanStd;

/// The CPU device burn's reference runs on for gradients (flex with autodiff).
pub fn train_device() -> Device {
    Device::flex().autodiff()
}

/// The CPU device burn's reference runs on for plain forward passes (flex, no autodiff).
pub fn infer_device() -> Device {
    Device::flex()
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

/// A network's shape, parameters and tree: what both [`Policy`] and [`Inference`] run.
#[derive(Debug, Clone, PartialEq)]
struct Model {
    shape: NetShape,
    layout: Layout,
    act: Activation,
    params: Vec<f32>,
    tree: Option<Tree>,
}

impl Model {
    fn new(shape: NetShape, act: Activation, params: Vec<f32>, spec: &EnvSpec) -> Self {
        Model {
            layout: shape.layout(),
            tree: (shape.kind() == PolicyKind::Graph).then(|| Tree::new(&spec.graph)),
            shape,
            act,
            params,
        }
    }

    fn net(&self) -> Net<'_> {
        Net {
            shape: &self.shape,
            layout: &self.layout,
            act: self.act,
            params: &self.params,
            tree: self.tree.as_ref(),
        }
    }
}

/// A policy bound to one robot.
#[derive(Debug, Clone)]
pub struct Policy {
    model: Model,
    spec: EnvSpec,
    obs_norm: RunningMeanStd,
    return_stats: RunningMeanStd,
    steps_trained: u64,
    config: PpoConfig,
}

/// The network shape `config` gives a policy of `kind` on `spec`.
fn shape_for(kind: PolicyKind, spec: &EnvSpec, config: &PpoConfig) -> NetShape {
    NetShape::new(
        kind,
        config,
        spec.flat_dim,
        spec.graph.node_dim,
        spec.action_dim,
    )
}

impl Policy {
    /// A freshly initialised policy of `kind` for `spec`, with network sizes from `config` and
    /// weights drawn from `seed`.
    pub fn new(kind: PolicyKind, spec: &EnvSpec, config: &PpoConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
        let dim = match kind {
            PolicyKind::Mlp => {
                if spec.flat_dim == 0 || spec.action_dim == 0 {
                    return Err(RlError::Incompatible(format!(
                        "flat_dim {} / action_dim {}: nothing to control",
                        spec.flat_dim, spec.action_dim
                    )));
                }
                spec.flat_dim
            }
            PolicyKind::Graph => {
                check_graph_spec(spec)?;
                spec.graph.node_dim
            }
        };
        let shape = shape_for(kind, spec, config);
        let params = crate::arch::init(&shape, config.init_log_std, &mut rng);
        let mut obs_norm = RunningMeanStd::new(dim);
        if kind == PolicyKind::Graph
            && let Some(floor) = spec.task.kind().and_then(|k| tasks::node_std_floor(k, dim))
        {
            obs_norm = obs_norm.with_floor(floor);
        }
        Ok(Policy {
            model: Model::new(shape, config.activation, params, spec),
            spec: spec.clone(),
            obs_norm,
            return_stats: RunningMeanStd::new(1),
            steps_trained: 0,
            config: config.clone(),
        })
    }

    /// Assembles a policy from parts (used by checkpoint loading): `net`'s weights for a network
    /// of `kind` shaped by `config` on `spec`.
    pub(crate) fn from_parts(
        kind: PolicyKind,
        net: &PolicyNet,
        spec: EnvSpec,
        stats: (RunningMeanStd, RunningMeanStd),
        steps_trained: u64,
        config: PpoConfig,
    ) -> Result<Self> {
        if kind == PolicyKind::Graph {
            check_graph_spec(&spec)?;
        }
        let (obs_norm, return_stats) = stats;
        let shape = shape_for(kind, &spec, &config);
        let params = net.to_flat();
        if params.len() != shape.layout().len || net.kind() != kind {
            return Err(RlError::Incompatible(format!(
                "the weights hold {} parameters of a {} network; the configuration describes \
                 {} parameters of a {kind} network",
                params.len(),
                net.kind(),
                shape.layout().len
            )));
        }
        let policy = Policy {
            model: Model::new(shape, config.activation, params, &spec),
            spec,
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
        self.model.shape.kind()
    }

    /// The network's shape.
    pub fn shape(&self) -> &NetShape {
        &self.model.shape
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

    /// Every parameter, in the flat layout of [`crate::arch`].
    pub fn params(&self) -> &[f32] {
        &self.model.params
    }

    /// Replaces every parameter (same layout, see [`Policy::params`]).
    pub fn set_params(&mut self, params: &[f32]) -> Result<()> {
        if params.len() != self.model.params.len() {
            return Err(RlError::Incompatible(format!(
                "{} parameters given, the network has {}",
                params.len(),
                self.model.params.len()
            )));
        }
        self.model.params.copy_from_slice(params);
        Ok(())
    }

    pub(crate) fn params_mut(&mut self) -> &mut [f32] {
        &mut self.model.params
    }

    /// The network as the fused kernels run it.
    pub fn net(&self) -> Net<'_> {
        self.model.net()
    }

    /// The same network as a burn module on `device` (checkpoints, the reference).
    pub fn burn_net(&self, device: &Device) -> PolicyNet {
        PolicyNet::from_flat(
            &self.model.shape,
            self.model.act,
            &self.model.params,
            device,
        )
    }

    /// How samples stored in a rollout become the network's input.
    pub fn features(&self) -> Features {
        Features::new(self.kind(), &self.spec, &self.config)
    }

    /// Whether this policy's weights can drive a robot with layout `spec`.
    pub fn check_fits(&self, spec: &EnvSpec) -> Result<()> {
        if spec.task != self.spec.task {
            return Err(RlError::Incompatible(format!(
                "policy was trained on the {} task, not {}",
                self.spec.task, spec.task
            )));
        }
        match self.model.shape {
            NetShape::Mlp { input, actions, .. } => {
                if spec.flat_dim != input || spec.action_dim != actions {
                    return Err(RlError::Incompatible(format!(
                        "this MLP policy takes {input} observations and gives {actions} actions; \
                         the robot has {} and {} (an MLP policy only fits the robot it was \
                         trained on; use the graph policy to transfer between morphologies)",
                        spec.flat_dim, spec.action_dim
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
            NetShape::Graph { input, .. } => {
                check_graph_spec(spec)?;
                let want = graph_input_dim(spec.graph.node_dim, self.config.gnn_root_input);
                if want != input {
                    return Err(RlError::Incompatible(format!(
                        "graph policy takes {input} inputs per node, the task gives {want} ({} \
                         features per node{})",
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
        let m = &self.model;
        Ok(Policy {
            model: Model::new(m.shape, m.act, m.params.clone(), spec),
            spec: spec.clone(),
            obs_norm: self.obs_norm.clone(),
            return_stats: self.return_stats.clone(),
            steps_trained: self.steps_trained,
            config: self.config.clone(),
        })
    }

    /// A snapshot for rollouts and evaluation.
    pub fn inference(&self) -> Inference {
        Inference {
            model: self.model.clone(),
            features: self.features(),
            spec: self.spec.clone(),
            obs_norm: self.obs_norm.clone(),
            clip_obs: self.config.clip_obs,
            normalize: self.config.norm_obs,
        }
    }

    /// Number of scalar weights.
    pub fn num_params(&self) -> usize {
        self.model.params.len()
    }
}

/// How a policy reads observations: which features, and how a batch of stored samples becomes
/// the network's input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Features {
    kind: PolicyKind,
    flat_dim: usize,
    n_nodes: usize,
    node_dim: usize,
    root_input: bool,
}

impl Features {
    fn new(kind: PolicyKind, spec: &EnvSpec, config: &PpoConfig) -> Self {
        Features {
            kind,
            flat_dim: spec.flat_dim,
            n_nodes: spec.graph.n_nodes,
            node_dim: spec.graph.node_dim,
            root_input: config.gnn_root_input,
        }
    }

    /// Length of one sample's features.
    pub fn len(&self) -> usize {
        match self.kind {
            PolicyKind::Mlp => self.flat_dim,
            PolicyKind::Graph => self.n_nodes * self.node_dim,
        }
    }

    /// Whether a sample has no features.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The raw features of one observation.
    pub fn raw<'a>(&self, obs: &'a Observation) -> &'a [f32] {
        match self.kind {
            PolicyKind::Mlp => &obs.flat,
            PolicyKind::Graph => &obs.nodes,
        }
    }

    /// Writes the network input for `batch` samples stored one after another in `samples`
    /// into `out`: the samples themselves for the MLP, node-major rows for the graph network
    /// (see `graph_rows`).
    pub fn network_input(&self, samples: &[f32], batch: usize, out: &mut Vec<f32>) {
        match self.kind {
            PolicyKind::Mlp => {
                out.clear();
                out.extend_from_slice(&samples[..batch * self.flat_dim]);
            }
            PolicyKind::Graph => graph_rows(
                self.n_nodes,
                self.node_dim,
                self.root_input,
                samples,
                batch,
                out,
            ),
        }
    }
}

/// Node-major rows of a graph network's input from `batch` samples of `n` nodes × `f`
/// features, written into `rows`: row `node·B + b` holds node `node` of sample `b`, followed
/// (with `root_input`) by the features of that sample's root node (node 0, the first body below
/// the world).
pub(crate) fn graph_rows(
    n: usize,
    f: usize,
    root_input: bool,
    samples: &[f32],
    batch: usize,
    rows: &mut Vec<f32>,
) {
    let w = graph_input_dim(f, root_input);
    rows.clear();
    rows.resize(n * batch * w, 0.0);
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

/// Reusable buffers of [`Inference::forward_with`].
#[derive(Debug, Default, Clone)]
pub struct InferenceBufs {
    input: Vec<f32>,
    /// The network's buffers; its `mean`, `log_std` and `value` hold the last outputs.
    pub ws: Workspace,
}

/// A snapshot of a [`Policy`] for rollouts and evaluation.
#[derive(Debug, Clone)]
pub struct Inference {
    model: Model,
    features: Features,
    spec: EnvSpec,
    obs_norm: RunningMeanStd,
    clip_obs: f64,
    normalize: bool,
}

impl Inference {
    /// The layout this snapshot is bound to.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The architecture.
    pub fn kind(&self) -> PolicyKind {
        self.model.shape.kind()
    }

    /// Features of one sample.
    pub fn feature_len(&self) -> usize {
        self.features.len()
    }

    /// The outputs a rollout step needs: the actor's, plus the value where actor and critic
    /// share their layers (a graph network with one trunk), since it then costs almost
    /// nothing; otherwise values are computed afterwards for the whole rollout at once.
    pub fn rollout_heads(&self) -> Heads {
        match self.model.shape {
            NetShape::Graph {
                shared_trunk: true, ..
            } => Heads::Both,
            _ => Heads::Actor,
        }
    }

    /// Copies one observation's features into `out` (appending), normalised.
    pub fn push_features(&self, obs: &Observation, out: &mut Vec<f32>) -> Result<()> {
        let raw = self.features.raw(obs);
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

    /// Runs the network's `heads` on `batch` normalised samples laid out one after another;
    /// the outputs are in `bufs.ws`.
    pub fn forward_with<'b>(
        &self,
        samples: &[f32],
        batch: usize,
        heads: Heads,
        bufs: &'b mut InferenceBufs,
    ) -> &'b Workspace {
        self.features.network_input(samples, batch, &mut bufs.input);
        self.model
            .net()
            .forward(&bufs.input, batch, heads, &mut bufs.ws);
        &bufs.ws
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
        let need = batch * self.feature_len();
        if samples.len() < need {
            return Err(RlError::Incompatible(format!(
                "{} features for {batch} samples of {} each",
                samples.len(),
                self.feature_len()
            )));
        }
        let mut bufs = InferenceBufs::default();
        let ws = self.forward_with(samples, batch, Heads::Both, &mut bufs);
        Ok(PolicyOutput {
            mean: ws.mean.clone(),
            log_std: ws.log_std.clone(),
            value: ws.value.clone(),
        })
    }

    /// Deterministic (mean) actions for a batch of observations, row-major `[B, nu]`.
    pub fn act_mean(&self, observations: &[&Observation]) -> Result<Vec<f32>> {
        let mut samples = Vec::with_capacity(observations.len() * self.feature_len());
        for obs in observations {
            self.push_features(obs, &mut samples)?;
        }
        let batch = observations.len();
        let mut bufs = InferenceBufs::default();
        let ws = self.forward_with(&samples, batch, Heads::Actor, &mut bufs);
        if ws.mean.iter().any(|v| !v.is_finite()) {
            return Err(RlError::NonFinite("policy actions".into()));
        }
        Ok(ws.mean.clone())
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
        let mut rows = Vec::new();
        graph_rows(3, 2, false, &samples(), 2, &mut rows);
        #[rustfmt::skip]
        let want = [0.0, 1.0,    100.0, 101.0,
                    10.0, 11.0,  110.0, 111.0,
                    20.0, 21.0,  120.0, 121.0];
        assert_eq!(rows, want);
    }

    #[test]
    fn graph_rows_with_root_input_append_each_samples_root() {
        let mut rows = Vec::new();
        graph_rows(3, 2, true, &samples(), 2, &mut rows);
        #[rustfmt::skip]
        let want = [0.0, 1.0, 0.0, 1.0,      100.0, 101.0, 100.0, 101.0,
                    10.0, 11.0, 0.0, 1.0,    110.0, 111.0, 100.0, 101.0,
                    20.0, 21.0, 0.0, 1.0,    120.0, 121.0, 100.0, 101.0];
        assert_eq!(rows, want);
    }
}
