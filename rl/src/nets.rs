//! The burn networks: a dense layer, the MLP actor-critic and the graph actor-critic — the
//! reference implementation of the fused kernels in [`crate::kernel`] and the weight format of
//! checkpoints (burn records).
//!
//! Both produce, for a batch of `B` observations, the Gaussian mean `[B, nu]`, the per-action
//! log-std `[nu]` (state-independent, learned) and the value `[B]`. Their parameters are built
//! from (and read back into) the flat buffer of [`crate::arch`], whose order is the field order
//! of these modules.
//!
//! The graph network works on node-major rows: row `n·B + b` holds node `n` of sample `b`, so
//! one `[N, N] × [N, B·D]` matmul aggregates messages along tree edges for the whole batch
//! (every sample of a batch shares one tree).

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Device, Int, Tensor, TensorData, activation};
use tasks::{GraphSpec, MAX_ACTUATORS_PER_NODE};

use crate::arch::{DenseAt, NetShape, Nets, TrunkAt};
use crate::config::Activation;

/// A fully connected layer `y = x·W + b` with `W: [in, out]`.
#[derive(Module, Debug)]
pub struct Dense {
    /// Weight `[in, out]`.
    pub weight: Param<Tensor<2>>,
    /// Bias `[out]`.
    pub bias: Param<Tensor<1>>,
}

impl Dense {
    /// The layer at `at` in the flat parameters `p`.
    pub fn from_flat(p: &[f32], at: &DenseAt, device: &Device) -> Self {
        let w = TensorData::new(at.weight(p).to_vec(), [at.inp, at.out]);
        let b = TensorData::new(at.bias(p).to_vec(), [at.out]);
        Dense {
            weight: Param::from_tensor(Tensor::from_data(w, device)),
            bias: Param::from_tensor(Tensor::from_data(b, device)),
        }
    }

    /// Applies the layer to `[rows, in]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        burn::tensor::module::linear(x, self.weight.val(), Some(self.bias.val()))
    }
}

fn dense_stack(p: &[f32], layers: &[DenseAt], device: &Device) -> Vec<Dense> {
    layers
        .iter()
        .map(|at| Dense::from_flat(p, at, device))
        .collect()
}

fn param1(v: &[f32], device: &Device) -> Param<Tensor<1>> {
    Param::from_tensor(Tensor::from_data(
        TensorData::new(v.to_vec(), [v.len()]),
        device,
    ))
}

/// Applies `act` elementwise.
///
/// `tanh` is our fused op ([`crate::fused::tanh`]: one vectorised loop forward, `g·(1 − y²)`
/// backward): flex's own `tanh` calls libm's scalar `tanhf` and `2·σ(2x) − 1` its scalar
/// `expf`, which profiling showed to dominate PPO time on these small networks.
fn apply(act: Activation, x: Tensor<2>) -> Tensor<2> {
    match act {
        Activation::Tanh => crate::fused::tanh(x),
        Activation::Relu => activation::relu(x),
    }
}

/// A stack of dense layers with `act` between them (none after the last).
fn run_stack(layers: &[Dense], act: Activation, mut x: Tensor<2>) -> Tensor<2> {
    let last = layers.len().saturating_sub(1);
    for (i, layer) in layers.iter().enumerate() {
        x = layer.forward(x);
        if i < last {
            x = apply(act, x);
        }
    }
    x
}

/// Reads a float tensor back into a `Vec<f32>`.
pub(crate) fn to_vec<const D: usize>(t: Tensor<D>) -> crate::error::Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| crate::error::RlError::Backend(format!("{e:?}")))
}

/// Width of a graph network's node rows: the node's features, plus the root's when
/// `root_input` is set.
pub fn graph_input_dim(node_dim: usize, root_input: bool) -> usize {
    if root_input { 2 * node_dim } else { node_dim }
}

/// MLP actor-critic on the flat observation.
#[derive(Module, Debug)]
pub struct MlpNet {
    /// Actor layers (`flat_dim → … → nu`).
    pub actor: Vec<Dense>,
    /// Critic layers (`flat_dim → … → 1`).
    pub critic: Vec<Dense>,
    /// Log-std per action `[nu]`.
    pub log_std: Param<Tensor<1>>,
    /// Hidden non-linearity.
    #[module(skip)]
    pub act: Activation,
}

impl MlpNet {
    /// The network with the flat parameters `p` of an MLP `layout`.
    fn from_flat(
        p: &[f32],
        actor: &[DenseAt],
        critic: &[DenseAt],
        log_std: &[f32],
        act: Activation,
        device: &Device,
    ) -> Self {
        MlpNet {
            actor: dense_stack(p, actor, device),
            critic: dense_stack(p, critic, device),
            log_std: param1(log_std, device),
            act,
        }
    }

