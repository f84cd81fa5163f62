//! MuJoCo 4's multi-contact step for a cylinder on a box face.
//!
//! The first contact of a cylinder pair comes from GJK/EPA (`super::convex`); when a cap or
//! the side of the cylinder lies on a face of the box, MuJoCo 4 replaces it by the vertices of
//! that feature clipped by the face, each with its own depth. This module reproduces that step
//! (by hand: no crate makes MuJoCo's contact set).

use super::{PreContact, Scene};
use crate::articulated::spatial::*;

/// Most contacts of a cylinder–box pair (a cap clipped by a box face, reduced to a
/// quadrilateral).
pub const CYLINDER_BOX_CONTACTS: usize = 4;

/// MuJoCo's tolerance for two faces facing each other (~5.1°).
const FACE_TOL: f64 = 0.996;
/// MuJoCo's tolerance for an edge lying in a face (~5.1°).
const EDGE_TOL: f64 = 0.0888;
/// Vertices of the polygon that stands for a cylinder's cap in the multi-contact step.
const CAP_VERTICES: usize = 16;
/// Angle index (× 2π/16) of the cap polygon's first vertex; the polygon runs clockwise.
const CAP_FIRST: i32 = 7;

/// Face `idx` of a box (+x, −x, +y, −y, +z, −z) as MuJoCo's `boxFace` lists its corners.
fn box_face(pos: V3, mat: &M3, s: V3, idx: usize) -> [V3; 4] {
    let g = |a: f64, b: f64, c: f64| add3(mat_vec(mat, [a, b, c]), pos);
    let (x, y, z) = (s[0], s[1], s[2]);
    match idx {
        0 => [g(x, y, z), g(x, y, -z), g(x, -y, -z), g(x, -y, z)],
        1 => [g(-x, y, -z), g(-x, y, z), g(-x, -y, z), g(-x, -y, -z)],
        2 => [g(-x, y, -z), g(x, y, -z), g(x, y, z), g(-x, y, z)],
        3 => [g(-x, -y, z), g(x, -y, z), g(x, -y, -z), g(-x, -y, -z)],
        4 => [g(-x, y, z), g(x, y, z), g(x, -y, z), g(-x, -y, z)],
        _ => [g(x, y, -z), g(-x, y, -z), g(-x, -y, -z), g(x, -y, -z)],
    }
}

/// Area of the quadrilateral `a b c d` (MuJoCo's `area4`).
fn area4(a: V3, b: V3, c: V3, d: V3) -> f64 {
    let e = cross3(sub3(d, a), sub3(b, d));
    let f = cross3(sub3(c, b), sub3(a, c));
    0.5 * norm3(add3(e, f))
}

/// The four vertices of a polygon chosen by MuJoCo's greedy largest-area search (`polygonQuad`).
fn polygon_quad(p: &[V3]) -> [V3; 4] {
    let n = p.len();
    let nx = |i: usize| (i + 1) % n;
    let (mut b, mut c, mut d) = (1, 2, 3);
    let mut res = [0, 1, 2, 3];
    let mut m = area4(p[0], p[1], p[2], p[3]);
    for a in 0..n {
        loop {
            let m_next = area4(p[a], p[b], p[c], p[nx(d)]);
            if m_next <= m {
                break;
            }
            m = m_next;
            d = nx(d);
            res = [a, b, c, d];
            loop {
                let m_next = area4(p[a], p[b], p[nx(c)], p[d]);
                if m_next <= m {
                    break;
                }
                m = m_next;
                c = nx(c);
                res = [a, b, c, d];
            }
            loop {
                let m_next = area4(p[a], p[nx(b)], p[c], p[d]);
                if m_next <= m {
                    break;
                }
                m = m_next;
                b = nx(b);
                res = [a, b, c, d];
            }
        }
        if b == a {
            b = nx(b);
            if c == b {
                c = nx(c);
                if d == c {
                    d = nx(d);
                }
            }
        }
    }
    res.map(|i| p[i])
}

