//! The swimmer task: a planar robot (root slides along x and y, hinge about z) in a viscous
//! fluid (density 4000, viscosity 0.1). Reward = x velocity of the root − 1e-4 · mean(u²); no
//! termination, episodes end by the horizon only.

use crate::options::WorldPhysics;
use crate::robot::RootKind;
use crate::{TaskDef, WorldKind};

/// The swimmer task's own values (T2A `design_opt/envs/swimmer.py`, `assets/mujoco_envs/swimmer.xml`).
pub(crate) const DEF: TaskDef = TaskDef {
    root: RootKind::PlanarXY,
    world: WorldKind::Fluid,
    reset_noise: 0.1,
    alive_bonus: 0.0,
    ctrl_cost_weight: 1e-4,
    height_bounds: None,
    max_tilt_deg: None,
    lift_until_clear: false,
    reset_clearance: None,
    phase_period: None,
    physics: WorldPhysics {
        timestep: 0.01,
        gravity: [0.0, 0.0, -9.81],
        density: 4000.0,
        viscosity: 0.1,
    },
};
