//! Analytic colliders between planes, spheres, capsules, cylinders and ellipsoids, with
//! MuJoCo's contact points, normals and contact counts (capsule–plane: one contact per end
//! sphere, tangent along the capsule; box– and cylinder–plane: up to 4; parallel capsules: 2).
//!
//! Every function returns contacts whose signed distance is at most `margin`, with the normal
//! pointing from the first geom to the second and the position midway between the surfaces.

use super::{PreContact, Scene};
use crate::articulated::spatial::*;

#[inline]
fn plane_normal(m: &M3) -> V3 {
    [m[2], m[5], m[8]]
}

#[inline]
fn z_axis(m: &M3) -> V3 {
    [m[2], m[5], m[8]]
}

/// Plane (through `ppos`, normal `n`) against a sphere of radius `r` at `c`.
#[inline]
pub fn raw_plane_sphere(ppos: V3, n: V3, c: V3, r: f64, margin: f64, out: &mut PreContact) -> bool {
    let cdist = dot3(sub3(c, ppos), n);
    if cdist > margin + r {
        return false;
    }
    let dist = cdist - r;
    out.dist = dist;
    out.pos = add3(c, scl3(n, -dist / 2.0 - r));
    out.normal = n;
    out.tangent = [0.0; 3];
    true
}

/// Plane : sphere.
pub fn plane_sphere(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    let n = plane_normal(&s.xmat[g1]);
    raw_plane_sphere(
        s.xpos[g1],
        n,
        s.xpos[g2],
        s.geoms[g2].size[0],
        margin,
        &mut out[0],
    ) as usize
}

/// Plane : capsule (one contact per end sphere).
pub fn plane_capsule(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let n = plane_normal(&s.xmat[g1]);
    let axis = z_axis(&s.xmat[g2]);
    let size = s.geoms[g2].size;
    let seg = scl3(axis, size[1]);
    let c = s.xpos[g2];
    let mut cnt = 0;
    for end in [add3(c, seg), sub3(c, seg)] {
        if raw_plane_sphere(s.xpos[g1], n, end, size[0], margin, &mut out[cnt]) {
            out[cnt].tangent = axis;
            cnt += 1;
        }
    }
    cnt
}

/// Plane : ellipsoid (the support point).
pub fn plane_ellipsoid(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let n = plane_normal(&s.xmat[g1]);
    let m = &s.xmat[g2];
    let size = s.geoms[g2].size;
    // support point of the ellipsoid in direction −n
    let local = mat_t_vec(m, scl3(n, -1.0));
    let su = [local[0] * size[0], local[1] * size[1], local[2] * size[2]];
    let len = norm3(su).max(MINVAL);
    let p_local = [
        su[0] * size[0] / len,
        su[1] * size[1] / len,
        su[2] * size[2] / len,
    ];
    let p = add3(s.xpos[g2], mat_vec(m, p_local));
    let dist = dot3(n, sub3(p, s.xpos[g1]));
    if dist > margin {
        return 0;
    }
    out[0] = PreContact {
        dist,
        pos: add3(p, scl3(n, -0.5 * dist)),
        normal: n,
        tangent: [0.0; 3],
    };
    1
}

/// Plane : cylinder (up to 4 contacts on the rim nearest the plane).
pub fn plane_cylinder(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let n = plane_normal(&s.xmat[g1]);
    let m2 = &s.xmat[g2];
    let size = s.geoms[g2].size;
    let pos2 = s.xpos[g2];
    let mut axis = z_axis(m2);
    let mut prjaxis = dot3(n, axis);
    if prjaxis > 0.0 {
        axis = scl3(axis, -1.0);
        prjaxis = -prjaxis;
    }
    let dist0 = dot3(sub3(pos2, s.xpos[g1]), n);
    // rim direction pointing most against the normal
    let mut vec = sub3(scl3(axis, prjaxis), n);
    let len_sqr = dot3(vec, vec);
    if len_sqr >= MINVAL * MINVAL {
        vec = scl3(vec, size[0] / len_sqr.sqrt());
    } else {
        vec = [m2[0] * size[0], m2[3] * size[0], m2[6] * size[0]];
    }
    let prjvec = dot3(vec, n);
    let axis = scl3(axis, size[1]);
    let prjaxis = prjaxis * size[1];
    let mut cnt = 0;
    let mut push = |dist: f64, p: V3, out: &mut [PreContact]| {
        out[cnt] = PreContact {
            dist,
            pos: add3(p, scl3(n, -dist * 0.5)),
            normal: n,
            tangent: [0.0; 3],
        };
        cnt += 1;
    };
    let d1 = dist0 + prjaxis + prjvec;
    if d1 > margin {
        return 0;
    }
    push(d1, add3(add3(pos2, vec), axis), out);
    let d2 = dist0 - prjaxis + prjvec;
    if d2 <= margin {
        push(d2, sub3(add3(pos2, vec), axis), out);
    }
    let prjvec1 = -prjvec * 0.5;
    let d3 = dist0 + prjaxis + prjvec1;
    if d3 <= margin {
        let mut vec1 = cross3(vec, axis);
        normalize3(&mut vec1);
        let vec1 = scl3(vec1, size[0] * 3f64.sqrt() / 2.0);
        let base = add3(add3(pos2, axis), scl3(vec, -0.5));
        push(d3, add3(base, vec1), out);
        push(d3, sub3(base, vec1), out);
    }
    cnt
}

