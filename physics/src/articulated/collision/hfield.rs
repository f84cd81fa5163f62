//! Height fields against spheres, capsules, boxes, cylinders and ellipsoids.
//!
//! The surface is the triangulation of the sample grid (x spans `±size[0]` over the columns,
//! y spans `±size[1]` over the rows, row 0 at −y, z = `size[2]` · sample), each cell split
//! along its (c, r)–(c+1, r+1) diagonal. Only the cells under the geom's bounding sphere are
//! visited. Per triangle: spheres and capsules use the exact closest point (for a capsule the
//! distance is convex along its segment: the minimiser and the two end spheres, as for
//! boxes); box corners and triangle vertices inside the box are tested as for MuJoCo's
//! box–triangle; cylinders and ellipsoids use their support point against the triangle's
//! face. The normal points from the height field to the geom; a point below the surface
//! inside a triangle is pushed out along the face normal. Contacts closer than a quarter of
//! the geom's size to one already found, with the same normal, are merged (adjacent coplanar
//! triangles); at most [`super::MAX_CON_PAIR`] contacts are kept, the deepest.
//!
//! MuJoCo instead collides the geom with the prism under each triangle through its general
//! convex collider, so contact points can differ slightly on uneven terrain.

use mjcf::GeomKind;

use super::boxes::argmin_convex;
use super::{PreContact, Scene};
use crate::articulated::spatial::*;

/// Bounding test of geom `g2` against height field `g1`.
pub fn bounds_overlap(s: &Scene, g1: usize, g2: usize, reach: f64) -> bool {
    let h = &s.hfields[s.geoms[g1].hfield];
    let p = mat_t_vec(&s.xmat[g1], sub3(s.xpos[g2], s.xpos[g1]));
    let r = s.geoms[g2].rbound + reach;
    p[0].abs() <= h.size[0] + r
        && p[1].abs() <= h.size[1] + r
        && p[2] - r <= s.hfield_zmax[s.geoms[g1].hfield]
        && p[2] + r >= -h.size[3]
}

/// Closest point of triangle `(a, b, c)` to `p`, and whether `p` projects inside it.
fn closest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> (V3, bool) {
    let ab = sub3(b, a);
    let ac = sub3(c, a);
    let ap = sub3(p, a);
    let d1 = dot3(ab, ap);
    let d2 = dot3(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, false);
    }
    let bp = sub3(p, b);
    let d3 = dot3(ab, bp);
    let d4 = dot3(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, false);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (add_scl3(a, ab, v), false);
    }
    let cp = sub3(p, c);
    let d5 = dot3(ab, cp);
    let d6 = dot3(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, false);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (add_scl3(a, ac, w), false);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (add_scl3(b, sub3(c, b), w), false);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (add3(a, add3(scl3(ab, v), scl3(ac, w))), true)
}

/// Sphere (`p`, `r`) against a triangle with outward unit normal `n` (all local).
fn sphere_triangle(p: V3, r: f64, tri: &[V3; 3], n: V3, margin: f64) -> Option<PreContact> {
    let (x, inside) = closest_on_triangle(p, tri[0], tri[1], tri[2]);
    let v = sub3(p, x);
    let (normal, sep) = if inside {
        (n, dot3(v, n))
    } else {
        if dot3(v, n) < 0.0 {
            // below the surface outside this triangle: a neighbour handles it
            return None;
        }
        let mut u = v;
        let d = normalize3(&mut u);
        if d < MINVAL { (n, 0.0) } else { (u, d) }
    };
    let dist = sep - r;
    if dist > margin {
        return None;
    }
    Some(PreContact {
        dist,
        pos: sub3(p, scl3(normal, r + dist / 2.0)),
        normal,
        tangent: [0.0; 3],
    })
}

/// Unsigned distance from `p` to the triangle.
fn tri_dist(p: V3, tri: &[V3; 3]) -> f64 {
    norm3(sub3(p, closest_on_triangle(p, tri[0], tri[1], tri[2]).0))
}

/// Collects the contacts of one triangle (local frame of the height field).
struct Sink<'a> {
    out: &'a mut [PreContact],
    n: usize,
    merge_radius: f64,
}