    /// `x: [B, flat_dim]` → (mean `[B, nu]`, log-std `[nu]`, value `[B]`).
    pub fn forward(&self, x: Tensor<2>) -> (Tensor<2>, Tensor<1>, Tensor<1>) {
        let mean = run_stack(&self.actor, self.act, x.clone());
        let value = run_stack(&self.critic, self.act, x).squeeze_dim::<1>(1);
        (mean, self.log_std.val(), value)
    }

    /// Inputs the network was built for.
    pub fn input_dim(&self) -> usize {
        self.actor[0].weight.lazy_shape()[0]
    }

    /// Actions the network was built for.
    pub fn action_dim(&self) -> usize {
        self.log_std.lazy_shape()[0]
    }
}

/// Per-node encoder plus `rounds` message-passing layers with shared weights.
#[derive(Module, Debug)]
pub struct GnnTrunk {
    /// `input_dim → D`.
    pub encoder: Dense,
    /// One layer per round: `[h, mean of children, parent] (3D) → D`.
    pub rounds: Vec<Dense>,
}

impl GnnTrunk {
    fn from_flat(p: &[f32], t: &TrunkAt, device: &Device) -> Self {
        GnnTrunk {
            encoder: Dense::from_flat(p, &t.encoder, device),
            rounds: dense_stack(p, &t.rounds, device),
        }
    }

    /// `x: [N·B, input_dim]` (node-major) → node embeddings `[N·B, D]`.
    fn forward(
        &self,
        x: Tensor<2>,
        tree: &TreeTensors,
        batch: usize,
        act: Activation,
    ) -> Tensor<2> {
        let mut h = apply(act, self.encoder.forward(x));
        for layer in &self.rounds {
            let from_children = propagate(&tree.child_mean, h.clone(), tree.n_nodes, batch);
            let from_parent = propagate(&tree.parent, h.clone(), tree.n_nodes, batch);
            let z = Tensor::cat(vec![h, from_children, from_parent], 1);
            h = apply(act, layer.forward(z));
        }
        h
    }
}

/// `m: [N, N]` applied along the node axis of node-major rows `h: [N·B, D]`.
fn propagate(m: &Tensor<2>, h: Tensor<2>, n: usize, batch: usize) -> Tensor<2> {
    let d = h.dims()[1];
    m.clone()
        .matmul(h.reshape([n, batch * d]))
        .reshape([n * batch, d])
}

/// The tree of one robot as tensors on a device.
#[derive(Debug, Clone)]
pub struct TreeTensors {
    /// Number of nodes.
    pub n_nodes: usize,
    /// `[N, N]`: row i averages the children of node i (zero row for leaves).
    pub child_mean: Tensor<2>,
    /// `[N, N]`: row i selects the parent of node i (zero row for roots).
    pub parent: Tensor<2>,
    /// For each actuator: (node, slot) in the per-node action head.
    pub actuator_slot: Vec<(usize, usize)>,
    /// `[nu]` slot of each actuator (indexes the per-slot log-std).
    pub slot_index: Tensor<1, Int>,
}

impl TreeTensors {
    /// Builds the tensors of `graph` on `device`.
    pub fn new(graph: &GraphSpec, device: &Device) -> Self {
        let n = graph.n_nodes;
        let mut child = vec![0.0f32; n * n];
        let mut parent = vec![0.0f32; n * n];
        let mut nchild = vec![0usize; n];
        for (i, p) in graph.parent.iter().enumerate() {
            if let Some(p) = *p {
                nchild[p] += 1;
                parent[i * n + p] = 1.0;
            }
        }
        for (i, p) in graph.parent.iter().enumerate() {
            if let Some(p) = *p {
                child[p * n + i] = 1.0 / nchild[p] as f32;
            }
        }
        let slots: Vec<i64> = graph.actuator_slot.iter().map(|&(_, s)| s as i64).collect();
        let nu = slots.len();
        TreeTensors {
            n_nodes: n,
            child_mean: Tensor::from_data(TensorData::new(child, [n, n]), device),
            parent: Tensor::from_data(TensorData::new(parent, [n, n]), device),
            actuator_slot: graph.actuator_slot.clone(),
            slot_index: Tensor::from_data(TensorData::new(slots, [nu]), device),
        }
    }

