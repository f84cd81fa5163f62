//! The ant task ("3D Locomotion"): a robot with a free-jointed root on a flat floor. Reward =
//! forward (x) velocity of the root body − 1e-4 · mean(u²); healthy while the root is above the
//! floor level and below its height bound and tilted less than 60° from its reference
//! orientation. At reset the root is placed 0.15 m above touching the ground (T2A: z := 0.4).

use crate::options::{HeightBounds, WorldPhysics};
use crate::robot::RootKind;
use crate::{TaskDef, WorldKind};

/// The ant task's own values (T2A `design_opt/envs/ant.py`, `cfg_ant.yml`).
pub(crate) const DEF: TaskDef = TaskDef {
    root: RootKind::Free,
    world: WorldKind::Floor,
    reset_noise: 0.1,
    alive_bonus: 0.0,
    ctrl_cost_weight: 1e-4,
    // T2A: 0 < z < 2.0 for an ant placed at z = 0.4 (h0): (0 · L, 5 · max(L, h0)).
    height_bounds: Some(HeightBounds::Relative {
        min_frac: 0.0,
        max_frac: 5.0,
    }),
    max_tilt_deg: Some(60.0),
    lift_until_clear: true,
    reset_clearance: Some(0.15),
    phase_period: None,
    physics: WorldPhysics {
        timestep: 0.01,
        gravity: [0.0, 0.0, -9.81],
        density: 0.0,
        viscosity: 0.0,
    },
};
