//! Observations, both forms from one source: the root block (root height, orientation and
//! velocities), the joint slots and the design features, written into a graph row per body and
//! into a flat vector. The layout (which feature sits where) is [`ObsLayout`]; every feature is
//! documented in `docs/tasks.md`.
//!
//! Node row (`node_dim` = 44 + root block (+ 1 phase on the gap task)):
//!
//! | offset | width | feature |
//! | --- | --- | --- |
//! | 0 | 5 | depth one-hot (0, 1, 2, 3, ≥ 4) |
//! | 5 | R | root block ([`RootBlock`]); zeros on non-root nodes |
//! | 5+R | 3 | body position minus root position, world frame (m) |
//! | 8+R | 1 | body height above the ground reference (m) |
//! | 9+R | 3 | limb vector: body origin → far end of its first geom, body frame (m) |
//! | 12+R | 1 | limb radius (m) |
//! | 13+R | 1 | body mass / robot mass |
//! | 14+R | 3 × 10 | joint slots: present, q − q0, q̇ (clipped), gear / 100, axis (3, body frame), limited, range − q0 (2) |
//! | 44+R | 1 | gap only: phase `x / 3.2 − floor(x / 3.2)` of the root |
//!
//! Flat vector: root block, then `q − q0` of every non-root joint (joint order), then their
//! clipped `q̇`, then (gap) the phase.

use crate::spec::{MAX_ACTUATORS_PER_NODE, Observation};
use physics::Simulator;

use crate::robot::{RobotLayout, RootDofs, SlotJoint};

/// Depth one-hot width (depths 0..=3, and one slot for 4 and deeper).
pub const DEPTH_SLOTS: usize = 5;
/// Features per joint slot.
pub const SLOT_WIDTH: usize = 10;
/// Node features besides the root block and the phase.
const COMMON: usize = DEPTH_SLOTS + 4 + 5 + MAX_ACTUATORS_PER_NODE * SLOT_WIDTH;

/// The root block, by root kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootBlock {
    /// Planar x–z root (hopper, gap): height above the ground reference, pitch (rad, about +y,
    /// from the reference pose), vx, vz, pitch rate — 5.
    PlanarXZ,
    /// Planar x–y root (swimmer): cos yaw, sin yaw (yaw about +z from the reference pose), yaw
    /// rate, vx, vy — 5.
    PlanarXY,
    /// Free root (ant): height above the ground reference, orientation quaternion `[w, x, y, z]`,
    /// linear velocity (world frame, 3), angular velocity (body frame, 3) — 11.
    Free,
}

impl RootBlock {
    /// Width of the block.
    pub fn width(self) -> usize {
        match self {
            RootBlock::PlanarXZ | RootBlock::PlanarXY => 5,
            RootBlock::Free => 11,
        }
    }
}

/// Where each feature sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObsLayout {
    /// The root block.
    pub root: RootBlock,
    /// Whether the gap phase is appended.
    pub phase: bool,
}

impl ObsLayout {
    /// Features per node.
    pub fn node_dim(&self) -> usize {
        COMMON + self.root.width() + usize::from(self.phase)
    }

    /// Width of the flat vector for a robot with `n_joints` non-root joints.
    pub fn flat_dim(&self, n_joints: usize) -> usize {
        self.root.width() + 2 * n_joints + usize::from(self.phase)
    }

    /// A lower bound on the normalisation scale of each node feature, in the feature's own
    /// units: physical scales for the design features (body offsets and heights 0.2 m, limb
    /// vector 0.2 m, radius 0.05 m, mass fraction 0.1, gear 50, axis, limited flag and range
    /// 0.5) and 0 for the state features. A running standard deviation pooled over one robot's
    /// nodes is tiny for a design feature (every limb of a seed has nearly the same radius), so
    /// without the floor a child that changes it by 0.02 m looks several standard deviations
    /// away from anything the policy was trained on.
    pub fn std_floor(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.node_dim()];
        let bo = self.body_off();
        f[bo..bo + 4].fill(0.2);
        f[bo + 4..bo + 7].fill(0.2);
        f[bo + 7] = 0.05;
        f[bo + 8] = 0.1;
        for k in 0..MAX_ACTUATORS_PER_NODE {
            let so = self.slot_off() + k * SLOT_WIDTH;
            f[so] = 0.5;
            f[so + 3] = 0.5;
            f[so + 4..so + SLOT_WIDTH].fill(0.5);
        }
        f
    }

    fn root_off(&self) -> usize {
        DEPTH_SLOTS
    }
    fn body_off(&self) -> usize {
        DEPTH_SLOTS + self.root.width()
    }
    fn slot_off(&self) -> usize {
        self.body_off() + 4 + 5
    }
}

