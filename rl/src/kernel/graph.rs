//! The graph actor-critic on node-major rows (row `node·B + b` is node `node` of sample `b`).
//!
//! A message-passing round computes `h_i ← act([h_i, mean_{c ∈ children(i)} h_c,
//! h_parent(i)]·W + b)`, which is `h·W_s + C(h·W_c) + P(h·W_p) + b` with `W = [W_s; W_c; W_p]`:
//! the same function (and the same weights) as the burn network's concatenation, but the
//! child mean and the parent row are gathered along the tree's edges (O(N·B·D)) instead of
//! dense `[N, N]` products, into one `[N·B, 3D]` buffer that one matrix product with the
//! stored `[3D, D]` weight consumes (one product with depth 3D is faster than three of depth D).

use tasks::{GraphSpec, MAX_ACTUATORS_PER_NODE};

use super::{
    Heads, Net, OutputGrads, Workspace, dense_backward, dense_forward, stack_backward,
    stack_forward,
};
use crate::arch::{GraphAt, TrunkAt};
use crate::linalg::{act_backward, axpy, ensure};

/// A robot's kinematic tree as the kernels use it.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// Nodes (bodies).
    pub n: usize,
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    /// `(node, slot)` of each actuator in the per-node action head.
    actuator_slot: Vec<(usize, usize)>,
}

impl Tree {
    /// The tree of `graph` (indices already checked by the policy).
    pub fn new(graph: &GraphSpec) -> Self {
        let n = graph.n_nodes;
        let mut children = vec![Vec::new(); n];
        for (i, p) in graph.parent.iter().enumerate() {
            if let Some(p) = *p {
                children[p].push(i);
            }
        }
        Tree {
            n,
            parent: graph.parent.clone(),
            children,
            actuator_slot: graph.actuator_slot.clone(),
        }
    }

    /// Actions.
    pub fn actions(&self) -> usize {
        self.actuator_slot.len()
    }

    /// `z[row] = [h[row], mean of the children's rows, the parent's row]` (zeros where there
    /// are none).
    fn mix(&self, h: &[f32], batch: usize, d: usize, z: &mut Vec<f32>) {
        ensure(z, self.n * batch * 3 * d);
        for i in 0..self.n {
            let kids = &self.children[i];
            let inv = 1.0 / kids.len().max(1) as f32;
            for b in 0..batch {
                let row = i * batch + b;
                let zr = &mut z[row * 3 * d..(row + 1) * 3 * d];
                let (zs, rest) = zr.split_at_mut(d);
                let (zc, zp) = rest.split_at_mut(d);
                zs.copy_from_slice(&h[row * d..(row + 1) * d]);
                zc.fill(0.0);
                for &c in kids {
                    let cr = c * batch + b;
                    axpy(zc, inv, &h[cr * d..(cr + 1) * d]);
                }
                match self.parent[i] {
                    Some(p) => {
                        let pr = p * batch + b;
                        zp.copy_from_slice(&h[pr * d..(pr + 1) * d]);
                    }
                    None => zp.fill(0.0),
                }
            }
        }
    }

    /// The transpose of [`Tree::mix`]: `dh = ∂L/∂h` from `dz = ∂L/∂z`.
    fn unmix(&self, dz: &[f32], batch: usize, d: usize, dh: &mut Vec<f32>) {
        ensure(dh, self.n * batch * d);
        for i in 0..self.n {
            for b in 0..batch {
                let row = i * batch + b;
                let out = &mut dh[row * d..(row + 1) * d];
                out.copy_from_slice(&dz[row * 3 * d..row * 3 * d + d]);
                if let Some(p) = self.parent[i] {
                    let inv = 1.0 / self.children[p].len() as f32;
                    let pr = p * batch + b;
                    axpy(out, inv, &dz[pr * 3 * d + d..pr * 3 * d + 2 * d]);
                }
                for &c in &self.children[i] {
                    let cr = c * batch + b;
                    axpy(out, 1.0, &dz[cr * 3 * d + 2 * d..(cr + 1) * 3 * d]);
                }
            }
        }
    }

