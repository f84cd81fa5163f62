//! Small f64 geometry helpers for the rapier backend and the conversions between the model's
//! f64 nalgebra types and rapier's f32 glam types.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// A rigid transform in f64 (model side).
pub(crate) type Iso = Isometry3<f64>;

/// The transform of a frame given MuJoCo's `pos` and `quat` (`[w, x, y, z]`, normalised here).
pub(crate) fn iso(pos: [f64; 3], quat: [f64; 4]) -> Iso {
    Iso::from_parts(Translation3::new(pos[0], pos[1], pos[2]), unit_quat(quat))
}

/// A pure translation.
pub(crate) fn translation(v: Vector3<f64>) -> Iso {
    Iso::from_parts(Translation3::from(v), UnitQuaternion::identity())
}

/// MuJoCo `[w, x, y, z]` to a unit quaternion (normalised; a zero quaternion becomes identity).
pub(crate) fn unit_quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    if raw.norm() > 0.0 && raw.norm().is_finite() {
        UnitQuaternion::from_quaternion(raw)
    } else {
        UnitQuaternion::identity()
    }
}

/// A unit quaternion as MuJoCo `[w, x, y, z]`.
pub(crate) fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// `[x, y, z]` to a vector.
pub(crate) fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// f64 vector to rapier's f32 vector.
pub(crate) fn to_rv(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// rapier's f32 vector to f64.
pub(crate) fn from_rv(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// f64 rotation to rapier's f32 rotation.
pub(crate) fn to_rrot(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

/// rapier's f32 rotation to f64.
pub(crate) fn from_rrot(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        q.w as f64, q.x as f64, q.y as f64, q.z as f64,
    ))
}

/// f64 transform to rapier's f32 pose.
pub(crate) fn to_pose(t: &Iso) -> Pose {
    Pose::from_parts(to_rv(&t.translation.vector), to_rrot(&t.rotation))
}

/// rapier's f32 pose to f64.
pub(crate) fn from_pose(p: &Pose) -> Iso {
    Iso::from_parts(
        Translation3::from(from_rv(p.translation)),
        from_rrot(p.rotation),
    )
}

/// The rotation whose columns are the given right-handed orthonormal basis.
pub(crate) fn rotation_from_columns(c: &[Vector3<f64>; 3]) -> UnitQuaternion<f64> {
    let m = Matrix3::from_columns(c);
    UnitQuaternion::from_matrix(&m)
}

/// A unit vector perpendicular to `v` (which must be non-zero).
pub(crate) fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let a = v.normalize();
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    a.cross(&helper).normalize()
}

/// Skew-free inertia tensor of a body with principal moments `diag` in frame `rot`.
pub(crate) fn rotate_inertia(rot: &UnitQuaternion<f64>, diag: &Vector3<f64>) -> Matrix3<f64> {
    let r = rot.to_rotation_matrix();
    r.matrix() * Matrix3::from_diagonal(diag) * r.matrix().transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_is_close() {
        let t = iso([0.1, -2.0, 3.5], [0.9, 0.1, -0.3, 0.2]);
        let back = from_pose(&to_pose(&t));
        assert!((back.translation.vector - t.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&t.rotation) < 1e-6);
    }

    #[test]
    fn columns_rotation_maps_x_to_first_column() {
        let c0 = Vector3::new(0.0, 0.0, 1.0);
        let c1 = Vector3::new(1.0, 0.0, 0.0);
        let c2 = c0.cross(&c1);
        let r = rotation_from_columns(&[c0, c1, c2]);
        assert!((r * Vector3::x() - c0).norm() < 1e-12);
        assert!((r * Vector3::y() - c1).norm() < 1e-12);
    }

    #[test]
    fn perpendicular_is_perpendicular() {
        for v in [Vector3::x(), Vector3::new(0.3, -2.0, 0.1), Vector3::z()] {
            let p = any_perpendicular(&v);
            assert!(p.dot(&v).abs() < 1e-12);
            assert!((p.norm() - 1.0).abs() < 1e-12);
        }
    }
}