/// Clips `poly` by the planes through the edges of `face` perpendicular to it (normal `n`) and
/// keeps the vertices on or below the face (MuJoCo's `polygonClip` without the witness step).
fn polygon_clip(face: &[V3; 4], poly: &[V3], n: V3) -> Vec<V3> {
    let mut planes = [([0.0; 3], 0.0); 4];
    for i in 0..4 {
        let (v1, v2) = (face[i], face[(i + 1) % 4]);
        let mut pn = cross3(sub3(v2, v1), sub3(add3(v1, n), v1));
        normalize3(&mut pn);
        planes[i] = (pn, dot3(pn, v1));
    }
    let mut polygon = poly.to_vec();
    for (e, &(pn, pd)) in planes.iter().enumerate() {
        let mut clipped = Vec::with_capacity(2 * polygon.len());
        let inside = |p: V3| dot3(sub3(p, face[e]), pn) > -MINVAL;
        for i in 0..polygon.len() {
            let p = polygon[i];
            let q = polygon[(i + 1) % polygon.len()];
            let pq = sub3(q, p);
            let (in1, in2) = (inside(p), inside(q));
            if !in1 && !in2 {
                continue;
            }
            if in1 && in2 {
                clipped.push(q);
                continue;
            }
            let tmp = dot3(pn, pq);
            if tmp != 0.0 {
                let t = (pd - dot3(pn, p)) / tmp;
                if (0.0..=1.0).contains(&t) {
                    clipped.push(add_scl3(p, pq, t));
                }
            }
            if in2 {
                clipped.push(q);
            }
        }
        polygon = clipped;
    }
    polygon.retain(|v| dot3(sub3(*v, face[0]), n) <= 0.0);
    polygon
}

/// The multi-contact step MuJoCo 4 runs after EPA for a cylinder (`gc`, geom 1) against a box
/// (`gb`): when a cap faces a box face (within 5.1°) the cap, as a 16-gon, is clipped by that
/// face, and when the side lies on it the side line is; every clipped vertex below the face is a
/// contact with its own depth (at most 4, picked by MuJoCo's largest-quad search), normal along
/// the face. `None` when neither feature is aligned (the EPA contact stays alone).
///
/// MuJoCo 4.0.1's source for this step was not available; the polygon (16 vertices, the first
/// at 7·22.5°, clockwise) and the rules were measured against its contacts at the reference
/// states (`tests/data/reference/p_cylinder_pairs.json`; docs/fidelity.md).
pub fn cylinder_box_multi(
    s: &Scene,
    gc: usize,
    gb: usize,
    n: V3,
    margin: f64,
    out: &mut [PreContact],
) -> Option<usize> {
    let (bm, bp, bs) = (&s.xmat[gb], s.xpos[gb], s.geoms[gb].size);
    let mut ln = mat_t_vec(bm, scl3(n, -1.0));
    ln = scl3(ln, 1.0 / dot3(ln, ln).sqrt());
    let idx = (0..6).find(|&i| {
        let sgn = if i % 2 == 0 { 1.0 } else { -1.0 };
        ln[i / 2] * sgn > FACE_TOL
    })?;
    let mut e = [0.0; 3];
    e[idx / 2] = if idx % 2 == 0 { 1.0 } else { -1.0 };
    let nb = mat_vec(bm, e);
    let face = box_face(bp, bm, bs, idx);
    let (cm, cp, r, h) = (
        &s.xmat[gc],
        s.xpos[gc],
        s.geoms[gc].size[0],
        s.geoms[gc].size[1],
    );
    let axis = mat_col(cm, 2);
    let g = |l: V3| add3(mat_vec(cm, l), cp);
    let feature: Vec<V3> = if dot3(axis, nb) < -FACE_TOL || dot3(axis, nb) > FACE_TOL {
        let z = if dot3(axis, nb) < 0.0 { h } else { -h };
        (0..CAP_VERTICES as i32)
            .map(|j| {
                let th = f64::from(CAP_FIRST - j) * std::f64::consts::TAU / CAP_VERTICES as f64;
                g([r * th.cos(), r * th.sin(), z])
            })
            .collect()
    } else if dot3(axis, nb).abs() < EDGE_TOL {
        let l = mat_t_vec(cm, n);
        let len = (l[0] * l[0] + l[1] * l[1]).sqrt();
        let (x, y) = (r * l[0] / len, r * l[1] / len);
        vec![g([x, y, h]), g([x, y, -h])]
    } else {
        return None;
    };
    let mut poly = polygon_clip(&face, &feature, nb);
    if poly.is_empty() {
        return None;
    }
    if poly.len() > 4 {
        poly = polygon_quad(&poly).to_vec();
    } else if feature.len() == 2 && poly.len() > 2 {
        poly = farthest_pair(&poly).to_vec();
    }
    let count = poly.len().min(out.len());
    for (o, v) in out.iter_mut().zip(&poly) {
        let dist = dot3(sub3(*v, face[0]), nb);
        let x2 = add_scl3(*v, nb, dist.abs());
        let mut normal = sub3(*v, x2);
        normalize3(&mut normal);
        *o = PreContact {
            dist: margin + dist,
            pos: scl3(add3(*v, x2), 0.5),
            normal,
            tangent: [0.0; 3],
        };
    }
    Some(count)
}

