//! The remaining convex pairs.
//!
//! * Box–box (ours, f64): separating-axis test over the 15 candidate axes, preferring face
//!   axes on near-ties; a face axis clips the most anti-parallel face of the other box against
//!   the reference face (Sutherland–Hodgman) and makes a contact at every clipped vertex within
//!   the margin (at most 8); an edge axis makes one contact between the two supporting edges.
//!   This is the scheme MuJoCo's own box–box collider describes.
//! * Pairs with an ellipsoid or a cylinder that have no analytic collider (against spheres,
//!   capsules, boxes, ellipsoids, cylinders): one contact from parry's GJK/EPA on the two
//!   support functions, in f64 (`parry3d-f64`; MuJoCo's convex collider is f64 too). For a
//!   cylinder on a box, MuJoCo 4's multi-contact step follows (`super::cylinder_box`);
//!   capsule–cylinder and cylinder–cylinder keep one contact where MuJoCo 4 returns up to 4.

use mjcf::GeomKind;
use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::query::contact::contact_support_map_support_map;
use parry3d_f64::shape::SupportMap;

use super::{PreContact, Scene};
use crate::articulated::spatial::*;

/// A primitive as a parry support map (local frame, z is the axis of capsules and cylinders).
struct Primitive {
    kind: GeomKind,
    size: [f64; 3],
}

impl SupportMap for Primitive {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let s = self.size;
        match self.kind {
            GeomKind::Sphere => dir.normalize_or_zero() * s[0],
            GeomKind::Capsule => {
                let z = if dir.z >= 0.0 { s[1] } else { -s[1] };
                Vector::new(0.0, 0.0, z) + dir.normalize_or_zero() * s[0]
            }
            GeomKind::Box => Vector::new(
                if dir.x >= 0.0 { s[0] } else { -s[0] },
                if dir.y >= 0.0 { s[1] } else { -s[1] },
                if dir.z >= 0.0 { s[2] } else { -s[2] },
            ),
            GeomKind::Cylinder => {
                let r = (dir.x * dir.x + dir.y * dir.y).sqrt();
                let (x, y) = if r > 1e-12 {
                    (s[0] * dir.x / r, s[0] * dir.y / r)
                } else {
                    (0.0, 0.0)
                };
                Vector::new(x, y, if dir.z >= 0.0 { s[1] } else { -s[1] })
            }
            GeomKind::Ellipsoid => {
                let su = Vector::new(dir.x * s[0], dir.y * s[1], dir.z * s[2]);
                let len = su.length().max(1e-20);
                Vector::new(su.x * s[0] / len, su.y * s[1] / len, su.z * s[2] / len)
            }
            GeomKind::Plane | GeomKind::HField => Vector::ZERO,
        }
    }
}

fn pose(pos: V3, mat: &M3) -> Pose {
    let q = mat_to_quat(mat);
    Pose::from_parts(
        Vector::new(pos[0], pos[1], pos[2]),
        Rot3::from_xyzw(q[1], q[2], q[3], q[0]).normalize(),
    )
}

/// Unit quaternion of a rotation matrix.
fn mat_to_quat(m: &M3) -> Q4 {
    let tr = m[0] + m[4] + m[8];
    let mut q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (m[7] - m[5]) / s,
            (m[2] - m[6]) / s,
            (m[3] - m[1]) / s,
        ]
    } else if m[0] > m[4] && m[0] > m[8] {
        let s = (1.0 + m[0] - m[4] - m[8]).sqrt() * 2.0;
        [
            (m[7] - m[5]) / s,
            0.25 * s,
            (m[1] + m[3]) / s,
            (m[2] + m[6]) / s,
        ]
    } else if m[4] > m[8] {
        let s = (1.0 + m[4] - m[0] - m[8]).sqrt() * 2.0;
        [
            (m[2] - m[6]) / s,
            (m[1] + m[3]) / s,
            0.25 * s,
            (m[5] + m[7]) / s,
        ]
    } else {
        let s = (1.0 + m[8] - m[0] - m[4]).sqrt() * 2.0;
        [
            (m[3] - m[1]) / s,
            (m[2] + m[6]) / s,
            (m[5] + m[7]) / s,
            0.25 * s,
        ]
    };
    quat_normalize(&mut q);
    q
}

fn to_v3(v: Vector) -> V3 {
    [v.x, v.y, v.z]
}

/// Two convex primitives through GJK/EPA (one contact).
pub fn convex_convex(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let prim = |g: usize| Primitive {
        kind: s.geoms[g].kind,
        size: s.geoms[g].size,
    };
    let (p1, p2) = (pose(s.xpos[g1], &s.xmat[g1]), pose(s.xpos[g2], &s.xmat[g2]));
    let pos12 = p1.inv_mul(&p2);
    let Some(c) = contact_support_map_support_map(&pos12, &prim(g1), &prim(g2), margin) else {
        return 0;
    };
    let dist = c.dist;
    if dist > margin {
        return 0;
    }
    let w1 = to_v3(p1 * c.point1);
    let w2 = to_v3(p2 * c.point2);
    let mut normal = to_v3(p1.rotation * c.normal1);
    if normalize3(&mut normal) < 0.5 {
        return 0;
    }
    out[0] = PreContact {
        dist,
        pos: scl3(add3(w1, w2), 0.5),
        normal,
        tangent: [0.0; 3],
    };
    1
}