impl Sink<'_> {
    fn push(&mut self, c: PreContact) {
        let r2 = self.merge_radius * self.merge_radius;
        for e in self.out[..self.n].iter_mut() {
            let d = sub3(e.pos, c.pos);
            if dot3(d, d) < r2 && dot3(e.normal, c.normal) > 0.999 {
                if c.dist < e.dist {
                    *e = c;
                }
                return;
            }
        }
        if self.n < self.out.len() {
            self.out[self.n] = c;
            self.n += 1;
        } else if let Some((k, worst)) = self.out[..self.n]
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.dist.total_cmp(&b.1.dist))
            .map(|(k, e)| (k, e.dist))
            && c.dist < worst
        {
            self.out[k] = c;
        }
    }
}

/// The local-frame description of the geom that collides with the terrain.
enum Shape {
    Sphere {
        c: V3,
        r: f64,
    },
    Capsule {
        c: V3,
        seg: V3,
        r: f64,
    },
    Box {
        c: V3,
        m: M3,
        h: V3,
    },
    Support {
        c: V3,
        m: M3,
        kind: GeomKind,
        size: V3,
    },
}

fn support_point(c: V3, m: &M3, kind: GeomKind, size: V3, dir: V3) -> V3 {
    let l = mat_t_vec(m, dir);
    let p = match kind {
        GeomKind::Ellipsoid => {
            let su = [l[0] * size[0], l[1] * size[1], l[2] * size[2]];
            let len = norm3(su).max(MINVAL);
            [
                su[0] * size[0] / len,
                su[1] * size[1] / len,
                su[2] * size[2] / len,
            ]
        }
        _ => {
            // cylinder: radius along the radial part of dir, half-length along z
            let rad = (l[0] * l[0] + l[1] * l[1]).sqrt();
            let (x, y) = if rad > MINVAL {
                (size[0] * l[0] / rad, size[0] * l[1] / rad)
            } else {
                (0.0, 0.0)
            };
            [x, y, if l[2] >= 0.0 { size[1] } else { -size[1] }]
        }
    };
    add3(c, mat_vec(m, p))
}

fn collide_triangle(shape: &Shape, tri: &[V3; 3], margin: f64, sink: &mut Sink) {
    let mut n = cross3(sub3(tri[1], tri[0]), sub3(tri[2], tri[0]));
    if normalize3(&mut n) < MINVAL {
        return;
    }
    match *shape {
        Shape::Sphere { c, r } => {
            if let Some(k) = sphere_triangle(c, r, tri, n, margin) {
                sink.push(k);
            }
        }
        Shape::Capsule { c, seg, r } => {
            let t = argmin_convex(|t| tri_dist(add_scl3(c, seg, t), tri));
            let mut ends = [None, None];
            for (k, te) in [-1.0, 1.0].into_iter().enumerate() {
                ends[k] = sphere_triangle(add_scl3(c, seg, te), r, tri, n, margin);
            }
            let interior = (t - 1.0).abs() > 1e-6 && (t + 1.0).abs() > 1e-6;
            let end_min = ends
                .iter()
                .flatten()
                .map(|e| e.dist)
                .fold(f64::INFINITY, f64::min);
            for e in ends.into_iter().flatten() {
                sink.push(e);
            }
            if interior
                && let Some(mid) = sphere_triangle(add_scl3(c, seg, t), r, tri, n, margin)
                && (end_min.is_infinite() || mid.dist < end_min - 1e-9)
            {
                sink.push(mid);
            }
        }
        Shape::Box { c, m, h } => {
            for i in 0..8 {
                let v = [
                    if i & 1 != 0 { h[0] } else { -h[0] },
                    if i & 2 != 0 { h[1] } else { -h[1] },
                    if i & 4 != 0 { h[2] } else { -h[2] },
                ];
                let corner = add3(c, mat_vec(&m, v));
                if let Some(k) = sphere_triangle(corner, 0.0, tri, n, margin) {
                    sink.push(k);
                }
            }
            // triangle vertices inside the box: push out through the nearest box face
            for &vtx in tri {
                let local = mat_t_vec(&m, sub3(vtx, c));
                let mut axis = 0;
                let mut depth = f64::INFINITY;
                for k in 0..3 {
                    let dk = h[k] - local[k].abs();
                    if dk < depth {
                        depth = dk;
                        axis = k;
                    }
                }
                if -depth > margin {
                    continue;
                }
                let mut nl = [0.0; 3];
                nl[axis] = if local[axis] > 0.0 { -1.0 } else { 1.0 };
                // normal from the terrain to the box: opposite of the outward box face
                let normal = mat_vec(&m, nl);
                let dist = -depth;
                sink.push(PreContact {
                    dist,
                    pos: add3(vtx, scl3(normal, dist / 2.0)),
                    normal,
                    tangent: [0.0; 3],
                });
            }
        }
        Shape::Support { c, m, kind, size } => {
            let p = support_point(c, &m, kind, size, scl3(n, -1.0));
            let (x, inside) = closest_on_triangle(p, tri[0], tri[1], tri[2]);
            if !inside {
                return;
            }
            let dist = dot3(sub3(p, x), n);
            if dist > margin {
                return;
            }
            sink.push(PreContact {
                dist,
                pos: add3(p, scl3(n, -dist / 2.0)),
                normal: n,
                tangent: [0.0; 3],
            });
        }
    }
}