    /// `vin[b] = [h[root row of b], mean over nodes of h[· of b]]` `[B, 2D]`.
    fn pool(&self, h: &[f32], batch: usize, d: usize, vin: &mut Vec<f32>) {
        ensure(vin, batch * 2 * d);
        let inv = 1.0 / self.n as f32;
        for b in 0..batch {
            let (root, mean) = vin[b * 2 * d..(b + 1) * 2 * d].split_at_mut(d);
            root.copy_from_slice(&h[b * d..(b + 1) * d]);
            mean.fill(0.0);
            for node in 0..self.n {
                let r = node * batch + b;
                axpy(mean, 1.0, &h[r * d..(r + 1) * d]);
            }
            mean.iter_mut().for_each(|v| *v *= inv);
        }
    }

    /// Adds the transpose of [`Tree::pool`] applied to `dvin` into `dh`.
    fn unpool(&self, dvin: &[f32], batch: usize, d: usize, dh: &mut [f32]) {
        let inv = 1.0 / self.n as f32;
        for b in 0..batch {
            let (droot, dmean) = dvin[b * 2 * d..(b + 1) * 2 * d].split_at(d);
            axpy(&mut dh[b * d..(b + 1) * d], 1.0, droot);
            for node in 0..self.n {
                let r = node * batch + b;
                axpy(&mut dh[r * d..(r + 1) * d], inv, dmean);
            }
        }
    }

    /// Index of actuator `k` of sample `b` in the `[N·B, S]` head output.
    fn head_index(&self, k: usize, b: usize, batch: usize) -> usize {
        let (node, slot) = self.actuator_slot[k];
        (node * batch + b) * MAX_ACTUATORS_PER_NODE + slot
    }
}

/// Activations of one trunk: `h[0]` after the encoder, `h[r + 1]` after round `r`, `z[r]` the
/// mixed input of round `r`.
#[derive(Debug, Default, Clone)]
struct TrunkBufs {
    h: Vec<Vec<f32>>,
    z: Vec<Vec<f32>>,
}

impl TrunkBufs {
    fn out(&self) -> &[f32] {
        self.h.last().map_or(&[], Vec::as_slice)
    }
}

/// Buffers of the graph network.
#[derive(Debug, Default, Clone)]
pub(super) struct GraphBufs {
    actor: TrunkBufs,
    critic: TrunkBufs,
    head: Vec<Vec<f32>>,
    vin: Vec<f32>,
    value: Vec<Vec<f32>>,
    dhead: Vec<f32>,
    dh_actor: Vec<f32>,
    dh_critic: Vec<f32>,
    dvin: Vec<f32>,
    dz: Vec<f32>,
}

fn trunk_forward(net: &Net<'_>, t: &TrunkAt, x: &[f32], batch: usize, bufs: &mut TrunkBufs) {
    let (p, act, tree) = (net.params, net.act, tree(net));
    let rows = tree.n * batch;
    let d = t.encoder.out;
    bufs.h.resize_with(t.rounds.len() + 1, Vec::new);
    bufs.z.resize_with(t.rounds.len(), Vec::new);
    dense_forward(p, &t.encoder, x, rows, &mut bufs.h[0], Some(act));
    for (r, at) in t.rounds.iter().enumerate() {
        tree.mix(&bufs.h[r], batch, d, &mut bufs.z[r]);
        dense_forward(p, at, &bufs.z[r], rows, &mut bufs.h[r + 1], Some(act));
    }
}

/// Backward through a trunk from `dh = ∂L/∂(trunk output)` (consumed).
#[allow(clippy::too_many_arguments)]
fn trunk_backward(
    net: &Net<'_>,
    t: &TrunkAt,
    x: &[f32],
    batch: usize,
    bufs: &TrunkBufs,
    dh: &mut Vec<f32>,
    dz: &mut Vec<f32>,
    grads: &mut [f32],
) {
    let (p, act, tree) = (net.params, net.act, tree(net));
    let rows = tree.n * batch;
    let d = t.encoder.out;
    for (r, at) in t.rounds.iter().enumerate().rev() {
        act_backward(dh, &bufs.h[r + 1], act);
        dense_backward(p, at, &bufs.z[r], rows, dh, grads, Some(dz));
        tree.unmix(dz, batch, d, dh);
    }
    act_backward(dh, &bufs.h[0], act);
    dense_backward(p, &t.encoder, x, rows, dh, grads, None);
}