    /// Flat indices into the `[N·B·S]` head output that gather each sample's actions, `[B·nu]`.
    fn gather_index(&self, batch: usize, device: &Device) -> Tensor<1, Int> {
        let nu = self.actuator_slot.len();
        let s = MAX_ACTUATORS_PER_NODE;
        let mut idx = Vec::with_capacity(batch * nu);
        for b in 0..batch {
            for &(node, slot) in &self.actuator_slot {
                idx.push(((node * batch + b) * s + slot) as i64);
            }
        }
        Tensor::from_data(TensorData::new(idx, [batch * nu]), device)
    }
}

/// Graph actor-critic: per-node encoder, shared message passing, per-node action head of
/// width [`MAX_ACTUATORS_PER_NODE`], value from the root and the mean of all nodes.
#[derive(Module, Debug)]
pub struct GraphNet {
    /// Actor trunk.
    pub actor: GnnTrunk,
    /// Per-node action head `D → D → MAX_ACTUATORS_PER_NODE`.
    pub actor_head: Vec<Dense>,
    /// Critic trunk (`None`: the critic reads the actor's trunk).
    pub critic: Option<GnnTrunk>,
    /// Value head on `[root, mean over nodes]` (`2D → D → 1`).
    pub value_head: Vec<Dense>,
    /// Log-std per head slot `[MAX_ACTUATORS_PER_NODE]`.
    pub log_std: Param<Tensor<1>>,
    /// Hidden non-linearity.
    #[module(skip)]
    pub act: Activation,
}

impl GraphNet {
    /// Inputs per node row the network was built for.
    pub fn input_dim(&self) -> usize {
        self.actor.encoder.weight.lazy_shape()[0]
    }

    /// `x: [N·B, input_dim]` node-major → (mean `[B, nu]`, log-std `[nu]`, value `[B]`).
    pub fn forward(
        &self,
        x: Tensor<2>,
        tree: &TreeTensors,
        batch: usize,
    ) -> (Tensor<2>, Tensor<1>, Tensor<1>) {
        let device = x.device();
        let n = tree.n_nodes;
        let nu = tree.actuator_slot.len();
        let ha = self.actor.forward(x.clone(), tree, batch, self.act);
        let hc = match &self.critic {
            Some(critic) => critic.forward(x, tree, batch, self.act),
            None => ha.clone(),
        };
        let head = run_stack(&self.actor_head, self.act, ha); // [N·B, S]
        let flat = head.reshape([n * batch * MAX_ACTUATORS_PER_NODE]);
        let mean = flat
            .select(0, tree.gather_index(batch, &device))
            .reshape([batch, nu]);
        let log_std = self.log_std.val().select(0, tree.slot_index.clone());

        let d = hc.dims()[1];
        let root = hc.clone().slice([0..batch, 0..d]);
        let pooled = hc.reshape([n, batch * d]).mean_dim(0).reshape([batch, d]);
        let value = run_stack(
            &self.value_head,
            self.act,
            Tensor::cat(vec![root, pooled], 1),
        )
        .squeeze_dim::<1>(1);
        (mean, log_std, value)
    }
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
    pub fn kind(&self) -> crate::config::PolicyKind {
        match self {
            PolicyNet::Mlp(_) => crate::config::PolicyKind::Mlp,
            PolicyNet::Graph(_) => crate::config::PolicyKind::Graph,
        }
    }

    /// The burn network of `shape` with the flat parameters `params` on `device`.
    ///
    /// # Panics
    /// If `params` is not `shape.layout().len` long.
    pub fn from_flat(shape: &NetShape, act: Activation, params: &[f32], device: &Device) -> Self {
        let layout = shape.layout();
        assert_eq!(
            params.len(),
            layout.len,
            "parameters do not match the shape"
        );
        let log_std = &params[layout.log_std.clone()];
        match &layout.nets {
            Nets::Mlp { actor, critic } => PolicyNet::Mlp(MlpNet::from_flat(
                params, actor, critic, log_std, act, device,
            )),
            Nets::Graph(g) => PolicyNet::Graph(GraphNet {
                actor: GnnTrunk::from_flat(params, &g.actor, device),
                actor_head: dense_stack(params, &g.head, device),
                critic: g
                    .critic
                    .as_ref()
                    .map(|c| GnnTrunk::from_flat(params, c, device)),
                value_head: dense_stack(params, &g.value, device),
                log_std: param1(log_std, device),
                act,
            }),
        }
    }

    /// Every parameter, in the flat layout's order (the modules' field order).
    pub fn to_flat(&self) -> Vec<f32> {
        let mut out = Flatten {
            grads: None,
            out: Vec::with_capacity(self.num_params()),
        };
        self.visit(&mut out);
        out.out
    }