/// Plane : box (the up to 4 deepest corners below the margin, in corner order).
pub fn plane_box(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    let n = plane_normal(&s.xmat[g1]);
    let m2 = &s.xmat[g2];
    let size = s.geoms[g2].size;
    let pos2 = s.xpos[g2];
    let dist = dot3(sub3(pos2, s.xpos[g1]), n);
    let mut cnt = 0;
    for i in 0..8 {
        let v = [
            if i & 1 != 0 { size[0] } else { -size[0] },
            if i & 2 != 0 { size[1] } else { -size[1] },
            if i & 4 != 0 { size[2] } else { -size[2] },
        ];
        let corner = mat_vec(m2, v);
        let ldist = dot3(n, corner);
        if dist + ldist > margin || ldist > 0.0 {
            continue;
        }
        let d = dist + ldist;
        out[cnt] = PreContact {
            dist: d,
            pos: add3(add3(corner, pos2), scl3(n, -d / 2.0)),
            normal: n,
            tangent: [0.0; 3],
        };
        cnt += 1;
        if cnt >= 4 {
            break;
        }
    }
    cnt
}

/// Sphere (`c1`, `r1`) against sphere (`c2`, `r2`); `z1`, `z2` break the tie of equal centres.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn raw_sphere_sphere(
    c1: V3,
    r1: f64,
    z1: V3,
    c2: V3,
    r2: f64,
    z2: V3,
    margin: f64,
    out: &mut PreContact,
) -> bool {
    let dif = sub3(c1, c2);
    let cd2 = dot3(dif, dif);
    let min_dist = margin + r1 + r2;
    if cd2 > min_dist * min_dist {
        return false;
    }
    let dist = cd2.sqrt() - r1 - r2;
    let mut normal = sub3(c2, c1);
    let len = normalize3(&mut normal);
    if len < MINVAL {
        normal = cross3(z1, z2);
        normalize3(&mut normal);
    }
    out.dist = dist;
    out.normal = normal;
    out.pos = add3(c1, scl3(normal, r1 + dist / 2.0));
    out.tangent = [0.0; 3];
    true
}

/// Sphere : sphere.
pub fn sphere_sphere(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    raw_sphere_sphere(
        s.xpos[g1],
        s.geoms[g1].size[0],
        z_axis(&s.xmat[g1]),
        s.xpos[g2],
        s.geoms[g2].size[0],
        z_axis(&s.xmat[g2]),
        margin,
        &mut out[0],
    ) as usize
}

/// Sphere : capsule.
pub fn sphere_capsule(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let axis = z_axis(&s.xmat[g2]);
    let len = s.geoms[g2].size[1];
    let x = dot3(axis, sub3(s.xpos[g1], s.xpos[g2])).clamp(-len, len);
    let near = add3(s.xpos[g2], scl3(axis, x));
    raw_sphere_sphere(
        s.xpos[g1],
        s.geoms[g1].size[0],
        z_axis(&s.xmat[g1]),
        near,
        s.geoms[g2].size[0],
        axis,
        margin,
        &mut out[0],
    ) as usize
}