/// The two most distant vertices (MuJoCo's de-duplication of a clipped edge).
fn farthest_pair(p: &[V3]) -> [V3; 2] {
    let (mut best, mut d) = ((0, 1), 0.0);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let diff = sub3(p[j], p[i]);
            let d2 = dot3(diff, diff);
            if d2 > d {
                d = d2;
                best = (i, j);
            }
        }
    }
    [p[best.0], p[best.1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::collision::testutil::{geom, scene};
    use mjcf::GeomKind;

    #[test]
    fn flat_cap_gives_four_contacts_and_the_side_two() {
        let geoms = [
            geom(GeomKind::Cylinder, [0.1, 0.05, 0.0]),
            geom(GeomKind::Box, [0.5, 0.4, 0.1]),
        ];
        // flat cap 1 mm into the top face: four vertices of the 16-gon, each 1 mm deep
        let xpos = [[0.0, 0.0, 0.149], [0.0; 3]];
        let xmat = [EYE3, EYE3];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); CYLINDER_BOX_CONTACTS];
        let n = cylinder_box_multi(&s, 0, 1, [0.0, 0.0, -1.0], 0.0, &mut out);
        assert_eq!(n, Some(4));
        for c in &out {
            assert!((c.dist + 1e-3).abs() < 1e-15, "{c:?}");
            assert_eq!(c.normal, [0.0, 0.0, -1.0]);
            let r = (c.pos[0].powi(2) + c.pos[1].powi(2)).sqrt();
            assert!((r - 0.1).abs() < 1e-15 && (c.pos[2] - 0.0995).abs() < 1e-15);
        }
        // on its side (axis along y), 0.5 mm deep: the two ends of the lowest line
        let side = quat_to_mat(quat_axis_angle(
            [1.0, 0.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let xpos = [[0.0, 0.0, 0.1995], [0.0; 3]];
        let xmat = [side, EYE3];
        let s = scene(&geoms, &xpos, &xmat);
        let n = cylinder_box_multi(&s, 0, 1, [0.0, 0.0, -1.0], 0.0, &mut out);
        assert_eq!(n, Some(2));
        for c in &out[..2] {
            assert!((c.dist + 5e-4).abs() < 1e-12 && (c.pos[1].abs() - 0.05).abs() < 1e-12);
        }
        // tilted by 30°: neither the cap nor the side lies on the face
        let tilt = quat_to_mat(quat_axis_angle([1.0, 0.0, 0.0], 0.5));
        let xmat = [tilt, EYE3];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(
            cylinder_box_multi(&s, 0, 1, [0.0, 0.0, -1.0], 0.0, &mut out),
            None
        );
    }
}
