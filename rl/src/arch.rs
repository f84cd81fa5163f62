//! The shape of a policy network and where each of its parameters lives in one flat `f32`
//! buffer (the layout the fused kernels, the fused Adam and the checkpoint conversion share).
//!
//! Order of the parameters = the field order of the burn modules in [`crate::nets`] (each dense
//! layer: weight `[in, out]` row-major, then bias `[out]`; the log-std last), which is also the
//! order in which [`init`] draws them, so a seed gives the same initial network as the burn
//! constructors did.

use rand_chacha::ChaCha8Rng;
use tasks::MAX_ACTUATORS_PER_NODE;

use crate::config::{Activation, PolicyKind, PpoConfig};
use crate::init::orthogonal;

/// Gain of the policy-mean output layer (small, so initial actions are near zero).
const POLICY_OUT_GAIN: f64 = 0.01;
/// Gain of every hidden layer (cleanrl's `layer_init`).
const HIDDEN_GAIN: f64 = std::f64::consts::SQRT_2;

/// Architecture of a policy network: everything that fixes its parameter count and layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NetShape {
    /// Actor `input → hidden × layers → actions` and critic `input → hidden × layers → 1`.
    Mlp {
        /// Flat observation features.
        input: usize,
        /// Actions.
        actions: usize,
        /// Width of every hidden layer.
        hidden: usize,
        /// Hidden layers of actor and critic.
        layers: usize,
    },
    /// Per-node encoder, `rounds` message-passing layers, per-node action head, value head on
    /// `[root, mean of nodes]` (see [`crate::nets::GraphNet`]).
    Graph {
        /// Features of one node row.
        input: usize,
        /// Width `D` of the node embeddings.
        hidden: usize,
        /// Message-passing rounds.
        rounds: usize,
        /// Actor and critic share one trunk.
        shared_trunk: bool,
    },
}

impl NetShape {
    /// The shape `config` gives a network of `kind` on a robot with `flat_dim` flat features,
    /// `node_dim` features per node and `actions` actions.
    pub fn new(
        kind: PolicyKind,
        config: &PpoConfig,
        flat_dim: usize,
        node_dim: usize,
        actions: usize,
    ) -> Self {
        match kind {
            PolicyKind::Mlp => NetShape::Mlp {
                input: flat_dim,
                actions,
                hidden: config.hidden_size,
                layers: config.mlp_layers,
            },
            PolicyKind::Graph => NetShape::Graph {
                input: crate::nets::graph_input_dim(node_dim, config.gnn_root_input),
                hidden: config.hidden_size,
                rounds: config.gnn_rounds,
                shared_trunk: config.gnn_shared_trunk,
            },
        }
    }

    /// MLP or graph.
    pub fn kind(&self) -> PolicyKind {
        match self {
            NetShape::Mlp { .. } => PolicyKind::Mlp,
            NetShape::Graph { .. } => PolicyKind::Graph,
        }
    }

    /// Inputs per sample (MLP) or per node row (graph).
    pub fn input_dim(&self) -> usize {
        match *self {
            NetShape::Mlp { input, .. } | NetShape::Graph { input, .. } => input,
        }
    }

    /// Where every parameter lives.
    pub fn layout(&self) -> Layout {
        let mut at = Alloc(0);
        match *self {
            NetShape::Mlp {
                input,
                actions,
                hidden,
                layers,
            } => {
                let actor = at.stack(input, hidden, layers, actions);
                let critic = at.stack(input, hidden, layers, 1);
                let log_std = at.take(actions);
                Layout {
                    len: at.0,
                    nets: Nets::Mlp { actor, critic },
                    log_std,
                }
            }
            NetShape::Graph {
                input,
                hidden,
                rounds,
                shared_trunk,
            } => {
                let actor = at.trunk(input, hidden, rounds);
                let head = at.stack(hidden, hidden, 1, MAX_ACTUATORS_PER_NODE);
                let critic = (!shared_trunk).then(|| at.trunk(input, hidden, rounds));
                let value = at.stack(2 * hidden, hidden, 1, 1);
                let log_std = at.take(MAX_ACTUATORS_PER_NODE);
                Layout {
                    len: at.0,
                    nets: Nets::Graph(GraphAt {
                        actor,
                        head,
                        critic,
                        value,
                    }),
                    log_std,
                }
            }
        }
    }
}

