//! Joint range limits: rapier's limit constraint, made to behave like MuJoCo's soft limit.
//!
//! MuJoCo's limit is a unilateral soft constraint: while a joint is outside its range by
//! `r < 0`, the constrained acceleration along the limit is `(1−d)·a₀ + d·(−b·r' − k·r)`
//! (`d` the impedance from `solimp`, `b = 2/(dmax·tc)`, `k = 1/(dmax²·tc²·ζ²)` from `solref`),
//! and the constraint may only push. A joint that starts far outside its range (the gym Ant's
//! ankles start 30° out) is thrown back within ~0.05 s and leaves the violated side with most of
//! its peak speed; a joint hitting its limit at speed sinks in by `≈ v/ω` and comes back out.
//!
//! rapier's multibody limit is a unilateral velocity constraint made soft by a spring
//! (`SpringCoefficients`), whose position bias is removed again by the stabilization pass when
//! `num_internal_stabilization_iterations > 0`; with that pass the limit carries no momentum
//! (a joint 30° out creeps back at a fraction of a rad/s). The backend therefore runs without
//! the stabilization pass (`RapierConfig::stabilization_iterations`, default 0), which makes the
//! soft limit an implicit spring-damper, and sets its spring to MuJoCo's reference dynamics
//! `ω = √(d·k)`, `ζ_eff = d·b / (2ω)` (for the default `solref`/`solimp`: 51 rad/s, 0.98). The
//! free response (release speed, impact sink-in) then follows MuJoCo's; the static deflection
//! under a load `a₀` is `a₀/ω²` instead of MuJoCo's `(1−d)/d · a₀/k` (≈ 20× larger: 17 mrad
//! instead of 0.9 mrad for the hopper's weight on its knee). See `docs/fidelity.md`.

use rapier3d::prelude::{JointAxis, SpringCoefficients};

/// MuJoCo's soft-constraint reference dynamics `r'' = d·(−b·r' − k·r)` (impedance
/// `d = solimp[1]`, `b = 2/(dmax·tc)`, `k = 1/(dmax²·tc²·ζ²)`, `tc ≥ 2·timestep`; a negative
/// `solref` gives `k`, `b` directly) as `(d·k, d·b)`.
pub(crate) fn solref_spring(solref: [f64; 2], solimp: [f64; 5], timestep: f64) -> (f64, f64) {
    let dmax = solimp[1].clamp(1e-4, 0.9999);
    let (k, b) = if solref[0] < 0.0 {
        (-solref[0] / (dmax * dmax), -solref[1].min(0.0) / dmax)
    } else {
        let tc = solref[0].max(2.0 * timestep).max(1e-9);
        let zeta = if solref[1] > 0.0 { solref[1] } else { 1.0 };
        (
            1.0 / (dmax * dmax * tc * tc * zeta * zeta),
            2.0 / (dmax * tc),
        )
    };
    (dmax * k, dmax * b)
}

/// rapier softness of a limit with these MuJoCo parameters.
/// `scale` multiplies the natural frequency (the damping ratio is kept).
pub(crate) fn limit_softness(
    solref: [f64; 2],
    solimp: [f64; 5],
    timestep: f64,
    scale: f64,
) -> SpringCoefficients<f32> {
    let (k, b) = solref_spring(solref, solimp, timestep);
    let omega = k.max(1e-9).sqrt();
    SpringCoefficients::new(
        (scale * omega / std::f64::consts::TAU) as f32,
        (b / (2.0 * omega)) as f32,
    )
}

/// The rapier `JointAxis` for spatial axis index 0..6.
pub(crate) fn joint_axis(i: usize) -> JointAxis {
    match i {
        0 => JointAxis::LinX,
        1 => JointAxis::LinY,
        2 => JointAxis::LinZ,
        3 => JointAxis::AngX,
        4 => JointAxis::AngY,
        _ => JointAxis::AngZ,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_solref_is_a_nearly_critically_damped_51_rad_per_s_spring() {
        let s = limit_softness(mjcf::DEFAULT_SOLREF, mjcf::DEFAULT_SOLIMP, 0.002, 1.0);
        let omega = s.natural_frequency as f64 * std::f64::consts::TAU;
        assert!((omega - 51.3).abs() < 0.1, "ω {omega}");
        assert!(
            (s.damping_ratio - 0.975).abs() < 0.01,
            "ζ {}",
            s.damping_ratio
        );
    }

    #[test]
    fn time_constant_is_at_least_two_time_steps() {
        let (k2, _) = solref_spring([0.001, 1.0], mjcf::DEFAULT_SOLIMP, 0.01);
        let (k3, _) = solref_spring([0.02, 1.0], mjcf::DEFAULT_SOLIMP, 0.01);
        assert!((k2 - k3).abs() < 1e-9);
    }

    #[test]
    fn negative_solref_gives_stiffness_and_damping_directly() {
        let (k, b) = solref_spring([-1000.0, -10.0], [0.9, 0.95, 0.001, 0.5, 2.0], 0.002);
        assert!((k - 1000.0 / 0.95).abs() < 1e-9 && (b - 10.0).abs() < 1e-9);
    }
}
