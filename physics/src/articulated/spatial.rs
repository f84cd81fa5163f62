//! Small fixed-size linear algebra: 3-vectors, row-major 3×3 matrices, quaternions
//! `[w, x, y, z]`, 6-D spatial motion/force vectors `[angular; linear]` and the 10-number
//! spatial inertia of a body about a common point.
//!
//! Hand-written instead of nalgebra because every function here sits in the innermost loops of
//! the simulator on plain `[f64; N]` arrays stored in flat `Vec`s (no conversions, no
//! aliasing rules to fight), and several functions must follow MuJoCo's exact conventions
//! (e.g. normalising a zero vector to `x`, a zero rotation to the identity quaternion).
//! The formulas the model compiler uses too (quaternion product, rotation, rotation matrix,
//! rotated inertia) are `mjcf::math`'s; the functions here pass the arrays by value.

/// A 3-vector.
pub type V3 = [f64; 3];
/// A row-major 3×3 matrix.
pub type M3 = [f64; 9];
/// A quaternion `[w, x, y, z]`.
pub type Q4 = [f64; 4];
/// A spatial vector `[angular (3); linear (3)]`.
pub type V6 = [f64; 6];
/// A spatial inertia about a point: `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz, m·cx, m·cy, m·cz, m]`,
/// with `I` the rotational inertia about the point and `c` the centre of mass relative to it.
pub type Inert = [f64; 10];

/// Smallest value treated as non-zero (MuJoCo's `mjMINVAL`).
pub const MINVAL: f64 = 1e-15;

