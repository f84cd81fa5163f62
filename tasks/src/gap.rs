//! The gap-crosser task: the hopper's planar robot on T2A's platform terrain (platforms with
//! ~1 m gaps every ~3.2 m, platform top at z = 0.5, gap floor at −1.5; see
//! [`crate::terrain::GapTerrain`]). Reward = forward velocity + 0.1 alive bonus; healthy while the
//! root stays high enough above the platform level (falling into a gap ends the episode) and
//! the pitch within 20°. Every node also observes the phase `x / 3.2 − floor(x / 3.2)`.

use crate::options::{HeightBounds, WorldPhysics};
use crate::robot::RootKind;
use crate::{TaskDef, WorldKind};

/// The gap task's own values (T2A `design_opt/envs/gap.py`, `cfg_gap.yml`).
pub(crate) const DEF: TaskDef = TaskDef {
    root: RootKind::PlanarXZ,
    world: WorldKind::Gap,
    reset_noise: 0.005,
    alive_bonus: 0.1,
    ctrl_cost_weight: 0.0,
    // T2A: 1.0 < z < 2.0 with the platform top at 0.5, i.e. (0.5, 1.5) above the platform for a
    // robot with standing height L = 0.70 and initial height h0 = 0.75: exactly
    // (5/7 · L, 2 · max(L, h0)).
    height_bounds: Some(HeightBounds::Relative {
        min_frac: 5.0 / 7.0,
        max_frac: 2.0,
    }),
    max_tilt_deg: Some(20.0),
    lift_until_clear: true,
    reset_clearance: None,
    phase_period: Some(3.2),
    physics: WorldPhysics {
        timestep: 0.002,
        gravity: [0.0, 0.0, -9.81],
        density: 0.0,
        viscosity: 0.0,
    },
};