    /// The gradient of every parameter in `grads` (0 where it has none), in the flat layout's
    /// order.
    pub fn grads_to_flat(&self, grads: &GradientsParams) -> Vec<f32> {
        let mut out = Flatten {
            grads: Some(grads),
            out: Vec::with_capacity(self.num_params()),
        };
        self.visit(&mut out);
        out.out
    }

    /// Runs the network on prepared features (`[B, flat]` for the MLP, node-major rows for the
    /// graph network).
    pub fn forward(
        &self,
        x: Tensor<2>,
        tree: Option<&TreeTensors>,
        batch: usize,
    ) -> (Tensor<2>, Tensor<1>, Tensor<1>) {
        match (self, tree) {
            (PolicyNet::Mlp(net), _) => net.forward(x),
            (PolicyNet::Graph(net), Some(tree)) => net.forward(x, tree, batch),
            (PolicyNet::Graph(_), None) => unreachable!("graph networks always run with a tree"),
        }
    }
}

/// Appends every float parameter (or its gradient) in visiting order.
struct Flatten<'a> {
    grads: Option<&'a GradientsParams>,
    out: Vec<f32>,
}

impl ModuleVisitor for Flatten<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let n = param.lazy_shape().num_elements();
        let t = match self.grads {
            None => Some(param.val()),
            Some(g) => g.get::<D>(param.id),
        };
        match t.map(|t| t.into_data().try_into_vec::<f32>()) {
            Some(Ok(v)) => self.out.extend_from_slice(&v),
            _ => self.out.extend(std::iter::repeat_n(0.0, n)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph() -> GraphSpec {
        // 0 ─┬─ 1 ── 3
        //    └─ 2
        GraphSpec {
            n_nodes: 4,
            node_dim: 2,
            parent: vec![None, Some(0), Some(0), Some(1)],
            depth: vec![0, 1, 1, 2],
            max_actuators_per_node: 3,
            actuator_slot: vec![(1, 0), (2, 2), (2, 1), (3, 0)],
        }
    }

    #[test]
    fn tree_matrices_average_children_and_pick_parents() {
        let dev = Device::flex();
        let t = TreeTensors::new(&graph(), &dev);
        let child = to_vec(t.child_mean.clone()).unwrap();
        let parent = to_vec(t.parent.clone()).unwrap();
        #[rustfmt::skip]
        let want_child = [0.0, 0.5, 0.5, 0.0,
                          0.0, 0.0, 0.0, 1.0,
                          0.0, 0.0, 0.0, 0.0,
                          0.0, 0.0, 0.0, 0.0];
        #[rustfmt::skip]
        let want_parent = [0.0, 0.0, 0.0, 0.0,
                           1.0, 0.0, 0.0, 0.0,
                           1.0, 0.0, 0.0, 0.0,
                           0.0, 1.0, 0.0, 0.0];
        assert_eq!(child, want_child);
        assert_eq!(parent, want_parent);
        // Propagation over node-major rows moves whole node blocks: batch 2, D 1.
        let h = Tensor::<2>::from_data(
            TensorData::new(vec![1.0f32, 10.0, 2.0, 20.0, 3.0, 30.0, 4.0, 40.0], [8, 1]),
            &dev,
        );
        let up = to_vec(propagate(&t.child_mean, h.clone(), 4, 2)).unwrap();
        assert_eq!(up, [2.5, 25.0, 4.0, 40.0, 0.0, 0.0, 0.0, 0.0]);
        let down = to_vec(propagate(&t.parent, h, 4, 2)).unwrap();
        assert_eq!(down, [0.0, 0.0, 1.0, 10.0, 1.0, 10.0, 2.0, 20.0]);
    }

    #[test]
    fn gather_index_reads_each_actuators_node_and_slot() {
        let dev = Device::flex();
        let t = TreeTensors::new(&graph(), &dev);
        let batch = 2;
        // Head output value = 100·node + 10·sample + slot, node-major rows of 3 slots.
        let mut head = Vec::new();
        for node in 0..4 {
            for b in 0..batch {
                for s in 0..3 {
                    head.push((100 * node + 10 * b + s) as f32);
                }
            }
        }
        let flat = Tensor::<1>::from_data(TensorData::new(head, [4 * batch * 3]), &dev);
        let got = to_vec(flat.select(0, t.gather_index(batch, &dev))).unwrap();
        assert_eq!(
            got,
            [100.0, 202.0, 201.0, 300.0, 110.0, 212.0, 211.0, 310.0]
        );
    }
}