/// Height field (`g1`) : any other collidable geom (`g2`).
pub fn hfield_geom(s: &Scene, g1: usize, g2: usize, margin: f64, out: &mut [PreContact]) -> usize {
    let hid = s.geoms[g1].hfield;
    let h = &s.hfields[hid];
    let hm = &s.xmat[g1];
    let hp = s.xpos[g1];
    let g = &s.geoms[g2];
    let c = mat_t_vec(hm, sub3(s.xpos[g2], hp));
    let gm = mat_mul(&transpose(hm), &s.xmat[g2]);
    let shape = match g.kind {
        GeomKind::Sphere => Shape::Sphere { c, r: g.size[0] },
        GeomKind::Capsule => Shape::Capsule {
            c,
            seg: scl3([gm[2], gm[5], gm[8]], g.size[1]),
            r: g.size[0],
        },
        GeomKind::Box => Shape::Box {
            c,
            m: gm,
            h: g.size,
        },
        GeomKind::Cylinder | GeomKind::Ellipsoid => Shape::Support {
            c,
            m: gm,
            kind: g.kind,
            size: g.size,
        },
        GeomKind::Plane | GeomKind::HField => return 0,
    };
    let reach = g.rbound + margin;
    let (rx, ry) = (h.size[0], h.size[1]);
    let dx = 2.0 * rx / (h.ncol - 1) as f64;
    let dy = 2.0 * ry / (h.nrow - 1) as f64;
    let col = |x: f64| ((x + rx) / dx).floor();
    let row = |y: f64| ((y + ry) / dy).floor();
    let c0 = col(c[0] - reach).max(0.0) as usize;
    let c1 = (col(c[0] + reach).min((h.ncol - 2) as f64)).max(0.0) as usize;
    let r0 = row(c[1] - reach).max(0.0) as usize;
    let r1 = (row(c[1] + reach).min((h.nrow - 2) as f64)).max(0.0) as usize;
    if c[0] + reach < -rx || c[0] - reach > rx || c[1] + reach < -ry || c[1] - reach > ry {
        return 0;
    }
    let zs = h.size[2];
    let vert = |r: usize, cc: usize| -> V3 {
        [
            -rx + cc as f64 * dx,
            -ry + r as f64 * dy,
            zs * h.data[r * h.ncol + cc] as f64,
        ]
    };
    let size_scale = match g.kind {
        GeomKind::Sphere | GeomKind::Capsule => g.size[0],
        _ => g.size[0].min(g.size[1]).min(if g.kind == GeomKind::Box {
            g.size[2]
        } else {
            f64::INFINITY
        }),
    };
    let mut sink = Sink {
        out,
        n: 0,
        merge_radius: 0.25 * size_scale,
    };
    for r in r0..=r1 {
        for cc in c0..=c1 {
            let (v00, v10, v01, v11) = (
                vert(r, cc),
                vert(r, cc + 1),
                vert(r + 1, cc),
                vert(r + 1, cc + 1),
            );
            let zmin = v00[2].min(v10[2]).min(v01[2]).min(v11[2]);
            let zmax = v00[2].max(v10[2]).max(v01[2]).max(v11[2]);
            if c[2] - reach > zmax || c[2] + reach < zmin - h.size[3] {
                continue;
            }
            // counter-clockwise seen from +z, so the normals point up
            collide_triangle(&shape, &[v00, v10, v11], margin, &mut sink);
            collide_triangle(&shape, &[v00, v11, v01], margin, &mut sink);
        }
    }
    // back to world coordinates
    let n = sink.n;
    for k in out[..n].iter_mut() {
        k.pos = add3(hp, mat_vec(hm, k.pos));
        k.normal = mat_vec(hm, k.normal);
    }
    n
}

