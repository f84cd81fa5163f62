//! MuJoCo's inertia-box fluid model (`option density` / `viscosity`, no `fluidshape` geoms).
//!
//! Per body with mass M and principal inertia I, the equivalent box half-sizes are
//! `r = sqrt(3/(2M) · (Iy+Iz−Ix, Iz+Ix−Iy, Ix+Iy−Iz))`. With v, w the body's linear and
//! angular velocity at its centre of mass in its inertia frame (wind subtracted from v):
//!
//! * quadratic drag `f_D,i = −2ρ r_j r_k |v_i| v_i`, `g_D,i = −½ρ r_i (r_j⁴ + r_k⁴) |w_i| w_i`;
//! * viscous drag `f_V = −6βπ r_eq v`, `g_V = −8βπ r_eq³ w`, `r_eq = (r_x + r_y + r_z)/3`;
//!
//! both applied at the centre of mass (MuJoCo `engine_passive.c`, checked against
//! `data.qfrc_fluid` to 7e-12 by `tools/mujoco_ref.py`). This module is pure math on f64;
//! the backend supplies the velocities and applies the result.

use nalgebra::Vector3;

/// Medium parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Medium {
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Viscosity β (Pa·s).
    pub viscosity: f64,
}

impl Medium {
    /// Whether the medium exerts any force.
    pub(crate) fn active(&self) -> bool {
        self.density > 0.0 || self.viscosity > 0.0
    }
}

/// The equivalent-box half-sizes of a body (m).
pub(crate) fn box_half_sizes(mass: f64, inertia: &Vector3<f64>) -> Vector3<f64> {
    if mass <= 0.0 {
        return Vector3::zeros();
    }
    let (ix, iy, iz) = (inertia.x, inertia.y, inertia.z);
    let k = 1.5 / mass;
    Vector3::new(
        (k * (iy + iz - ix)).max(0.0).sqrt(),
        (k * (iz + ix - iy)).max(0.0).sqrt(),
        (k * (ix + iy - iz)).max(0.0).sqrt(),
    )
}

/// Force and torque (in the body's inertia frame) on a box of half-sizes `r` moving with
/// linear velocity `v` and angular velocity `w` (inertia frame, wind already subtracted).
pub(crate) fn force_torque(
    medium: &Medium,
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let rho = medium.density;
    let beta = medium.viscosity;
    let pi = std::f64::consts::PI;
    let req = (r.x + r.y + r.z) / 3.0;
    let f = Vector3::new(
        -2.0 * rho * r.y * r.z * v.x.abs() * v.x,
        -2.0 * rho * r.z * r.x * v.y.abs() * v.y,
        -2.0 * rho * r.x * r.y * v.z.abs() * v.z,
    ) - 6.0 * beta * pi * req * v;
    let g = Vector3::new(
        -0.5 * rho * r.x * (r.y.powi(4) + r.z.powi(4)) * w.x.abs() * w.x,
        -0.5 * rho * r.y * (r.z.powi(4) + r.x.powi(4)) * w.y.abs() * w.y,
        -0.5 * rho * r.z * (r.x.powi(4) + r.y.powi(4)) * w.z.abs() * w.z,
    ) - 8.0 * beta * pi * req.powi(3) * w;
    (f, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_half_sizes_invert_box_inertia() {
        // A solid box of half-sizes (a, b, c) and mass m has I = m/3 (b²+c², c²+a², a²+b²).
        let (a, b, c, m): (f64, f64, f64, f64) = (0.3, 0.1, 0.05, 2.0);
        let i = Vector3::new(
            m / 3.0 * (b * b + c * c),
            m / 3.0 * (c * c + a * a),
            m / 3.0 * (a * a + b * b),
        );
        let r = box_half_sizes(m, &i);
        assert!((r - Vector3::new(a, b, c)).norm() < 1e-12, "{r:?}");
    }

    #[test]
    fn drag_opposes_motion_and_scales_quadratically() {
        let med = Medium {
            density: 1000.0,
            viscosity: 0.0,
        };
        let r = Vector3::new(0.5, 0.1, 0.1);
        let (f1, _) = force_torque(&med, &r, &Vector3::new(1.0, 0.0, 0.0), &Vector3::zeros());
        let (f2, _) = force_torque(&med, &r, &Vector3::new(2.0, 0.0, 0.0), &Vector3::zeros());
        assert!(f1.x < 0.0);
        assert!((f2.x / f1.x - 4.0).abs() < 1e-12);
        assert!((f1.x - (-2.0 * 1000.0 * 0.1 * 0.1)).abs() < 1e-9);
    }

    #[test]
    fn viscous_terms_are_linear() {
        let med = Medium {
            density: 0.0,
            viscosity: 0.1,
        };
        let r = Vector3::new(0.3, 0.2, 0.1);
        let v = Vector3::new(0.5, -1.0, 2.0);
        let w = Vector3::new(-1.0, 0.25, 3.0);
        let (f, g) = force_torque(&med, &r, &v, &w);
        let req: f64 = 0.2;
        let pi = std::f64::consts::PI;
        assert!((f + 6.0 * 0.1 * pi * req * v).norm() < 1e-12);
        assert!((g + 8.0 * 0.1 * pi * req.powi(3) * w).norm() < 1e-12);
    }
}