/// Capsule : capsule (1 contact, or 2 when the axes are parallel).
pub fn capsule_capsule(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let (sz1, sz2) = (s.geoms[g1].size, s.geoms[g2].size);
    let (p1, p2) = (s.xpos[g1], s.xpos[g2]);
    let (z1, z2) = (z_axis(&s.xmat[g1]), z_axis(&s.xmat[g2]));
    let a1 = scl3(z1, sz1[1]);
    let a2 = scl3(z2, sz2[1]);
    let dif = sub3(p1, p2);
    let ma = dot3(a1, a1);
    let mb = -dot3(a1, a2);
    let mc = dot3(a2, a2);
    let u = -dot3(a1, dif);
    let v = dot3(a2, dif);
    let det = ma * mc - mb * mb;
    let sphere = |x1: f64, x2: f64, o: &mut PreContact| {
        raw_sphere_sphere(
            add3(p1, scl3(a1, x1)),
            sz1[0],
            z1,
            add3(p2, scl3(a2, x2)),
            sz2[0],
            z2,
            margin,
            o,
        )
    };
    if det.abs() >= MINVAL {
        let mut x1 = (mc * u - mb * v) / det;
        let mut x2 = (ma * v - mb * u) / det;
        if x1 > 1.0 {
            x1 = 1.0;
            x2 = (v - mb) / mc;
        } else if x1 < -1.0 {
            x1 = -1.0;
            x2 = (v + mb) / mc;
        }
        if x2 > 1.0 {
            x2 = 1.0;
            x1 = ((u - mb) / ma).clamp(-1.0, 1.0);
        } else if x2 < -1.0 {
            x2 = -1.0;
            x1 = ((u + mb) / ma).clamp(-1.0, 1.0);
        }
        return sphere(x1, x2, &mut out[0]) as usize;
    }
    // parallel axes: up to two contacts from the segment ends
    let mut n = 0;
    let candidates = [
        (1.0, ((v - mb) / mc).clamp(-1.0, 1.0)),
        (-1.0, ((v + mb) / mc).clamp(-1.0, 1.0)),
        (((u - mb) / ma).clamp(-1.0, 1.0), 1.0),
        (((u + mb) / ma).clamp(-1.0, 1.0), -1.0),
    ];
    for (x1, x2) in candidates {
        if n >= 2 {
            break;
        }
        if sphere(x1, x2, &mut out[n]) {
            n += 1;
        }
    }
    n
}

