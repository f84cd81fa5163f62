//! The hopper task ("2D Locomotion"): a planar robot (root slides along x and z, hinge about y)
//! on a flat floor. Reward = forward velocity of the root + 1.0 alive bonus; healthy while the
//! root height stays within bounds and the root pitch within 20° of its reference orientation.

use crate::options::{HeightBounds, WorldPhysics};
use crate::robot::RootKind;
use crate::{TaskDef, WorldKind};

/// The hopper task's own values (T2A `design_opt/envs/hopper.py`, `cfg_hopper.yml`).
pub(crate) const DEF: TaskDef = TaskDef {
    root: RootKind::PlanarXZ,
    world: WorldKind::Floor,
    reset_noise: 0.005,
    alive_bonus: 1.0,
    ctrl_cost_weight: 0.0,
    // T2A's absolute (0.7, 2.0) equals its 2-body hopper's standing height (0.70 m) at the low
    // end, so standing still is already fatal there; Gym's Hopper allows 0.7 / 1.21 ≈ 0.58 of
    // its standing height. We take 0.6 · L (Gym-like) and 1.6 · max(L, h0), which is exactly
    // T2A's and Gym's 2.0 m for their robots (h0 = 1.25 m).
    height_bounds: Some(HeightBounds::Relative {
        min_frac: 0.6,
        max_frac: 1.6,
    }),
    max_tilt_deg: Some(20.0),
    lift_until_clear: true,
    reset_clearance: None,
    phase_period: None,
    physics: WorldPhysics {
        timestep: 0.002,
        gravity: [0.0, 0.0, -9.81],
        density: 0.0,
        viscosity: 0.0,
    },
};
