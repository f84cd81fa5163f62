//! Small rigid-body helpers on MJCF's conventions (quaternions `[w, x, y, z]`) that the
//! operators need: rotation and composition (`mjcf::math`'s formulas, by value), reflection.

use mjcf::{Quat, Vec3};

/// Hamilton product `a ⊗ b` (apply `b`, then `a`), not normalised.
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    mjcf::math::mul_quat_raw(&a, &b)
}

/// Rotates `v` by the unit quaternion `q`.
pub fn rotate(q: Quat, v: Vec3) -> Vec3 {
    mjcf::math::rotate(&q, &v)
}

/// The rotation by `angle` (rad) about the unit `axis`.
pub fn axis_angle(axis: Vec3, angle: f64) -> Quat {
    let n = norm(axis);
    if n < 1e-12 {
        return mjcf::QUAT_IDENTITY;
    }
    let (s, c) = (angle / 2.0).sin_cos();
    [c, s * axis[0] / n, s * axis[1] / n, s * axis[2] / n]
}

/// Euclidean norm.
pub fn norm(v: Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `a + s·b`.
pub fn add_scaled(a: Vec3, s: f64, b: Vec3) -> Vec3 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// `s·v`.
pub fn scale(v: Vec3, s: f64) -> Vec3 {
    [v[0] * s, v[1] * s, v[2] * s]
}

/// Reflects a point or a polar vector across the plane through the origin with unit normal
/// along coordinate `axis` (0 = x, 1 = y, 2 = z).
pub fn reflect_point(v: Vec3, axis: usize) -> Vec3 {
    let mut r = v;
    r[axis] = -r[axis];
    r
}

/// Reflects an axial vector (a hinge axis) across the same plane: `a ↦ −M·a`, so that a
/// mirrored joint driven by the same control moves as the mirror image.
pub fn reflect_axial(a: Vec3, axis: usize) -> Vec3 {
    let m = reflect_point(a, axis);
    [-m[0], -m[1], -m[2]]
}

/// Reflects a rotation: `R ↦ M·R·M`, i.e. the same angle about the reflected axial vector.
pub fn reflect_quat(q: Quat, axis: usize) -> Quat {
    let v = reflect_axial([q[1], q[2], q[3]], axis);
    [q[0], v[0], v[1], v[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn rotation_about_z() {
        let q = axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2);
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
    }

    #[test]
    fn reflected_rotation_is_the_mirror_image() {
        let q = axis_angle([0.3, -0.5, 0.8], 0.7);
        for axis in 0..3 {
            let v = [0.2, 0.9, -0.4];
            let lhs = rotate(reflect_quat(q, axis), reflect_point(v, axis));
            let rhs = reflect_point(rotate(q, v), axis);
            assert!(close(lhs, rhs), "axis {axis}: {lhs:?} vs {rhs:?}");
        }
    }
}