/// Cylinder (geom 1) : box (geom 2): the GJK/EPA contact, replaced by MuJoCo 4's multi-contact
/// step when a cap or the side of the cylinder lies on a face of the box
/// (`super::cylinder_box::cylinder_box_multi`; only without margin, as in MuJoCo).
pub fn cylinder_box(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    if convex_convex(s, g1, g2, margin, &mut out[..1]) == 0 {
        return 0;
    }
    if margin > 0.0 || out.len() == 1 {
        return 1;
    }
    let normal = out[0].normal;
    super::cylinder_box::cylinder_box_multi(s, g1, g2, normal, margin, out).unwrap_or(1)
}

struct BoxFrame {
    c: V3,
    ax: [V3; 3],
    h: V3,
}

impl BoxFrame {
    fn radius(&self, u: V3) -> f64 {
        (0..3).map(|k| self.h[k] * dot3(u, self.ax[k]).abs()).sum()
    }
}

/// A small polygon on the stack (at most 16 vertices; clipping a quad by 4 planes gives 8).
struct Poly {
    v: [V3; 16],
    n: usize,
}

/// Keeps the part of `poly` with `(p − origin)·axis ≤ limit`.
fn clip(poly: &Poly, origin: V3, axis: V3, limit: f64) -> Poly {
    let mut out = Poly {
        v: [[0.0; 3]; 16],
        n: 0,
    };
    let n = poly.n;
    for k in 0..n {
        let p = poly.v[k];
        let q = poly.v[(k + 1) % n];
        let dp = dot3(sub3(p, origin), axis) - limit;
        let dq = dot3(sub3(q, origin), axis) - limit;
        if dp <= 0.0 && out.n < 16 {
            out.v[out.n] = p;
            out.n += 1;
        }
        if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) && out.n < 16 {
            let t = dp / (dp - dq);
            out.v[out.n] = add_scl3(p, sub3(q, p), t);
            out.n += 1;
        }
    }
    out
}