/// One dense layer `y = x·W + b`: `W` `[inp, out]` row-major at `w`, `b` `[out]` at `b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DenseAt {
    /// Offset of the weight.
    pub w: usize,
    /// Offset of the bias.
    pub b: usize,
    /// Input width.
    pub inp: usize,
    /// Output width.
    pub out: usize,
}

impl DenseAt {
    /// The weight in `p`.
    pub fn weight<'a>(&self, p: &'a [f32]) -> &'a [f32] {
        &p[self.w..self.w + self.inp * self.out]
    }

    /// The bias in `p`.
    pub fn bias<'a>(&self, p: &'a [f32]) -> &'a [f32] {
        &p[self.b..self.b + self.out]
    }
}

/// A graph trunk: encoder `input → D`, then one `3D → D` layer per round.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrunkAt {
    /// Per-node encoder.
    pub encoder: DenseAt,
    /// Message-passing layers.
    pub rounds: Vec<DenseAt>,
}

/// The dense layers of a network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Nets {
    /// MLP actor and critic stacks.
    Mlp {
        /// Actor layers.
        actor: Vec<DenseAt>,
        /// Critic layers.
        critic: Vec<DenseAt>,
    },
    /// Graph network.
    Graph(GraphAt),
}

/// The dense layers of a graph network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GraphAt {
    /// Actor trunk.
    pub actor: TrunkAt,
    /// Per-node action head `D → D → MAX_ACTUATORS_PER_NODE`.
    pub head: Vec<DenseAt>,
    /// Critic trunk (`None`: shared with the actor).
    pub critic: Option<TrunkAt>,
    /// Value head `2D → D → 1`.
    pub value: Vec<DenseAt>,
}

/// Offsets of every parameter of a network in its flat buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Total number of parameters.
    pub len: usize,
    /// The dense layers.
    pub nets: Nets,
    /// The log-std vector (per action for the MLP, per head slot for the graph).
    pub log_std: std::ops::Range<usize>,
}

impl Layout {
    /// Every dense layer with a name (`actor.encoder`, `actor.round0`, `head1`, `critic0`, …),
    /// in layout order.
    pub fn named_layers(&self) -> Vec<(String, DenseAt)> {
        self.layers_with_gain()
            .into_iter()
            .map(|(name, d, _)| (name, d))
            .collect()
    }

    /// Every dense layer in layout order with its name and its initial orthogonal gain: √2
    /// for hidden layers, [`POLICY_OUT_GAIN`] for the policy output, 1 for the value output
    /// (cleanrl's `layer_init`).
    fn layers_with_gain(&self) -> Vec<(String, DenseAt, f64)> {
        let mut out = Vec::new();
        match &self.nets {
            Nets::Mlp { actor, critic } => {
                push_stack(&mut out, "actor", actor, POLICY_OUT_GAIN);
                push_stack(&mut out, "critic", critic, 1.0);
            }
            Nets::Graph(g) => {
                push_trunk(&mut out, "actor", &g.actor);
                push_stack(&mut out, "head", &g.head, POLICY_OUT_GAIN);
                if let Some(c) = &g.critic {
                    push_trunk(&mut out, "critic", c);
                }
                push_stack(&mut out, "value", &g.value, 1.0);
            }
        }
        out
    }
}

/// A stack's layers: hidden ones with gain √2, the last with `out_gain`.
fn push_stack(
    out: &mut Vec<(String, DenseAt, f64)>,
    name: &str,
    layers: &[DenseAt],
    out_gain: f64,
) {
    let last = layers.len().saturating_sub(1);
    for (i, d) in layers.iter().enumerate() {
        let gain = if i == last { out_gain } else { HIDDEN_GAIN };
        out.push((format!("{name}{i}"), *d, gain));
    }
}