/// What the observation needs besides the simulation state.
#[derive(Debug, Clone, Copy)]
pub struct ObsContext<'a> {
    /// The robot.
    pub robot: &'a RobotLayout,
    /// Feature layout.
    pub layout: ObsLayout,
    /// Ground reference height (m).
    pub ground_ref: f64,
    /// Velocity clip.
    pub clip: f64,
    /// Gap phase period, if observed.
    pub phase_period: Option<f64>,
}

/// The root's state, read from the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RootState {
    /// Root body frame position, world (m).
    pub pos: [f64; 3],
    /// Height above the ground reference (m).
    pub height: f64,
    /// Planar roots: rotation about the plane normal from the reference pose (rad).
    pub angle: f64,
    /// Free root: orientation quaternion.
    pub quat: [f64; 4],
    /// Root linear velocity, world frame (planar: in-plane components; m/s).
    pub lin_vel: [f64; 3],
    /// Angular velocity (planar: about the normal; free: body frame) (rad/s).
    pub ang_vel: [f64; 3],
}

/// Reads the root state.
pub fn root_state(robot: &RobotLayout, sim: &dyn Simulator, ground_ref: f64) -> RootState {
    let pos = sim.xpos()[robot.root_body];
    let (qpos, qvel) = (sim.qpos(), sim.qvel());
    let model = sim.model();
    let mut s = RootState {
        pos,
        height: pos[2] - ground_ref,
        quat: sim.xquat()[robot.root_body],
        ..RootState::default()
    };
    match robot.root {
        RootDofs::Planar { a, b, rot } => {
            s.angle = rot.sign * (qpos[rot.qpos_adr] - model.qpos0[rot.qpos_adr]);
            s.lin_vel = [a.sign * qvel[a.dof_adr], b.sign * qvel[b.dof_adr], 0.0];
            s.ang_vel = [rot.sign * qvel[rot.dof_adr], 0.0, 0.0];
        }
        RootDofs::Free { qpos_adr, dof_adr } => {
            s.quat = [
                qpos[qpos_adr + 3],
                qpos[qpos_adr + 4],
                qpos[qpos_adr + 5],
                qpos[qpos_adr + 6],
            ];
            s.lin_vel = [qvel[dof_adr], qvel[dof_adr + 1], qvel[dof_adr + 2]];
            s.ang_vel = [qvel[dof_adr + 3], qvel[dof_adr + 4], qvel[dof_adr + 5]];
        }
    }
    s
}

fn clip(v: f64, c: f64) -> f32 {
    v.clamp(-c, c) as f32
}

/// Writes the root block into `out` (its width).
fn write_root_block(block: RootBlock, s: &RootState, c: f64, out: &mut [f32]) {
    match block {
        RootBlock::PlanarXZ => {
            out[0] = s.height as f32;
            out[1] = s.angle as f32;
            out[2] = clip(s.lin_vel[0], c);
            out[3] = clip(s.lin_vel[1], c);
            out[4] = clip(s.ang_vel[0], c);
        }
        RootBlock::PlanarXY => {
            out[0] = s.angle.cos() as f32;
            out[1] = s.angle.sin() as f32;
            out[2] = clip(s.ang_vel[0], c);
            out[3] = clip(s.lin_vel[0], c);
            out[4] = clip(s.lin_vel[1], c);
        }
        RootBlock::Free => {
            out[0] = s.height as f32;
            for k in 0..4 {
                out[1 + k] = s.quat[k] as f32;
            }
            for k in 0..3 {
                out[5 + k] = clip(s.lin_vel[k], c);
                out[8 + k] = clip(s.ang_vel[k], c);
            }
        }
    }
}

fn write_slot(j: &SlotJoint, qpos: &[f64], qvel: &[f64], c: f64, out: &mut [f32]) {
    out[0] = 1.0;
    out[1] = (qpos[j.qpos_adr] - j.q0) as f32;
    out[2] = clip(qvel[j.dof_adr], c);
    out[3] = (j.gear / 100.0) as f32;
    out[4] = j.axis[0] as f32;
    out[5] = j.axis[1] as f32;
    out[6] = j.axis[2] as f32;
    if j.limited {
        out[7] = 1.0;
        out[8] = (j.range[0] - j.q0) as f32;
        out[9] = (j.range[1] - j.q0) as f32;
    } else {
        out[7..10].fill(0.0);
    }
}