/// Sphere : cylinder (side, cap or rim).
pub fn sphere_cylinder(
    s: &Scene,
    g1: usize,
    g2: usize,
    margin: f64,
    out: &mut [PreContact],
) -> usize {
    let (p1, p2) = (s.xpos[g1], s.xpos[g2]);
    let r1 = s.geoms[g1].size[0];
    let z1 = z_axis(&s.xmat[g1]);
    let m2 = &s.xmat[g2];
    let (radius, height) = (s.geoms[g2].size[0], s.geoms[g2].size[1]);
    let axis = z_axis(m2);
    let vec = sub3(p1, p2);
    let x = dot3(axis, vec);
    let a_proj = scl3(axis, x);
    let p_proj = sub3(vec, a_proj);
    let p_sqr = dot3(p_proj, p_proj);
    let mut side = x.abs() < height;
    let mut cap = p_sqr < radius * radius;
    if side && cap {
        let dist_cap = height - x.abs();
        let dist_radius = radius - p_sqr.sqrt();
        if dist_cap < dist_radius {
            side = false;
        } else {
            cap = false;
        }
    }
    if side {
        return raw_sphere_sphere(
            p1,
            r1,
            z1,
            add3(a_proj, p2),
            radius,
            axis,
            margin,
            &mut out[0],
        ) as usize;
    }
    if cap {
        let (cpos, cn) = if x > 0.0 {
            (add3(p2, scl3(axis, height)), axis)
        } else {
            (sub3(p2, scl3(axis, height)), scl3(axis, -1.0))
        };
        // plane (cap) : sphere, then flip so the normal points from the sphere
        if raw_plane_sphere(cpos, cn, p1, r1, margin, &mut out[0]) {
            out[0].normal = scl3(out[0].normal, -1.0);
            return 1;
        }
        return 0;
    }
    // rim
    let rim = add3(
        add3(
            scl3(p_proj, radius / p_sqr.sqrt()),
            scl3(axis, if x > 0.0 { height } else { -height }),
        ),
        p2,
    );
    raw_sphere_sphere(p1, r1, z1, rim, 0.0, axis, margin, &mut out[0]) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::collision::testutil::{geom, scene};
    use mjcf::GeomKind;

    #[test]
    fn capsule_lying_on_a_plane_touches_at_both_ends() {
        let geoms = [
            geom(GeomKind::Plane, [1.0, 1.0, 0.1]),
            geom(GeomKind::Capsule, [0.1, 0.5, 0.0]),
        ];
        // capsule along x (rotate z to x), centre 0.09 above the plane: 1 cm penetration
        let m_cap = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let xpos = [[0.0; 3], [0.0, 0.0, 0.09]];
        let xmat = [EYE3, m_cap];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); 2];
        let n = plane_capsule(&s, 0, 1, 0.0, &mut out);
        assert_eq!(n, 2);
        for c in &out {
            assert!((c.dist + 0.01).abs() < 1e-12);
            assert!((c.pos[2] + 0.005).abs() < 1e-12);
            assert!((c.pos[0].abs() - 0.5).abs() < 1e-12);
            assert_eq!(c.normal, [0.0, 0.0, 1.0]);
        }
        // lifted above the margin: nothing
        let xpos = [[0.0; 3], [0.0, 0.0, 0.2]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(plane_capsule(&s, 0, 1, 0.05, &mut out), 0);
        assert_eq!(plane_capsule(&s, 0, 1, 0.15, &mut out), 2);
    }

    #[test]
    fn crossing_capsules_touch_at_closest_points() {
        let geoms = [
            geom(GeomKind::Capsule, [0.1, 1.0, 0.0]),
            geom(GeomKind::Capsule, [0.1, 1.0, 0.0]),
        ];
        let mx = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let my = quat_to_mat(quat_axis_angle(
            [1.0, 0.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let xpos = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.15]];
        let xmat = [mx, my];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); 2];
        assert_eq!(capsule_capsule(&s, 0, 1, 0.0, &mut out), 1);
        assert!((out[0].dist + 0.05).abs() < 1e-12);
        assert!((out[0].normal[2] - 1.0).abs() < 1e-12);
        assert!((out[0].pos[0] - 0.3).abs() < 1e-12 && out[0].pos[1].abs() < 1e-12);
        // parallel capsules side by side: two contacts
        let xmat = [mx, mx];
        let xpos = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.19]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(capsule_capsule(&s, 0, 1, 0.0, &mut out), 2);
        assert!((out[0].dist + 0.01).abs() < 1e-12 && (out[1].dist + 0.01).abs() < 1e-12);
    }

    #[test]
    fn box_and_cylinder_rest_on_a_plane_with_four_points() {
        let geoms = [
            geom(GeomKind::Plane, [1.0, 1.0, 0.1]),
            geom(GeomKind::Box, [0.2, 0.3, 0.1]),
        ];
        let xpos = [[0.0; 3], [0.0, 0.0, 0.099]];
        let xmat = [EYE3, EYE3];
        let s = scene(&geoms, &xpos, &xmat);
        let mut out = [PreContact::default(); 4];
        assert_eq!(plane_box(&s, 0, 1, 0.0, &mut out), 4);
        assert!(out.iter().all(|c| (c.dist + 0.001).abs() < 1e-12));
        let geoms = [
            geom(GeomKind::Plane, [1.0, 1.0, 0.1]),
            geom(GeomKind::Cylinder, [0.2, 0.1, 0.0]),
        ];
        let s = scene(&geoms, &xpos, &xmat);
        // upright: the deepest rim point and two more at ±120° (MuJoCo's triangle)
        assert_eq!(plane_cylinder(&s, 0, 1, 0.0, &mut out), 3);
        assert!(out[..3].iter().all(|c| (c.dist + 0.001).abs() < 1e-12));
        // lying on its side (half-length 0.1 along x), radius 0.2: both rim ends touch
        let lying = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        let xpos2 = [[0.0; 3], [0.0, 0.0, 0.199]];
        let xmat2 = [EYE3, lying];
        let s2 = scene(&geoms, &xpos2, &xmat2);
        assert_eq!(plane_cylinder(&s2, 0, 1, 0.0, &mut out), 2);
        assert!(out[..2].iter().all(|c| (c.dist + 0.001).abs() < 1e-12));
        assert!((out[0].pos[0] - out[1].pos[0]).abs() > 0.19);
        // ellipsoid: the lowest point
        let geoms = [
            geom(GeomKind::Plane, [1.0, 1.0, 0.1]),
            geom(GeomKind::Ellipsoid, [0.3, 0.2, 0.1]),
        ];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(plane_ellipsoid(&s, 0, 1, 0.0, &mut out), 1);
        assert!((out[0].dist + 0.001).abs() < 1e-12);
    }

    #[test]
    fn sphere_against_cylinder_side_and_cap() {
        let geoms = [
            geom(GeomKind::Sphere, [0.1, 0.0, 0.0]),
            geom(GeomKind::Cylinder, [0.2, 0.3, 0.0]),
        ];
        let xmat = [EYE3, EYE3];
        let mut out = [PreContact::default(); 1];
        // side: sphere at x = 0.29 → penetration 0.01
        let xpos = [[0.29, 0.0, 0.0], [0.0; 3]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(sphere_cylinder(&s, 0, 1, 0.0, &mut out), 1);
        assert!((out[0].dist + 0.01).abs() < 1e-12 && (out[0].normal[0] + 1.0).abs() < 1e-12);
        // cap: sphere above the top at z = 0.38 → penetration 0.02, normal from sphere down
        let xpos = [[0.05, 0.0, 0.38], [0.0; 3]];
        let s = scene(&geoms, &xpos, &xmat);
        assert_eq!(sphere_cylinder(&s, 0, 1, 0.0, &mut out), 1);
        assert!((out[0].dist + 0.02).abs() < 1e-12 && (out[0].normal[2] + 1.0).abs() < 1e-12);
    }
}
