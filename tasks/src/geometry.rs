//! Small frame arithmetic the tasks need: rotating vectors by `[w, x, y, z]` quaternions, the
//! world pose and axis-aligned extent of a geom, the tilt between two orientations.
//!
//! Rotations and products are `mjcf::math`'s (MuJoCo's formulas on the `[f64; 3]` / `[f64; 4]`
//! arrays the model and the simulator use); what is added here is task-specific.

use mjcf::{Geom, GeomKind, Quat, Vec3};

/// Euclidean norm.
pub fn norm(v: Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `q · v · q⁻¹` for a unit quaternion `q = [w, x, y, z]`.
pub fn rotate(q: Quat, v: Vec3) -> Vec3 {
    mjcf::math::rotate(&q, &v)
}

/// Hamilton product `a · b`.
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    mjcf::math::mul_quat(&a, &b)
}

/// The conjugate (inverse of a unit quaternion).
pub fn quat_conj(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Scales `q` to unit length (identity if it is zero or not finite).
pub fn quat_normalize(q: Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n > 0.0 && n.is_finite() {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        mjcf::QUAT_IDENTITY
    }
}

/// Angle (rad) by which the orientation `q` tilts the world vertical compared with `q_ref`:
/// the angle between `q · q_ref⁻¹ · ẑ` and `ẑ`. For `q_ref` = identity this is T2A's
/// `arccos(z-axis · ẑ)`.
pub fn tilt(q: Quat, q_ref: Quat) -> f64 {
    let rel = quat_mul(q, quat_conj(q_ref));
    let up = rotate(rel, [0.0, 0.0, 1.0]);
    up[2].clamp(-1.0, 1.0).acos()
}

/// World-frame axis-aligned bounding box `(min, max)` of `geom` on a body at `body_pos`,
/// `body_quat`. Exact for spheres, capsules, cylinders, boxes and ellipsoids; planes and height
/// fields are not robot parts and give an empty box at the geom centre.
pub fn geom_aabb(geom: &Geom, body_pos: Vec3, body_quat: Quat) -> (Vec3, Vec3) {
    let p = rotate(body_quat, geom.pos);
    let c = [body_pos[0] + p[0], body_pos[1] + p[1], body_pos[2] + p[2]];
    let q = quat_mul(body_quat, geom.quat);
    let axes = [
        rotate(q, [1.0, 0.0, 0.0]),
        rotate(q, [0.0, 1.0, 0.0]),
        rotate(q, [0.0, 0.0, 1.0]),
    ];
    let s = geom.size;
    let mut ext = [0.0f64; 3];
    for (k, e) in ext.iter_mut().enumerate() {
        *e = match geom.kind {
            GeomKind::Sphere => s[0],
            GeomKind::Capsule => s[0] + s[1] * axes[2][k].abs(),
            GeomKind::Cylinder => {
                s[1] * axes[2][k].abs() + s[0] * (1.0 - axes[2][k] * axes[2][k]).max(0.0).sqrt()
            }
            GeomKind::Box => (0..3).map(|i| s[i] * axes[i][k].abs()).sum(),
            GeomKind::Ellipsoid => (0..3)
                .map(|i| (s[i] * axes[i][k]).powi(2))
                .sum::<f64>()
                .sqrt(),
            GeomKind::Plane | GeomKind::HField => 0.0,
        };
    }
    (
        [c[0] - ext[0], c[1] - ext[1], c[2] - ext[2]],
        [c[0] + ext[0], c[1] + ext[1], c[2] + ext[2]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn rotate_quarter_turn_about_y_maps_x_to_minus_z() {
        let h = std::f64::consts::FRAC_PI_4;
        let q = [h.cos(), 0.0, h.sin(), 0.0];
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 0.0, -1.0]));
        assert!(close(rotate(q, [0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]));
    }

    #[test]
    fn tilt_is_relative_to_the_reference() {
        let a = 0.3f64;
        let qx = [(a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0];
        assert!((tilt(qx, mjcf::QUAT_IDENTITY) - a).abs() < 1e-12);
        assert!(tilt(qx, qx).abs() < 1e-7);
        // A yaw does not tilt.
        let qz = [(0.7f64).cos(), 0.0, 0.0, (0.7f64).sin()];
        assert!(tilt(qz, mjcf::QUAT_IDENTITY).abs() < 1e-7);
    }

    #[test]
    fn capsule_aabb_lying_along_x() {
        let geom = Geom {
            body: 1,
            mass: 1.0,
            ..crate::terrain::default_ground(GeomKind::Capsule, "", [0.0; 3], [0.1, 0.5, 0.0])
        };
        // z axis turned onto x.
        let geom = Geom {
            quat: [
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
            ],
            ..geom
        };
        let (lo, hi) = geom_aabb(&geom, [1.0, 0.0, 2.0], mjcf::QUAT_IDENTITY);
        assert!(close(lo, [0.4, -0.1, 1.9]), "{lo:?}");
        assert!(close(hi, [1.6, 0.1, 2.1]), "{hi:?}");
    }
}
