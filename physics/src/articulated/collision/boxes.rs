//! Sphere–box (MuJoCo's algorithm: clamp the centre into the box; a centre inside pushes out
//! through the nearest face) and capsule–box.
//!
//! Capsule–box differs from MuJoCo's special-purpose routine: the signed distance from the box
//! is convex along the capsule's segment, so its minimiser is found by golden-section search,
//! and a sphere–box contact is made there and at each segment end that is within the margin
//! (a capsule lying on a face gets its two end contacts, one crossing an edge gets the
//! contact at the edge). At most 3 contacts, within MuJoCo's bound of 4.

use super::{PreContact, Scene};
use crate::articulated::spatial::*;

/// Sphere (`c`, `r`) against a box (`bpos`, `bmat`, half-sizes `h`); normal from the sphere to
/// the box.
pub fn raw_sphere_box(
    c: V3,
    r: f64,
    bpos: V3,
    bmat: &M3,
    h: V3,
    margin: f64,
    out: &mut PreContact,
) -> bool {
    let center = mat_t_vec(bmat, sub3(c, bpos));
    let clamped = [
        center[0].clamp(-h[0], h[0]),
        center[1].clamp(-h[1], h[1]),
        center[2].clamp(-h[2], h[2]),
    ];
    let mut tmp = sub3(clamped, center);
    let mut dist = normalize3(&mut tmp);
    if dist - r > margin {
        return false;
    }
    let pos;
    if dist <= MINVAL {
        // centre inside: leave through the nearest face
        let mut closest = (h[0] + h[1] + h[2]) * 2.0;
        let mut k = 0;
        for i in 0..6 {
            let face = if i % 2 == 1 { h[i / 2] } else { -h[i / 2] };
            let d = (face - center[i / 2]).abs();
            if closest > d {
                closest = d;
                k = i;
            }
        }
        let mut nearest = [0.0; 3];
        nearest[k / 2] = if k % 2 == 1 { -1.0 } else { 1.0 };
        pos = add3(center, scl3(nearest, (r - closest) / 2.0));
        out.normal = mat_vec(bmat, nearest);
        dist = -closest;
    } else {
        let deepest = add3(center, scl3(tmp, r));
        pos = scl3(add3(clamped, deepest), 0.5);
        out.normal = mat_vec(bmat, tmp);
    }
    out.pos = add3(mat_vec(bmat, pos), bpos);
    out.dist = dist - r;
    out.tangent = [0.0; 3];
    true
}

/// Sphere : box.
pub fn sphere_box(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    raw_sphere_box(
        s.xpos[g1],
        s.geoms[g1].size[0],
        s.xpos[g2],
        &s.xmat[g2],
        s.geoms[g2].size,
        margin,
        &mut out[0],
    ) as usize
}

/// Signed distance from a point (box-local coordinates) to a box with half-sizes `h`.
fn box_sdf(p: V3, h: V3) -> f64 {
    let q = [p[0].abs() - h[0], p[1].abs() - h[1], p[2].abs() - h[2]];
    let outside = norm3([q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)]);
    outside + q[0].max(q[1]).max(q[2]).min(0.0)
}

/// Minimiser over `t ∈ [-1, 1]` of a convex function (golden-section search).
pub fn argmin_convex(f: impl Fn(f64) -> f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (-1.0f64, 1.0f64);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..60 {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
        if b - a < 1e-12 {
            break;
        }
    }
    let t = 0.5 * (a + b);
    // the ends may be better when the minimum sits on the boundary
    let (fa, fb, ft) = (f(-1.0), f(1.0), f(t));
    if fa <= ft && fa <= fb {
        -1.0
    } else if fb <= ft {
        1.0
    } else {
        t
    }
}