/// The gap phase of root position `x`.
pub fn phase(x: f64, period: f64) -> f64 {
    let u = x / period;
    u - u.floor()
}

/// Writes both observation forms for the current state. `obs` must already have the right
/// sizes (see [`ObsLayout`]); nothing is allocated.
pub fn write(ctx: &ObsContext<'_>, sim: &dyn Simulator, root: &RootState, obs: &mut Observation) {
    let layout = ctx.layout;
    let robot = ctx.robot;
    let nd = layout.node_dim();
    let (qpos, qvel) = (sim.qpos(), sim.qvel());
    let xpos = sim.xpos();
    let ph = ctx.phase_period.map(|p| phase(root.pos[0], p) as f32);
    obs.nodes.fill(0.0);
    for (node, row) in obs.nodes.chunks_exact_mut(nd).enumerate() {
        let depth = robot.graph.depth[node].min(DEPTH_SLOTS - 1);
        row[depth] = 1.0;
        if node == 0 {
            let w = layout.root.width();
            write_root_block(
                layout.root,
                root,
                ctx.clip,
                &mut row[layout.root_off()..][..w],
            );
        }
        let b = node + 1;
        let bo = layout.body_off();
        let p = xpos[b];
        for k in 0..3 {
            row[bo + k] = (p[k] - root.pos[k]) as f32;
        }
        row[bo + 3] = (p[2] - ctx.ground_ref) as f32;
        let d = &robot.design[node];
        for k in 0..3 {
            row[bo + 4 + k] = d.limb[k] as f32;
        }
        row[bo + 7] = d.radius as f32;
        row[bo + 8] = d.mass_frac as f32;
        let so = layout.slot_off();
        for (k, j) in robot.slots[node].iter().enumerate() {
            write_slot(
                j,
                qpos,
                qvel,
                ctx.clip,
                &mut row[so + k * SLOT_WIDTH..][..SLOT_WIDTH],
            );
        }
        if let Some(ph) = ph {
            row[nd - 1] = ph;
        }
    }
    let w = layout.root.width();
    write_root_block(layout.root, root, ctx.clip, &mut obs.flat[..w]);
    let n = robot.flat_joints.len();
    for (i, j) in robot.flat_joints.iter().enumerate() {
        obs.flat[w + i] = (qpos[j.qpos_adr] - j.q0) as f32;
        obs.flat[w + n + i] = clip(qvel[j.dof_adr], ctx.clip);
    }
    if let Some(ph) = ph {
        obs.flat[w + 2 * n] = ph;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_dims_per_task_kind() {
        let hopper = ObsLayout {
            root: RootBlock::PlanarXZ,
            phase: false,
        };
        let gap = ObsLayout {
            root: RootBlock::PlanarXZ,
            phase: true,
        };
        let ant = ObsLayout {
            root: RootBlock::Free,
            phase: false,
        };
        let swimmer = ObsLayout {
            root: RootBlock::PlanarXY,
            phase: false,
        };
        assert_eq!(hopper.node_dim(), 49);
        assert_eq!(gap.node_dim(), 50);
        assert_eq!(ant.node_dim(), 55);
        assert_eq!(swimmer.node_dim(), 49);
        assert_eq!(hopper.flat_dim(3), 11);
        assert_eq!(gap.flat_dim(1), 8);
    }

    #[test]
    fn root_blocks_clip_velocities() {
        let s = RootState {
            pos: [1.0, 0.0, 1.2],
            height: 1.2,
            angle: 0.1,
            quat: [1.0, 0.0, 0.0, 0.0],
            lin_vel: [12.0, -3.0, 0.0],
            ang_vel: [-20.0, 0.0, 0.0],
        };
        let mut out = [0f32; 5];
        write_root_block(RootBlock::PlanarXZ, &s, 10.0, &mut out);
        assert_eq!(out, [1.2, 0.1, 10.0, -3.0, -10.0]);
        write_root_block(RootBlock::PlanarXY, &s, 10.0, &mut out);
        assert_eq!(
            out,
            [0.1f64.cos() as f32, 0.1f64.sin() as f32, -10.0, 10.0, -3.0]
        );
    }

    #[test]
    fn phase_wraps_every_period() {
        assert!((phase(0.8, 3.2) - 0.25).abs() < 1e-12);
        assert!((phase(3.2 + 0.8, 3.2) - 0.25).abs() < 1e-12);
        assert!((phase(-0.8, 3.2) - 0.75).abs() < 1e-12);
    }
}
