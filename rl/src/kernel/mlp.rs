//! The MLP actor-critic: two independent stacks on the flat observation.

use super::{Heads, Net, OutputGrads, Workspace, stack_backward, stack_forward};
use crate::arch::DenseAt;

/// Layer outputs of the last forward pass.
#[derive(Debug, Default, Clone)]
pub(super) struct MlpBufs {
    actor: Vec<Vec<f32>>,
    critic: Vec<Vec<f32>>,
}

pub(super) fn forward(
    net: &Net<'_>,
    actor: &[DenseAt],
    critic: &[DenseAt],
    x: &[f32],
    batch: usize,
    heads: Heads,
    ws: &mut Workspace,
) {
    let p = net.params;
    if heads.actor() {
        stack_forward(p, actor, net.act, x, batch, &mut ws.mlp.actor);
        ws.mean.clear();
        ws.mean.extend_from_slice(&ws.mlp.actor[actor.len() - 1]);
        ws.log_std.clear();
        ws.log_std.extend_from_slice(&p[net.layout.log_std.clone()]);
    }
    if heads.critic() {
        stack_forward(p, critic, net.act, x, batch, &mut ws.mlp.critic);
        ws.value.clear();
        ws.value.extend_from_slice(&ws.mlp.critic[critic.len() - 1]);
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn backward(
    net: &Net<'_>,
    actor: &[DenseAt],
    critic: &[DenseAt],
    x: &[f32],
    batch: usize,
    dout: &OutputGrads,
    ws: &mut Workspace,
    grads: &mut [f32],
) {
    let p = net.params;
    let (bufs, scratch) = (&ws.mlp, &mut ws.scratch);
    stack_backward(
        p,
        actor,
        net.act,
        x,
        batch,
        &bufs.actor,
        &dout.mean,
        grads,
        scratch,
        None,
    );
    stack_backward(
        p,
        critic,
        net.act,
        x,
        batch,
        &bufs.critic,
        &dout.value,
        grads,
        scratch,
        None,
    );
    grads[net.layout.log_std.clone()].copy_from_slice(&dout.log_std);
}