/// The tree a graph network runs on.
fn tree<'a>(net: &Net<'a>) -> &'a Tree {
    net.tree
        .unwrap_or_else(|| unreachable!("graph networks always run with a tree"))
}

pub(super) fn forward(
    net: &Net<'_>,
    l: &GraphAt,
    x: &[f32],
    batch: usize,
    heads: Heads,
    ws: &mut Workspace,
) {
    let tree = tree(net);
    let (p, act) = (net.params, net.act);
    let rows = tree.n * batch;
    let g = &mut ws.graph;
    if heads.actor() || l.critic.is_none() {
        trunk_forward(net, &l.actor, x, batch, &mut g.actor);
    }
    if heads.actor() {
        stack_forward(p, &l.head, act, g.actor.out(), rows, &mut g.head);
        let out = &g.head[l.head.len() - 1];
        ws.mean.clear();
        for b in 0..batch {
            for k in 0..tree.actions() {
                ws.mean.push(out[tree.head_index(k, b, batch)]);
            }
        }
        ws.log_std.clear();
        let ls = &p[net.layout.log_std.clone()];
        ws.log_std
            .extend(tree.actuator_slot.iter().map(|&(_, s)| ls[s]));
    }
    if heads.critic() {
        let trunk = match &l.critic {
            Some(c) => {
                trunk_forward(net, c, x, batch, &mut g.critic);
                &g.critic
            }
            None => &g.actor,
        };
        tree.pool(trunk.out(), batch, l.actor.encoder.out, &mut g.vin);
        stack_forward(p, &l.value, act, &g.vin, batch, &mut g.value);
        ws.value.clear();
        ws.value.extend_from_slice(&g.value[l.value.len() - 1]);
    }
}

pub(super) fn backward(
    net: &Net<'_>,
    l: &GraphAt,
    x: &[f32],
    batch: usize,
    dout: &OutputGrads,
    ws: &mut Workspace,
    grads: &mut [f32],
) {
    let tree = tree(net);
    let (p, act) = (net.params, net.act);
    let rows = tree.n * batch;
    let d = l.actor.encoder.out;
    let (g, scratch) = (&mut ws.graph, &mut ws.scratch);

    g.dhead.clear();
    g.dhead.resize(rows * MAX_ACTUATORS_PER_NODE, 0.0);
    for b in 0..batch {
        for k in 0..tree.actions() {
            g.dhead[tree.head_index(k, b, batch)] += dout.mean[b * tree.actions() + k];
        }
    }
    let ls = net.layout.log_std.clone();
    grads[ls.clone()].fill(0.0);
    for (k, &(_, slot)) in tree.actuator_slot.iter().enumerate() {
        grads[ls.start + slot] += dout.log_std[k];
    }
    stack_backward(
        p,
        &l.head,
        act,
        g.actor.out(),
        rows,
        &g.head,
        &g.dhead,
        grads,
        scratch,
        Some(&mut g.dh_actor),
    );
    stack_backward(
        p,
        &l.value,
        act,
        &g.vin,
        batch,
        &g.value,
        &dout.value,
        grads,
        scratch,
        Some(&mut g.dvin),
    );
    match &l.critic {
        Some(c) => {
            g.dh_critic.clear();
            g.dh_critic.resize(rows * d, 0.0);
            tree.unpool(&g.dvin, batch, d, &mut g.dh_critic);
            trunk_backward(
                net,
                c,
                x,
                batch,
                &g.critic,
                &mut g.dh_critic,
                &mut g.dz,
                grads,
            );
        }
        None => tree.unpool(&g.dvin, batch, d, &mut g.dh_actor),
    }
    trunk_backward(
        net,
        &l.actor,
        x,
        batch,
        &g.actor,
        &mut g.dh_actor,
        &mut g.dz,
        grads,
    );
}
