//! Time integration in MuJoCo's way: `qpos ⊕ h·v` per joint (free: world-frame translation and
//! a body-frame rotation of the normalised quaternion; ball: rotation; hinge/slide: sum), the
//! semi-implicit Euler update with implicit DoF damping, and the classic RK4 tableau with
//! MuJoCo's stage structure (stage states are `X₀ ⊕ h·Σ aᵢⱼ Fⱼ`, the final update uses
//! `b = (1/6, 1/3, 1/3, 1/6)` on both the stage velocities and accelerations).

use mjcf::JointKind;

use super::layout::Layout;
use super::spatial::quat_integrate;

/// RK4 stage weights: stage `i` (1..=3) is `X₀ + h·A[i−1]·F_{i−1}`.
pub const RK4_A: [f64; 3] = [0.5, 0.5, 1.0];
/// RK4 final weights.
pub const RK4_B: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];

/// `qpos ← qpos ⊕ dt·qvel` (MuJoCo's `mj_integratePos`).
pub fn integrate_pos(lay: &Layout, qpos: &mut [f64], qvel: &[f64], dt: f64) {
    for jt in &lay.jnt {
        let (qa, da) = (jt.qadr, jt.dadr);
        match jt.kind {
            JointKind::Free => {
                for k in 0..3 {
                    qpos[qa + k] += dt * qvel[da + k];
                }
                let mut q = [qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]];
                quat_integrate(&mut q, [qvel[da + 3], qvel[da + 4], qvel[da + 5]], dt);
                qpos[qa + 3..qa + 7].copy_from_slice(&q);
            }
            JointKind::Ball => {
                let mut q = [qpos[qa], qpos[qa + 1], qpos[qa + 2], qpos[qa + 3]];
                quat_integrate(&mut q, [qvel[da], qvel[da + 1], qvel[da + 2]], dt);
                qpos[qa..qa + 4].copy_from_slice(&q);
            }
            JointKind::Hinge | JointKind::Slide => qpos[qa] += dt * qvel[da],
        }
    }
}