/// A trunk's layers, all hidden (gain √2).
fn push_trunk(out: &mut Vec<(String, DenseAt, f64)>, name: &str, t: &TrunkAt) {
    out.push((format!("{name}.encoder"), t.encoder, HIDDEN_GAIN));
    for (i, d) in t.rounds.iter().enumerate() {
        out.push((format!("{name}.round{i}"), *d, HIDDEN_GAIN));
    }
}

/// Hands out consecutive offsets.
struct Alloc(usize);

impl Alloc {
    fn take(&mut self, n: usize) -> std::ops::Range<usize> {
        let r = self.0..self.0 + n;
        self.0 += n;
        r
    }

    fn dense(&mut self, inp: usize, out: usize) -> DenseAt {
        let w = self.take(inp * out).start;
        let b = self.take(out).start;
        DenseAt { w, b, inp, out }
    }

    /// `inp → hidden × layers → out`.
    fn stack(&mut self, inp: usize, hidden: usize, layers: usize, out: usize) -> Vec<DenseAt> {
        let mut v = Vec::with_capacity(layers + 1);
        let mut width = inp;
        for _ in 0..layers {
            v.push(self.dense(width, hidden));
            width = hidden;
        }
        v.push(self.dense(width, out));
        v
    }

    fn trunk(&mut self, inp: usize, d: usize, rounds: usize) -> TrunkAt {
        TrunkAt {
            encoder: self.dense(inp, d),
            rounds: (0..rounds).map(|_| self.dense(3 * d, d)).collect(),
        }
    }
}

/// Fresh parameters for `shape`: orthogonal weights (gain √2, policy output 0.01, value output
/// 1), zero biases, log-std `init_log_std`; drawn from `rng` in layout order.
pub fn init(shape: &NetShape, init_log_std: f64, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let layout = shape.layout();
    let mut p = vec![0.0f32; layout.len];
    for (_, at, gain) in layout.layers_with_gain() {
        let w = orthogonal(at.inp, at.out, gain, rng);
        p[at.w..at.w + w.len()].copy_from_slice(&w);
        p[at.b..at.b + at.out].fill(0.0);
    }
    p[layout.log_std.clone()].fill(init_log_std as f32);
    p
}

/// A network: its shape, non-linearity and parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct NetParams {
    /// Architecture.
    pub shape: NetShape,
    /// Hidden non-linearity.
    pub act: Activation,
    /// Every parameter, in [`NetShape::layout`] order.
    pub params: Vec<f32>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn layouts_tile_the_buffer_without_gaps() {
        let shapes = [
            NetShape::Mlp {
                input: 11,
                actions: 3,
                hidden: 64,
                layers: 2,
            },
            NetShape::Graph {
                input: 49,
                hidden: 64,
                rounds: 3,
                shared_trunk: false,
            },
            NetShape::Graph {
                input: 49,
                hidden: 32,
                rounds: 2,
                shared_trunk: true,
            },
        ];
        for shape in shapes {
            let l = shape.layout();
            let mut ranges = vec![l.log_std.clone()];
            for (_, d) in l.named_layers() {
                ranges.push(d.w..d.w + d.inp * d.out);
                ranges.push(d.b..d.b + d.out);
            }
            ranges.sort_by_key(|r| r.start);
            let mut end = 0;
            for r in &ranges {
                assert_eq!(r.start, end, "{shape:?}");
                end = r.end;
            }
            assert_eq!(end, l.len);
        }
        // The hopper graph network of the docs: 93 191 parameters with two trunks.
        let hopper = NetShape::Graph {
            input: 49,
            hidden: 64,
            rounds: 3,
            shared_trunk: false,
        };
        assert_eq!(hopper.layout().len, 93_191);
    }

    #[test]
    fn init_is_seeded_and_sets_log_std() {
        let shape = NetShape::Mlp {
            input: 5,
            actions: 2,
            hidden: 8,
            layers: 2,
        };
        let a = init(&shape, -0.5, &mut ChaCha8Rng::seed_from_u64(1));
        let b = init(&shape, -0.5, &mut ChaCha8Rng::seed_from_u64(1));
        let c = init(&shape, -0.5, &mut ChaCha8Rng::seed_from_u64(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        let l = shape.layout();
        assert_eq!(&a[l.log_std], &[-0.5, -0.5]);
    }
}
