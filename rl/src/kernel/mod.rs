//! Hand-written forward and backward passes of the policy networks over one flat parameter
//! buffer ([`crate::arch`]) and reusable buffers ([`Workspace`]): what training and rollouts
//! run. burn's modules ([`crate::nets`]) compute the same functions and stay the reference
//! (`rl/tests/kernel_vs_burn.rs` checks outputs and gradients against burn autodiff).
//!
//! Why by hand: the networks are small (widths 64–192, a few hundred to a few thousand rows per
//! minibatch), so burn's per-op costs (allocation, the autodiff graph, gradient visitors,
//! `Tensor::cat` copies, per-tensor Adam) were most of the update time of the MLP and a large
//! part of the graph network's. Here every layer is one matrix product plus one fused pass, and
//! nothing allocates once the buffers have grown to the batch size.

mod graph;
mod mlp;

pub use graph::Tree;

use crate::arch::{DenseAt, NetShape, Nets};
use crate::config::Activation;
use crate::linalg::{Op, act_backward, bias_act, col_sum, ensure, gemm};

/// Which outputs a forward pass computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heads {
    /// Mean and log-std only (the critic is skipped where it has its own layers).
    Actor,
    /// Value only (the actor is skipped where it has its own layers).
    Critic,
    /// Everything (training).
    Both,
}

impl Heads {
    fn actor(self) -> bool {
        self != Heads::Critic
    }

    fn critic(self) -> bool {
        self != Heads::Actor
    }
}

/// A network to run: shape, non-linearity, parameters and, for the graph, the robot's tree.
#[derive(Debug, Clone, Copy)]
pub struct Net<'a> {
    /// Architecture.
    pub shape: &'a NetShape,
    /// Where the parameters are (`shape.layout()`).
    pub layout: &'a crate::arch::Layout,
    /// Hidden non-linearity.
    pub act: Activation,
    /// Parameters.
    pub params: &'a [f32],
    /// The tree (graph networks only).
    pub tree: Option<&'a Tree>,
}

/// Buffers of one forward/backward pass, reused across calls (they only grow).
#[derive(Debug, Default, Clone)]
pub struct Workspace {
    /// Gaussian means `[B, nu]` of the last forward pass.
    pub mean: Vec<f32>,
    /// Log-std per action `[nu]`.
    pub log_std: Vec<f32>,
    /// Values `[B]`.
    pub value: Vec<f32>,
    mlp: mlp::MlpBufs,
    graph: graph::GraphBufs,
    scratch: Scratch,
}

/// Ping-pong buffers for backward passes through a stack of layers.
#[derive(Debug, Default, Clone)]
struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

/// Gradient of the loss with respect to the network's outputs.
#[derive(Debug, Clone, Default)]
pub struct OutputGrads {
    /// `∂L/∂mean` `[B, nu]`.
    pub mean: Vec<f32>,
    /// `∂L/∂log_std` per action `[nu]`.
    pub log_std: Vec<f32>,
    /// `∂L/∂value` `[B]`.
    pub value: Vec<f32>,
}

impl Net<'_> {
    /// Runs the network on `batch` samples. `x` is `[B, input]` for the MLP and node-major
    /// `[N·B, input]` rows for the graph network (`policy::graph_rows`). Results in
    /// `ws.mean`, `ws.log_std`, `ws.value` (those `heads` asks for).
    pub fn forward(&self, x: &[f32], batch: usize, heads: Heads, ws: &mut Workspace) {
        match &self.layout.nets {
            Nets::Mlp { actor, critic } => {
                mlp::forward(self, actor, critic, x, batch, heads, ws);
            }
            Nets::Graph(g) => graph::forward(self, g, x, batch, heads, ws),
        }
    }

    /// Gradient of the loss with respect to every parameter, written into `grads` (same layout
    /// as the parameters), after a [`Net::forward`] with [`Heads::Both`] on the same `x`.
    pub fn backward(
        &self,
        x: &[f32],
        batch: usize,
        dout: &OutputGrads,
        ws: &mut Workspace,
        grads: &mut [f32],
    ) {
        assert_eq!(grads.len(), self.layout.len);
        match &self.layout.nets {
            Nets::Mlp { actor, critic } => {
                mlp::backward(self, actor, critic, x, batch, dout, ws, grads);
            }
            Nets::Graph(g) => graph::backward(self, g, x, batch, dout, ws, grads),
        }
    }
}

/// `y = act(x·W + b)` on `rows` rows (`act = None`: linear).
fn dense_forward(
    p: &[f32],
    at: &DenseAt,
    x: &[f32],
    rows: usize,
    y: &mut Vec<f32>,
    act: Option<Activation>,
) {
    ensure(y, rows * at.out);
    gemm(
        rows,
        at.inp,
        at.out,
        x,
        Op::N,
        at.weight(p),
        Op::N,
        y,
        false,
    );
    bias_act(y, at.bias(p), act);
}

/// Gradients of one layer from `dy = ∂L/∂(x·W + b)`: `∂W = xᵀ·dy`, `∂b = Σ dy`, and, if
/// asked, `dx = dy·Wᵀ`.
fn dense_backward(
    p: &[f32],
    at: &DenseAt,
    x: &[f32],
    rows: usize,
    dy: &[f32],
    grads: &mut [f32],
    dx: Option<&mut Vec<f32>>,
) {
    let (inp, out) = (at.inp, at.out);
    gemm(
        inp,
        rows,
        out,
        x,
        Op::T,
        dy,
        Op::N,
        &mut grads[at.w..at.w + inp * out],
        false,
    );
    col_sum(&mut grads[at.b..at.b + out], dy);
    if let Some(dx) = dx {
        ensure(dx, rows * inp);
        gemm(rows, out, inp, dy, Op::N, at.weight(p), Op::T, dx, false);
    }
}

/// A stack of layers with `act` between them (none after the last): `outs[i]` is layer `i`'s
/// output.
fn stack_forward(
    p: &[f32],
    layers: &[DenseAt],
    act: Activation,
    x: &[f32],
    rows: usize,
    outs: &mut Vec<Vec<f32>>,
) {
    outs.resize_with(layers.len(), Vec::new);
    let last = layers.len() - 1;
    for (i, at) in layers.iter().enumerate() {
        let (before, rest) = outs.split_at_mut(i);
        let input = if i == 0 { x } else { &before[i - 1] };
        dense_forward(p, at, input, rows, &mut rest[0], (i < last).then_some(act));
    }
}

/// Backward through [`stack_forward`] from `dout = ∂L/∂(last output)`; with `dx`, also
/// `∂L/∂x`.
#[allow(clippy::too_many_arguments)]
fn stack_backward(
    p: &[f32],
    layers: &[DenseAt],
    act: Activation,
    x: &[f32],
    rows: usize,
    outs: &[Vec<f32>],
    dout: &[f32],
    grads: &mut [f32],
    scratch: &mut Scratch,
    mut dx: Option<&mut Vec<f32>>,
) {
    let Scratch { a: cur, b: next } = scratch;
    cur.clear();
    cur.extend_from_slice(dout);
    for (i, at) in layers.iter().enumerate().rev() {
        let input = if i == 0 { x } else { &outs[i - 1] };
        if i == 0 {
            dense_backward(p, at, input, rows, cur, grads, dx.take());
        } else {
            dense_backward(p, at, input, rows, cur, grads, Some(next));
            act_backward(next, &outs[i - 1], act);
            std::mem::swap(cur, next);
        }
    }
}