fn transpose(m: &M3) -> M3 {
    [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::collision::testutil::geom_on;
    use mjcf::HField;

    /// A 4 × 4 m field, flat at z = 0.5 for x < 0 and z = 0 for x > 0.5 (a step).
    fn step_field() -> HField {
        let (nrow, ncol) = (9, 9);
        let mut data = vec![0.0f32; nrow * ncol];
        for r in 0..nrow {
            for c in 0..ncol {
                let x = -2.0 + c as f64 * 0.5;
                data[r * ncol + c] = if x <= 0.0 { 0.5 } else { 0.0 };
            }
        }
        HField {
            name: "step".into(),
            size: [2.0, 2.0, 1.0, 0.1],
            nrow,
            ncol,
            data,
            file: None,
        }
    }

    #[test]
    fn sphere_rests_on_the_surface_with_one_merged_contact() {
        let hf = [step_field()];
        let geoms = [
            geom_on(GeomKind::HField, [0.0; 3], 0),
            geom_on(GeomKind::Sphere, [0.1, 0.0, 0.0], usize::MAX),
        ];
        // on the high plateau, over a cell diagonal, 1 cm deep
        let xpos = [[0.0; 3], [-1.25, 0.25, 0.59]];
        let xmat = [EYE3, EYE3];
        let s = Scene {
            geoms: &geoms,
            xpos: &xpos,
            xmat: &xmat,
            hfields: &hf,
            hfield_zmax: &[0.5],
        };
        assert!(bounds_overlap(&s, 0, 1, 0.0));
        let mut out = [PreContact::default(); 50];
        let n = hfield_geom(&s, 0, 1, 0.0, &mut out);
        assert_eq!(n, 1, "{:?}", &out[..n]);
        assert!((out[0].dist + 0.01).abs() < 1e-12);
        assert!((out[0].normal[2] - 1.0).abs() < 1e-12);
        // far above: nothing
        let xpos = [[0.0; 3], [-1.25, 0.25, 0.8]];
        let s = Scene {
            geoms: &geoms,
            xpos: &xpos,
            xmat: &xmat,
            hfields: &hf,
            hfield_zmax: &[0.5],
        };
        assert!(!bounds_overlap(&s, 0, 1, 0.0));
        assert_eq!(hfield_geom(&s, 0, 1, 0.0, &mut out), 0);
    }

    #[test]
    fn capsule_on_flat_terrain_gets_end_contacts() {
        let hf = [step_field()];
        let geoms = [
            geom_on(GeomKind::HField, [0.0; 3], 0),
            geom_on(GeomKind::Capsule, [0.05, 0.3, 0.0], usize::MAX),
        ];
        let mx = quat_to_mat(quat_axis_angle(
            [0.0, 1.0, 0.0],
            std::f64::consts::FRAC_PI_2,
        ));
        // lying along x on the low ground, 5 mm deep
        let xpos = [[0.0; 3], [1.3, 0.1, 0.045]];
        let xmat = [EYE3, mx];
        let s = Scene {
            geoms: &geoms,
            xpos: &xpos,
            xmat: &xmat,
            hfields: &hf,
            hfield_zmax: &[0.5],
        };
        let mut out = [PreContact::default(); 50];
        let n = hfield_geom(&s, 0, 1, 0.0, &mut out);
        assert!(n >= 2, "{n}");
        assert!(
            out[..n]
                .iter()
                .all(|c| (c.dist + 0.005).abs() < 1e-9 && c.normal[2] > 0.999)
        );
        let xs: Vec<f64> = out[..n].iter().map(|c| c.pos[0]).collect();
        let (lo, hi) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        assert!((lo - 1.0).abs() < 1e-9 && (hi - 1.6).abs() < 1e-9, "{xs:?}");
    }

    #[test]
    fn box_against_the_step_edge() {
        let hf = [step_field()];
        let geoms = [
            geom_on(GeomKind::HField, [0.0; 3], 0),
            geom_on(GeomKind::Box, [0.1, 0.1, 0.1], usize::MAX),
        ];
        // box on the low ground, touching the down-slope of the step between x = 0 and 0.5
        let xpos = [[0.0; 3], [0.5, 0.0, 0.095]];
        let xmat = [EYE3, EYE3];
        let s = Scene {
            geoms: &geoms,
            xpos: &xpos,
            xmat: &xmat,
            hfields: &hf,
            hfield_zmax: &[0.5],
        };
        let mut out = [PreContact::default(); 50];
        let n = hfield_geom(&s, 0, 1, 0.0, &mut out);
        assert!(n >= 2);
        assert!(out[..n].iter().all(|c| c.dist < 0.0 && c.normal[2] > 0.0));
    }
}
