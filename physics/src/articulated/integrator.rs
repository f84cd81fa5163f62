//! Time integration in MuJoCo's way: `qpos ⊕ h·v` per joint (free: world-frame translation and
//! a body-frame rotation of the normalised quaternion; ball: rotation; hinge/slide: sum), the
//! semi-implicit Euler update with implicit DoF damping, and MuJoCo 4's RK4: the classic
//! tableau (`a = (½, ½, 1)`, `b = (1/6, 1/3, 1/3, 1/6)`) in Runge–Kutta–Munthe-Kaas form, where
//! the stage positions are `X₀ ⊕ h·aᵢ Kᵢ₋₁` and the tangent velocities `K` of ball and free
//! rotations are the stage angular velocities mapped through `dexp⁻¹` of the stage's rotation
//! increment ([`tangent_velocity`]); translations, hinges and slides use the stage velocities.

use mjcf::JointKind;

use super::layout::Layout;
use super::spatial::{dexp_inv, quat_integrate};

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

/// RKMK tangent velocity of a stage: `qvel` with the rotational DoFs of ball and free joints
/// replaced by `dexp⁻¹(θ, ω)`, where `θ = h·dx` is the stage's increment from `X₀`.
pub fn tangent_velocity(lay: &Layout, dx: &[f64], h: f64, qvel: &[f64], out: &mut [f64]) {
    out.copy_from_slice(qvel);
    for jt in &lay.jnt {
        let r = match jt.kind {
            JointKind::Free => jt.dadr + 3,
            JointKind::Ball => jt.dadr,
            JointKind::Hinge | JointKind::Slide => continue,
        };
        let theta = [h * dx[r], h * dx[r + 1], h * dx[r + 2]];
        let w = [qvel[r], qvel[r + 1], qvel[r + 2]];
        out[r..r + 3].copy_from_slice(&dexp_inv(theta, w));
    }
}