/// Closest points of segments `p0 + s·d0` and `p1 + t·d1`, `s, t ∈ [−1, 1]`.
fn segment_closest(p0: V3, d0: V3, p1: V3, d1: V3) -> (V3, V3) {
    let r = sub3(p0, p1);
    let a = dot3(d0, d0);
    let e = dot3(d1, d1);
    let f = dot3(d1, r);
    let c = dot3(d0, r);
    let b = dot3(d0, d1);
    let den = a * e - b * b;
    let mut s = if den > MINVAL {
        ((b * f - c * e) / den).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < -1.0 {
        t = -1.0;
        s = ((-c - b) / a).clamp(-1.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(-1.0, 1.0);
    }
    (add_scl3(p0, d0, s), add_scl3(p1, d1, t))
}

/// Box : box.
pub fn box_box(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    let mk = |g: usize| {
        let m = &s.xmat[g];
        BoxFrame {
            c: s.xpos[g],
            ax: [mat_col(m, 0), mat_col(m, 1), mat_col(m, 2)],
            h: s.geoms[g].size,
        }
    };
    let (a, b) = (mk(g1), mk(g2));
    let d = sub3(b.c, a.c);
    let scale = a.h[0] + a.h[1] + a.h[2] + b.h[0] + b.h[1] + b.h[2];
    // (separation, axis from a to b, kind: 0 face of a, 1 face of b, 2 edge (i, j))
    let mut best_face = (f64::NEG_INFINITY, [0.0; 3], 0usize, 0usize);
    for (owner, bx) in [(0usize, &a), (1, &b)] {
        for k in 0..3 {
            let mut u = bx.ax[k];
            if dot3(u, d) < 0.0 {
                u = scl3(u, -1.0);
            }
            let sep = dot3(u, d) - a.radius(u) - b.radius(u);
            if sep > margin + 1e-13 * scale {
                return 0;
            }
            if sep > best_face.0 {
                best_face = (sep, u, owner, k);
            }
        }
    }
    let mut best_edge = (f64::NEG_INFINITY, [0.0; 3], 0usize, 0usize);
    for i in 0..3 {
        for j in 0..3 {
            let mut u = cross3(a.ax[i], b.ax[j]);
            let len = norm3(u);
            if len * len < 1e-12 {
                continue;
            }
            u = scl3(u, 1.0 / len);
            if dot3(u, d) < 0.0 {
                u = scl3(u, -1.0);
            }
            let sep = dot3(u, d) - a.radius(u) - b.radius(u);
            if sep > margin + 1e-13 * scale {
                return 0;
            }
            if sep > best_edge.0 {
                best_edge = (sep, u, i, j);
            }
        }
    }
    if best_edge.0 > best_face.0 + 1e-6 * scale {
        // edge–edge: supporting edges of a (towards b) and b (towards a)
        let (sep, n, i, j) = best_edge;
        let mut pa = a.c;
        for k in 0..3 {
            if k != i {
                pa = add_scl3(pa, a.ax[k], a.h[k] * dot3(n, a.ax[k]).signum());
            }
        }
        let mut pb = b.c;
        for k in 0..3 {
            if k != j {
                pb = add_scl3(pb, b.ax[k], -b.h[k] * dot3(n, b.ax[k]).signum());
            }
        }
        let (qa, qb) = segment_closest(pa, scl3(a.ax[i], a.h[i]), pb, scl3(b.ax[j], b.h[j]));
        out[0] = PreContact {
            dist: sep,
            pos: scl3(add3(qa, qb), 0.5),
            normal: n,
            tangent: [0.0; 3],
        };
        return 1;
    }
    // face contact: reference box `r` owns the face, incident box `i`
    let (_, n_ab, owner, k) = best_face;
    let (r, inc, n) = if owner == 0 {
        (&a, &b, n_ab)
    } else {
        (&b, &a, scl3(n_ab, -1.0))
    };
    // n points out of the reference face towards the incident box
    let face_c = add_scl3(r.c, n, r.h[k]);
    // incident face: the most anti-parallel face of the other box
    let mut ik = 0;
    let mut best = -1.0;
    for kk in 0..3 {
        let v = dot3(inc.ax[kk], n).abs();
        if v > best {
            best = v;
            ik = kk;
        }
    }
    let sgn = -dot3(inc.ax[ik], n).signum();
    let ic = add_scl3(inc.c, inc.ax[ik], sgn * inc.h[ik]);
    let (u1, u2) = ((ik + 1) % 3, (ik + 2) % 3);
    let e1 = scl3(inc.ax[u1], inc.h[u1]);
    let e2 = scl3(inc.ax[u2], inc.h[u2]);
    let mut poly = Poly {
        v: [[0.0; 3]; 16],
        n: 4,
    };
    poly.v[..4].copy_from_slice(&[
        add3(add3(ic, e1), e2),
        add3(sub3(ic, e1), e2),
        sub3(sub3(ic, e1), e2),
        sub3(add3(ic, e1), e2),
    ]);
    for kk in 0..3 {
        if kk == k {
            continue;
        }
        poly = clip(&poly, r.c, r.ax[kk], r.h[kk]);
        poly = clip(&poly, r.c, scl3(r.ax[kk], -1.0), r.h[kk]);
        if poly.n == 0 {
            return 0;
        }
    }
    let normal = if owner == 0 { n } else { scl3(n, -1.0) };
    let mut cnt = 0;
    for v in &poly.v[..poly.n] {
        let dist = dot3(sub3(*v, face_c), n);
        if dist > margin || cnt >= out.len() {
            continue;
        }
        out[cnt] = PreContact {
            dist,
            pos: sub3(*v, scl3(n, dist / 2.0)),
            normal,
            tangent: [0.0; 3],
        };
        cnt += 1;
    }
    cnt
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::collision::testutil::{geom, scene};

    #[test]
    fn box_resting_on_box_has_four_face_contacts() {
        let geoms = [
            geom(GeomKind::Box, [1.0, 1.0, 0.5]),
            geom(GeomKind::Box, [0.2, 0.3, 0.1]),
        ];
        let xpos = [[0.0; 3], [0.1, -0.2, 0.598]];
        let rot = quat_to_mat(quat_axis_angle([0.0, 0.0, 1.0], 0.3));
        let xmat = [EYE3, rot];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); 8];
        let n = box_box(&s, 0, 1, 0.0, &mut out);
        assert_eq!(n, 4);
        for c in &out[..n] {
            assert!((c.dist + 0.002).abs() < 1e-12, "{c:?}");
            assert!((c.normal[2] - 1.0).abs() < 1e-12);
        }
        // reversed order: the normal flips
        let n = box_box(&s, 1, 0, 0.0, &mut out);
        assert_eq!(n, 4);
        assert!(out[..n].iter().all(|c| (c.normal[2] + 1.0).abs() < 1e-12));
        // separated
        let xpos = [[0.0; 3], [0.1, -0.2, 0.7]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(box_box(&s, 0, 1, 0.0, &mut out), 0);
    }

    #[test]
    fn ellipsoid_against_box_through_gjk() {
        let geoms = [
            geom(GeomKind::Ellipsoid, [0.3, 0.2, 0.1]),
            geom(GeomKind::Box, [1.0, 1.0, 0.5]),
        ];
        let xpos = [[0.0, 0.0, 0.59], [0.0; 3]];
        let xmat = [EYE3, EYE3];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); 1];
        assert_eq!(convex_convex(&s, 0, 1, 0.0, &mut out), 1);
        assert!((out[0].dist + 0.01).abs() < 1e-5, "{:?}", out[0]);
        assert!((out[0].normal[2] + 1.0).abs() < 1e-4);
        let mut axis = [0.3, -0.5, 0.8];
        normalize3(&mut axis);
        let m = quat_to_mat(quat_axis_angle(axis, 0.9));
        let q = mat_to_quat(&m);
        let back = quat_to_mat(q);
        assert!(
            m.iter()
                .zip(back.iter())
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
    }
}