/// The 3×3 identity.
pub const EYE3: M3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// `a + b`.
#[inline(always)]
pub fn add3(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
#[inline(always)]
pub fn sub3(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s·a`.
#[inline(always)]
pub fn scl3(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a + s·b`.
#[inline(always)]
pub fn add_scl3(a: V3, b: V3, s: f64) -> V3 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// Dot product.
#[inline(always)]
pub fn dot3(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product `a × b`.
#[inline(always)]
pub fn cross3(a: V3, b: V3) -> V3 {
    mjcf::math::cross(&a, &b)
}

/// Euclidean length.
#[inline(always)]
pub fn norm3(a: V3) -> f64 {
    dot3(a, a).sqrt()
}

/// Normalises `a` in place and returns its former length; a (near-)zero vector becomes
/// `[1, 0, 0]` (MuJoCo's `mju_normalize3`).
#[inline(always)]
pub fn normalize3(a: &mut V3) -> f64 {
    let n = norm3(*a);
    if n < MINVAL {
        *a = [1.0, 0.0, 0.0];
    } else {
        let inv = 1.0 / n;
        a[0] *= inv;
        a[1] *= inv;
        a[2] *= inv;
    }
    n
}

/// `m · v`.
#[inline(always)]
pub fn mat_vec(m: &M3, v: V3) -> V3 {
    mjcf::math::mat_vec(m, &v)
}

/// `mᵀ · v`.
#[inline(always)]
pub fn mat_t_vec(m: &M3, v: V3) -> V3 {
    [
        m[0] * v[0] + m[3] * v[1] + m[6] * v[2],
        m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
        m[2] * v[0] + m[5] * v[1] + m[8] * v[2],
    ]
}

/// Column `k` of `m`.
#[inline(always)]
pub fn mat_col(m: &M3, k: usize) -> V3 {
    [m[k], m[k + 3], m[k + 6]]
}

pub use mjcf::math::mat_mul;

/// Hamilton product `a ⊗ b` (not normalised).
#[inline(always)]
pub fn quat_mul(a: Q4, b: Q4) -> Q4 {
    mjcf::math::mul_quat_raw(&a, &b)
}

/// The conjugate (inverse of a unit quaternion).
#[inline(always)]
pub fn quat_conj(q: Q4) -> Q4 {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Rotates `v` by the unit quaternion `q`.
#[inline(always)]
pub fn quat_rot(q: Q4, v: V3) -> V3 {
    mjcf::math::rotate(&q, &v)
}

/// Normalises a quaternion in place; a (near-)zero quaternion becomes the identity.
#[inline(always)]
pub fn quat_normalize(q: &mut Q4) -> f64 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n < MINVAL {
        *q = [1.0, 0.0, 0.0, 0.0];
    } else {
        let inv = 1.0 / n;
        for x in q.iter_mut() {
            *x *= inv;
        }
    }
    n
}

/// Rotation by `angle` about the unit `axis`.
#[inline(always)]
pub fn quat_axis_angle(axis: V3, angle: f64) -> Q4 {
    if angle == 0.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let (s, c) = (angle * 0.5).sin_cos();
    [c, axis[0] * s, axis[1] * s, axis[2] * s]
}

/// The rotation matrix of a unit quaternion.
#[inline]
pub fn quat_to_mat(q: Q4) -> M3 {
    mjcf::math::quat2mat(&q)
}

/// Integrates `q` by the body-frame angular velocity `vel` over `scale` seconds
/// (MuJoCo's `mju_quatIntegrate`: normalise, then right-multiply by the exponential map).
#[inline(always)]
pub fn quat_integrate(q: &mut Q4, vel: V3, scale: f64) {
    let mut axis = vel;
    let angle = scale * normalize3(&mut axis);
    let qrot = quat_axis_angle(axis, angle);
    quat_normalize(q);
    *q = quat_mul(*q, qrot);
}

/// Inverse of the right-trivialised differential of the exponential map on SO(3):
/// `ω + ½ θ × ω + c(|θ|) θ × (θ × ω)` with `c(t) = (1 − (t/2)·cot(t/2))/t²`. The rate of the
/// rotation vector `θ` of `q₀ ⊗ exp(θ)` when the body angular velocity is `ω`.
pub fn dexp_inv(theta: V3, w: V3) -> V3 {
    let t2 = dot3(theta, theta);
    let c = if t2 < 1e-8 {
        // series: 1/12 + t²/720 + t⁴/30240
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let t = t2.sqrt();
        (1.0 - 0.5 * t / (0.5 * t).tan()) / t2
    };
    let a = cross3(theta, w);
    add3(add_scl3(w, a, 0.5), scl3(cross3(theta, a), c))
}

/// Rotation vector (axis · angle, angle in (−π, π]) of a unit quaternion.
pub fn quat_to_rotvec(q: Q4) -> V3 {
    let mut axis = [q[1], q[2], q[3]];
    let s = normalize3(&mut axis);
    let mut angle = 2.0 * s.atan2(q[0]);
    if angle > std::f64::consts::PI {
        angle -= 2.0 * std::f64::consts::PI;
    }
    scl3(axis, angle)
}

/// Motion cross product `vel ×ₘ v` (MuJoCo's `crossMotion`).
#[inline(always)]
pub fn cross_motion(vel: &V6, v: &V6) -> V6 {
    [
        -vel[2] * v[1] + vel[1] * v[2],
        vel[2] * v[0] - vel[0] * v[2],
        -vel[1] * v[0] + vel[0] * v[1],
        -vel[2] * v[4] + vel[1] * v[5] - vel[5] * v[1] + vel[4] * v[2],
        vel[2] * v[3] - vel[0] * v[5] + vel[5] * v[0] - vel[3] * v[2],
        -vel[1] * v[3] + vel[0] * v[4] - vel[4] * v[0] + vel[3] * v[1],
    ]
}

/// Force cross product `vel ×_f f` (MuJoCo's `crossForce`).
#[inline(always)]
pub fn cross_force(vel: &V6, f: &V6) -> V6 {
    [
        -vel[2] * f[1] + vel[1] * f[2] - vel[5] * f[4] + vel[4] * f[5],
        vel[2] * f[0] - vel[0] * f[2] + vel[5] * f[3] - vel[3] * f[5],
        -vel[1] * f[0] + vel[0] * f[1] - vel[4] * f[3] + vel[3] * f[4],
        -vel[2] * f[4] + vel[1] * f[5],
        vel[2] * f[3] - vel[0] * f[5],
        -vel[1] * f[3] + vel[0] * f[4],
    ]
}

/// Dot product of 6-vectors.
#[inline(always)]
pub fn dot6(a: &V6, b: &V6) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]
}

/// `a += s·b` on 6-vectors.
#[inline(always)]
pub fn add_to_scl6(a: &mut V6, b: &V6, s: f64) {
    for k in 0..6 {
        a[k] += s * b[k];
    }
}

/// Spatial inertia times a motion vector: the momentum `[I·ω + m c × v; m v − m c × ω]`.
#[inline(always)]
pub fn inert_mul(i: &Inert, v: &V6) -> V6 {
    [
        i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5],
        i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5],
        i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4],
        i[8] * v[1] - i[7] * v[2] + i[9] * v[3],
        i[6] * v[2] - i[8] * v[0] + i[9] * v[4],
        i[7] * v[0] - i[6] * v[1] + i[9] * v[5],
    ]
}