/// Capsule : box.
pub fn capsule_box(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    let (c, bpos) = (s.xpos[g1], s.xpos[g2]);
    let (r, half) = (s.geoms[g1].size[0], s.geoms[g1].size[1]);
    let bmat = &s.xmat[g2];
    let h = s.geoms[g2].size;
    let axis = [s.xmat[g1][2], s.xmat[g1][5], s.xmat[g1][8]];
    let seg = scl3(axis, half);
    let lc = mat_t_vec(bmat, sub3(c, bpos));
    let ls = mat_t_vec(bmat, seg);
    let sdf = |t: f64| box_sdf(add_scl3(lc, ls, t), h);
    let tmin = argmin_convex(sdf);
    let dmin = sdf(tmin);
    if dmin - r > margin {
        return 0;
    }
    let mut cnt = 0;
    let mut ends = [false; 2];
    for (k, t) in [-1.0, 1.0].into_iter().enumerate() {
        if raw_sphere_box(add_scl3(c, seg, t), r, bpos, bmat, h, margin, &mut out[cnt]) {
            ends[k] = true;
            cnt += 1;
        }
    }
    let interior = (tmin - 1.0).abs() > 1e-6 && (tmin + 1.0).abs() > 1e-6;
    let end_min = [-1.0, 1.0]
        .iter()
        .zip(ends)
        .filter(|(_, hit)| *hit)
        .map(|(&t, _)| sdf(t))
        .fold(f64::INFINITY, f64::min);
    let needed = cnt == 0 || (interior && dmin < end_min - 1e-9);
    if needed
        && raw_sphere_box(
            add_scl3(c, seg, tmin),
            r,
            bpos,
            bmat,
            h,
            margin,
            &mut out[cnt],
        )
    {
        cnt += 1;
    }
    cnt
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::collision::testutil::{geom, scene};
    use mjcf::GeomKind;

    #[test]
    fn sphere_on_box_face_edge_and_inside() {
        let h = [0.5, 0.5, 0.5];
        let mut c = PreContact::default();
        assert!(raw_sphere_box(
            [0.0, 0.0, 0.58],
            0.1,
            [0.0; 3],
            &EYE3,
            h,
            0.0,
            &mut c
        ));
        assert!((c.dist + 0.02).abs() < 1e-12 && (c.normal[2] + 1.0).abs() < 1e-12);
        assert!((c.pos[2] - 0.49).abs() < 1e-12);
        // centre inside, closest to the +x face
        assert!(raw_sphere_box(
            [0.45, 0.0, 0.1],
            0.1,
            [0.0; 3],
            &EYE3,
            h,
            0.0,
            &mut c
        ));
        assert!((c.dist + 0.15).abs() < 1e-12 && (c.normal[0] + 1.0).abs() < 1e-12);
        assert!(!raw_sphere_box(
            [0.0, 0.0, 0.7],
            0.1,
            [0.0; 3],
            &EYE3,
            h,
            0.05,
            &mut c
        ));
    }

    #[test]
    fn capsule_on_box_lies_on_two_points_or_crosses_an_edge() {
        let geoms = [
            geom(GeomKind::Capsule, [0.1, 0.3, 0.0]),
            geom(GeomKind::Box, [1.0, 1.0, 0.5]),
        ];
        let mx = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let xmat = [mx, EYE3];
        let mut out = [PreContact::default(); 4];
        // flat on top, 5 mm into the face
        let xpos = [[0.0, 0.0, 0.595], [0.0; 3]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(capsule_box(&s, 0, 1, 0.0, &mut out), 2);
        assert!(out[..2].iter().all(|c| (c.dist + 0.005).abs() < 1e-9));
        // tilted over the box edge at x = 1: only the middle touches the edge
        let tilt = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2 + 0.5,
        ));
        let xmat = [tilt, EYE3];
        let xpos = [[1.0, 0.0, 0.59], [0.0; 3]];
        let s = scene(&geoms, &xpos, &xmat);
        let n = capsule_box(&s, 0, 1, 0.0, &mut out);
        assert_eq!(n, 1);
        // closest segment point is 0.07898 m from the edge at (1, 0, 0.5)
        assert!((out[0].dist + 0.02102).abs() < 1e-4, "{:?}", out[0]);
        assert!(out[0].normal[0] < 0.0 && out[0].normal[2] < 0.0);
    }
}
