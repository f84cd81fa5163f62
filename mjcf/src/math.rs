//! Small fixed-size vector, quaternion and 3×3 inertia math, written to follow MuJoCo's model
//! compiler operation for operation (same formulas, same order, same special cases), so that
//! compiled frames and inertias agree with MuJoCo's to the last bits rather than to a tolerance.
//! (A general linear-algebra crate would give equally good but *different* rounding, and its
//! eigen-solver would pick different principal axes for repeated eigenvalues.)

use crate::model::{Quat, Vec3};

/// MuJoCo's `mjEPS` for the model compiler.
pub const EPS: f64 = 1e-14;
/// MuJoCo's `mjPI`.
pub const PI: f64 = std::f64::consts::PI;

/// Dot product.
#[inline]
pub fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product `a × b`.
#[inline]
pub fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Normalises in place like MuJoCo: returns the previous norm; leaves the vector unchanged when
/// its squared norm is below [`EPS`] (returns 0) or its norm is within [`EPS`] of 1.
pub fn normalize<const N: usize>(v: &mut [f64; N]) -> f64 {
    let mut sq = 0.0;
    for x in v.iter() {
        sq += x * x;
    }
    if sq < EPS {
        return 0.0;
    }
    let n = sq.sqrt();
    if (n - 1.0).abs() > EPS {
        for x in v.iter_mut() {
            *x /= n;
        }
    }
    n
}