/// The spatial inertia, about a point, of a body with principal moments `inertia` in the
/// frame `mat` (local → world), mass `mass` and centre of mass at `dif` from the point.
pub fn inert_com(inertia: V3, mat: &M3, dif: V3, mass: f64) -> Inert {
    let mut r = [0.0; 10];
    // rotational part: mat · diag(inertia) · matᵀ
    r[..6].copy_from_slice(&mjcf::math::rotate_inertia(&inertia, mat));
    // parallel-axis term
    r[0] += mass * (dif[1] * dif[1] + dif[2] * dif[2]);
    r[1] += mass * (dif[0] * dif[0] + dif[2] * dif[2]);
    r[2] += mass * (dif[0] * dif[0] + dif[1] * dif[1]);
    r[3] -= mass * dif[0] * dif[1];
    r[4] -= mass * dif[0] * dif[2];
    r[5] -= mass * dif[1] * dif[2];
    r[6] = mass * dif[0];
    r[7] = mass * dif[1];
    r[8] = mass * dif[2];
    r[9] = mass;
    r
}

/// A motion subspace vector for a rotation about `axis` through a point `offset` away from the
/// common reference point (`offset` = reference − anchor): `[axis; axis × offset]`.
#[inline(always)]
pub fn dof_rot(axis: V3, offset: V3) -> V6 {
    let c = cross3(axis, offset);
    [axis[0], axis[1], axis[2], c[0], c[1], c[2]]
}

/// A motion subspace vector for a translation along `axis`: `[0; axis]`.
#[inline(always)]
pub fn dof_slide(axis: V3) -> V6 {
    [0.0, 0.0, 0.0, axis[0], axis[1], axis[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn quaternion_rotation_matches_matrix() {
        let mut q = [0.3, -0.2, 0.7, 0.4];
        quat_normalize(&mut q);
        let m = quat_to_mat(q);
        let v = [0.5, -1.5, 2.0];
        assert!(close(&quat_rot(q, v), &mat_vec(&m, v), 1e-14));
        // the conjugate undoes the rotation
        assert!(close(&quat_rot(quat_conj(q), quat_rot(q, v)), &v, 1e-14));
        // composition
        let mut p = [0.9, 0.1, 0.1, -0.3];
        quat_normalize(&mut p);
        let lhs = quat_rot(quat_mul(q, p), v);
        let rhs = quat_rot(q, quat_rot(p, v));
        assert!(close(&lhs, &rhs, 1e-14));
    }

    #[test]
    fn quaternion_integration_is_a_body_frame_rotation() {
        let mut q = quat_axis_angle([0.0, 0.0, 1.0], 0.5);
        // integrate 0.25 rad about the body x axis
        quat_integrate(&mut q, [1.0, 0.0, 0.0], 0.25);
        let expect = quat_mul(
            quat_axis_angle([0.0, 0.0, 1.0], 0.5),
            quat_axis_angle([1.0, 0.0, 0.0], 0.25),
        );
        assert!(close(&q, &expect, 1e-15));
        let rv = quat_to_rotvec(quat_axis_angle([0.0, 0.6, 0.8], 1.2));
        assert!(close(&rv, &[0.0, 0.72, 0.96], 1e-14));
    }

    #[test]
    fn spatial_inertia_gives_kinetic_energy() {
        // a body of mass 2 with principal inertia (1, 2, 3), COM at d from the point
        let mat = quat_to_mat({
            let mut q = [0.8, 0.2, -0.4, 0.3];
            quat_normalize(&mut q);
            q
        });
        let d = [0.3, -0.1, 0.2];
        let i = inert_com([1.0, 2.0, 3.0], &mat, d, 2.0);
        let v: V6 = [0.3, -0.7, 0.2, 1.0, 0.5, -0.25];
        // direct: 0.5 m |v_com|² + 0.5 ωᵀ I_com ω with v_com = v + ω × d
        let w = [v[0], v[1], v[2]];
        let vcom = add3([v[3], v[4], v[5]], cross3(w, d));
        let wl = mat_t_vec(&mat, w);
        let direct = 0.5 * 2.0 * dot3(vcom, vcom)
            + 0.5 * (wl[0] * wl[0] + 2.0 * wl[1] * wl[1] + 3.0 * wl[2] * wl[2]);
        let via = 0.5 * dot6(&v, &inert_mul(&i, &v));
        assert!((direct - via).abs() < 1e-13, "{direct} vs {via}");
    }

    #[test]
    fn normalising_zero_follows_mujoco() {
        let mut v = [0.0; 3];
        assert_eq!(normalize3(&mut v), 0.0);
        assert_eq!(v, [1.0, 0.0, 0.0]);
        let mut q = [0.0; 4];
        quat_normalize(&mut q);
        assert_eq!(q, [1.0, 0.0, 0.0, 0.0]);
    }
}