/// Row-major rotation matrix of a unit quaternion.
#[inline]
pub fn quat2mat(q: &Quat) -> [f64; 9] {
    if q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0 {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    let (q00, q01, q02, q03) = (q[0] * q[0], q[0] * q[1], q[0] * q[2], q[0] * q[3]);
    let (q11, q12, q13) = (q[1] * q[1], q[1] * q[2], q[1] * q[3]);
    let (q22, q23, q33) = (q[2] * q[2], q[2] * q[3], q[3] * q[3]);
    [
        q00 + q11 - q22 - q33,
        2.0 * (q12 - q03),
        2.0 * (q13 + q02),
        2.0 * (q12 + q03),
        q00 - q11 + q22 - q33,
        2.0 * (q23 - q01),
        2.0 * (q13 - q02),
        2.0 * (q23 + q01),
        q00 - q11 - q22 + q33,
    ]
}

/// Hamilton product `a ⊗ b` (apply `b`, then `a`), not normalised; [`mul_quat`] normalises.
#[inline]
pub fn mul_quat_raw(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Quaternion product `a * b`, normalised.
pub fn mul_quat(a: &Quat, b: &Quat) -> Quat {
    let mut r = mul_quat_raw(a, b);
    normalize(&mut r);
    r
}

/// `M v` for a row-major 3×3 matrix.
#[inline]
pub fn mat_vec(m: &[f64; 9], v: &Vec3) -> Vec3 {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

/// Rotates a vector by a unit quaternion.
#[inline]
pub fn rotate(q: &Quat, v: &Vec3) -> Vec3 {
    if v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0 {
        return [0.0; 3];
    }
    if q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0 {
        return *v;
    }
    let t = [
        q[0] * v[0] + q[2] * v[2] - q[3] * v[1],
        q[0] * v[1] + q[3] * v[0] - q[1] * v[2],
        q[0] * v[2] + q[1] * v[1] - q[2] * v[0],
    ];
    [
        v[0] + 2.0 * (q[2] * t[2] - q[3] * t[1]),
        v[1] + 2.0 * (q[3] * t[0] - q[1] * t[2]),
        v[2] + 2.0 * (q[1] * t[1] - q[2] * t[0]),
    ]
}

/// The quaternion that rotates +z onto the (not necessarily unit) vector `v`.
pub fn z_to_quat(v: &Vec3) -> Quat {
    let mut axis = cross(&[0.0, 0.0, 1.0], v);
    let s = normalize(&mut axis);
    if s < 1e-10 {
        axis = [1.0, 0.0, 0.0];
    }
    let ang = s.atan2(v[2]);
    let (sn, cs) = ((ang / 2.0).sin(), (ang / 2.0).cos());
    [cs, axis[0] * sn, axis[1] * sn, axis[2] * sn]
}

/// The quaternion of a frame given its axes (columns of the rotation matrix).
pub fn frame_to_quat(x: &Vec3, y: &Vec3, z: &Vec3) -> Quat {
    let m = [x, y, z]; // m[column][row]
    let mut q = [0.0; 4];
    if m[0][0] + m[1][1] + m[2][2] > 0.0 {
        q[0] = 0.5 * (1.0 + m[0][0] + m[1][1] + m[2][2]).sqrt();
        q[1] = 0.25 * (m[1][2] - m[2][1]) / q[0];
        q[2] = 0.25 * (m[2][0] - m[0][2]) / q[0];
        q[3] = 0.25 * (m[0][1] - m[1][0]) / q[0];
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        q[1] = 0.5 * (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt();
        q[0] = 0.25 * (m[1][2] - m[2][1]) / q[1];
        q[2] = 0.25 * (m[1][0] + m[0][1]) / q[1];
        q[3] = 0.25 * (m[2][0] + m[0][2]) / q[1];
    } else if m[1][1] > m[2][2] {
        q[2] = 0.5 * (1.0 - m[0][0] + m[1][1] - m[2][2]).sqrt();
        q[0] = 0.25 * (m[2][0] - m[0][2]) / q[2];
        q[1] = 0.25 * (m[1][0] + m[0][1]) / q[2];
        q[3] = 0.25 * (m[2][1] + m[1][2]) / q[2];
    } else {
        q[3] = 0.5 * (1.0 - m[0][0] - m[1][1] + m[2][2]).sqrt();
        q[0] = 0.25 * (m[0][1] - m[1][0]) / q[3];
        q[1] = 0.25 * (m[2][0] + m[0][2]) / q[3];
        q[2] = 0.25 * (m[2][1] + m[1][2]) / q[3];
    }
    normalize(&mut q);
    q
}

/// Quaternion of `axisangle` (axis normalised here; angle in radians). `None` if the axis is
/// too short.
pub fn axis_angle_to_quat(axis: &Vec3, angle: f64) -> Option<Quat> {
    let mut a = *axis;
    if normalize(&mut a) < EPS {
        return None;
    }
    let h = angle / 2.0;
    Some([h.cos(), h.sin() * a[0], h.sin() * a[1], h.sin() * a[2]])
}

/// Quaternion of `xyaxes`. `Err` names the degenerate axis.
pub fn xyaxes_to_quat(xy: &[f64; 6]) -> Result<Quat, &'static str> {
    let mut x = [xy[0], xy[1], xy[2]];
    let mut y = [xy[3], xy[4], xy[5]];
    if normalize(&mut x) < EPS {
        return Err("the x axis is too short");
    }
    let d = dot(&x, &y);
    for i in 0..3 {
        y[i] -= x[i] * d;
    }
    if normalize(&mut y) < EPS {
        return Err("the y axis is parallel to the x axis or too short");
    }
    let mut z = cross(&x, &y);
    if normalize(&mut z) < EPS {
        return Err("cross(x axis, y axis) is too short");
    }
    Ok(frame_to_quat(&x, &y, &z))
}

/// Quaternion of `zaxis`. `None` if the axis is too short.
pub fn zaxis_to_quat(z: &Vec3) -> Option<Quat> {
    let mut v = *z;
    if normalize(&mut v) < EPS {
        return None;
    }
    Some(z_to_quat(&v))
}

/// Quaternion of `euler` (radians) with MuJoCo's `eulerseq` (lower case: rotating axes,
/// upper case: fixed axes). `None` if the sequence is invalid.
pub fn euler_to_quat(euler: &Vec3, seq: &[u8; 3]) -> Option<Quat> {
    let mut q = [1.0, 0.0, 0.0, 0.0];
    for i in 0..3 {
        let (s, c) = ((euler[i] / 2.0).sin(), (euler[i] / 2.0).cos());
        let mut r = [c, 0.0, 0.0, 0.0];
        match seq[i] {
            b'x' | b'X' => r[1] = s,
            b'y' | b'Y' => r[2] = s,
            b'z' | b'Z' => r[3] = s,
            _ => return None,
        }
        q = if seq[i].is_ascii_lowercase() {
            mul_quat(&q, &r)
        } else {
            mul_quat(&r, &q)
        };
    }
    normalize(&mut q);
    Some(q)
}

/// Symmetric inertia `[xx, yy, zz, xy, xz, yz]` of principal moments `local` in a frame rotated
/// by `q`.
pub fn global_inertia(local: &Vec3, q: &Quat) -> [f64; 6] {
    rotate_inertia(local, &quat2mat(q))
}

/// Symmetric inertia `[xx, yy, zz, xy, xz, yz]` of principal moments `local` in the frame of
/// the row-major rotation matrix `m` (local → world): `m · diag(local) · mᵀ`.
#[inline]
pub fn rotate_inertia(local: &Vec3, m: &[f64; 9]) -> [f64; 6] {
    let t = [
        m[0] * local[0],
        m[3] * local[0],
        m[6] * local[0],
        m[1] * local[1],
        m[4] * local[1],
        m[7] * local[1],
        m[2] * local[2],
        m[5] * local[2],
        m[8] * local[2],
    ];
    [
        m[0] * t[0] + m[1] * t[3] + m[2] * t[6],
        m[3] * t[1] + m[4] * t[4] + m[5] * t[7],
        m[6] * t[2] + m[7] * t[5] + m[8] * t[8],
        m[0] * t[1] + m[1] * t[4] + m[2] * t[7],
        m[0] * t[2] + m[1] * t[5] + m[2] * t[8],
        m[3] * t[2] + m[4] * t[5] + m[5] * t[8],
    ]
}

/// Parallel-axis term of a point mass at offset `d`, as `[xx, yy, zz, xy, xz, yz]`.
pub fn off_center(mass: f64, d: &Vec3) -> [f64; 6] {
    [
        mass * (d[1] * d[1] + d[2] * d[2]),
        mass * (d[0] * d[0] + d[2] * d[2]),
        mass * (d[0] * d[0] + d[1] * d[1]),
        -mass * d[0] * d[1],
        -mass * d[0] * d[2],
        -mass * d[1] * d[2],
    ]
}

fn transpose(m: &[f64; 9]) -> [f64; 9] {
    [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]]
}

/// `a · b` for row-major 3×3 matrices.
pub fn mat_mul(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    let mut r = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
    r
}

const EIG_EPS: f64 = 1e-12;

/// Eigen-decomposition of a symmetric 3×3 matrix by quaternion Jacobi rotations (MuJoCo's
/// scheme): eigenvalues in decreasing order and the quaternion of the eigenvector frame.
pub fn eig3(mat: &[f64; 9]) -> (Vec3, Quat) {
    let mut q: Quat = [1.0, 0.0, 0.0, 0.0];
    let mut eigval = [0.0; 3];
    for _ in 0..500 {
        let v = quat2mat(&q);
        let d = mat_mul(&mat_mul(&transpose(&v), mat), &v);
        eigval = [d[0], d[4], d[8]];
        let (rk, ck, rotk) = if d[1].abs() > d[2].abs() && d[1].abs() > d[5].abs() {
            (0, 1, 2)
        } else if d[2].abs() > d[5].abs() {
            (0, 2, 1)
        } else {
            (1, 2, 0)
        };
        let off = d[3 * rk + ck];
        if off.abs() < EIG_EPS {
            break;
        }
        let tau = (d[4 * ck] - d[4 * rk]) / (2.0 * off);
        let t = if tau >= 0.0 {
            1.0 / (tau + (1.0 + tau * tau).sqrt())
        } else {
            -1.0 / (-tau + (1.0 + tau * tau).sqrt())
        };
        let c = 1.0 / (1.0 + t * t).sqrt();
        if c > 1.0 - EIG_EPS {
            break;
        }
        let mut r = [0.0; 4];
        let h = (0.5 - 0.5 * c).sqrt();
        r[rotk + 1] = if tau >= 0.0 { -h } else { h };
        if rotk == 1 {
            r[rotk + 1] = -r[rotk + 1];
        }
        r[0] = (1.0 - r[rotk + 1] * r[rotk + 1]).sqrt();
        normalize(&mut r);
        q = mul_quat(&q, &r);
        normalize(&mut q);
    }
    // Sort decreasingly (bubble sort over pairs 0-1, 1-2, 0-1), rotating the frame with each swap.
    for j in 0..3 {
        let j1 = j % 2;
        if eigval[j1] + EIG_EPS < eigval[j1 + 1] {
            eigval.swap(j1, j1 + 1);
            // MuJoCo's literal (not FRAC_1_SQRT_2: the last bits differ).
            #[allow(clippy::approx_constant)]
            let mut r = [0.707106781186548, 0.0, 0.0, 0.0];
            r[(j1 + 2) % 3 + 1] = r[0];
            q = mul_quat(&q, &r);
            normalize(&mut q);
        }
    }
    (eigval, q)
}

/// Principal axes of a full inertia `[xx, yy, zz, xy, xz, yz]`: (quaternion, moments), or an
/// error when an eigenvalue is not positive.
pub fn principal_inertia(full: &[f64; 6]) -> Result<(Quat, Vec3), &'static str> {
    let m = [
        full[0], full[3], full[4], full[3], full[1], full[5], full[4], full[5], full[2],
    ];
    let (val, q) = eig3(&m);
    if val[2] < EPS {
        return Err("inertia must have positive eigenvalues");
    }
    Ok((q, val))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_to_quat_maps_z_onto_the_vector() {
        for v in [
            [1.0, 0.0, 0.0],
            [0.3, -0.4, 0.5],
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0],
        ] {
            let q = z_to_quat(&v);
            let z = rotate(&q, &[0.0, 0.0, 1.0]);
            let n = dot(&v, &v).sqrt();
            for i in 0..3 {
                assert!((z[i] - v[i] / n).abs() < 1e-12, "{v:?} -> {z:?}");
            }
        }
    }

    #[test]
    fn eig3_diagonalises() {
        let full = [2.0, 3.0, 4.0, 0.5, -0.2, 0.1];
        let (q, val) = principal_inertia(&full).unwrap();
        assert!(val[0] >= val[1] && val[1] >= val[2]);
        let back = global_inertia(&val, &q);
        // MuJoCo stops rotating once a Jacobi rotation's cosine exceeds 1 - 1e-12 (angles
        // below ~1.4e-6 rad), so the reconstruction is good to ~1e-8, not to rounding.
        for i in 0..6 {
            assert!((back[i] - full[i]).abs() < 1e-7, "{back:?} vs {full:?}");
        }
    }

    #[test]
    fn xyaxes_identity() {
        let q = xyaxes_to_quat(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]).unwrap();
        assert_eq!(q, [1.0, 0.0, 0.0, 0.0]);
        assert!(xyaxes_to_quat(&[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]).is_err());
    }
}
