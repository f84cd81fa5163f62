//! Contact detection.
//!
//! At build, every geom pair that MuJoCo would ever test is listed once ([`PairTable`]): the
//! filters that do not depend on the state are applied there (same or welded body, parent and
//! child bodies, two bodies that cannot move, `contype`/`conaffinity`, `<contact><exclude>`,
//! pairs with no collider such as plane–plane), and the pair's contact parameters are mixed
//! as MuJoCo does (higher `priority` wins; otherwise `condim` = max, `friction` = max,
//! `solref`/`solimp` weighted by `solmix`; margin and gap add up). Each step then runs a
//! bounding-sphere (or plane-distance) test per pair and the pair's narrow-phase function,
//! which writes at most the pair's MuJoCo contact count into a preallocated buffer.
//!
//! Narrow phase: exact analytic colliders in [`primitive`] (plane, sphere, capsule, cylinder,
//! ellipsoid), [`boxes`] (sphere–box, capsule–box) and [`hfield`] (height fields, as
//! triangle pairs); [`convex`] covers the remaining convex pairs through parry3d, with MuJoCo 4's
//! multi-contact step for a cylinder on a box face ([`cylinder_box`]).

mod boxes;
mod convex;
mod cylinder_box;
mod hfield;
mod primitive;

use mjcf::{GeomKind, HField, Model};

use super::layout::{GeomInfo, Layout};
use super::spatial::*;

/// MuJoCo's minimum friction coefficient (`mjMINMU`).
const MINMU: f64 = 1e-5;
/// Maximum contacts between one pair involving a height field (MuJoCo's `mjMAXCONPAIR`).
pub const MAX_CON_PAIR: usize = 50;

/// One contact found by a narrow-phase function: signed distance, midpoint, normal from geom 1
/// to geom 2 and an optional first tangent direction (zero when free).
#[derive(Debug, Clone, Copy, Default)]
pub struct PreContact {
    pub dist: f64,
    pub pos: V3,
    pub normal: V3,
    pub tangent: V3,
}

/// A contact ready for the constraint stage.
#[derive(Debug, Clone, Copy)]
pub struct ContactPoint {
    pub geom: [usize; 2],
    pub pos: V3,
    /// Rows: normal (geom 1 → geom 2), first tangent, second tangent.
    pub frame: [V3; 3],
    pub dist: f64,
    pub includemargin: f64,
    pub dim: usize,
    /// Sliding, sliding, torsional, rolling, rolling.
    pub friction: [f64; 5],
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
    /// Not turned into constraint rows (inside the gap).
    pub exclude: bool,
    /// Index of the first constraint row of this contact, if any.
    pub efc_adr: usize,
    /// Normal force from the last solve (N).
    pub force: f64,
}

/// Geometry a narrow-phase function reads.
pub struct Scene<'a> {
    pub geoms: &'a [GeomInfo],
    pub xpos: &'a [V3],
    pub xmat: &'a [M3],
    pub hfields: &'a [HField],
    /// Highest elevation of each height field (m).
    pub hfield_zmax: &'a [f64],
}

/// Signature of a narrow-phase function: fills `out` and returns how many contacts it wrote.
pub type Collider = fn(&Scene, usize, usize, f64, &mut [PreContact]) -> usize;

/// A geom pair that can collide, with its mixed contact parameters.
#[derive(Debug, Clone, Copy)]
pub struct GeomPair {
    pub g1: usize,
    pub g2: usize,
    pub margin: f64,
    pub gap: f64,
    pub dim: usize,
    pub friction: [f64; 5],
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
    pub max_contacts: usize,
    pub collider: Collider,
}

/// Every pair that may collide, and the buffers of one detection pass.
#[derive(Debug, Clone)]
pub struct PairTable {
    pub pairs: Vec<GeomPair>,
    /// Upper bound on contacts in one pass.
    pub capacity: usize,
    scratch: Vec<PreContact>,
}

impl std::fmt::Debug for Scene<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Scene")
    }
}

fn kind_rank(k: GeomKind) -> u8 {
    match k {
        GeomKind::Plane => 0,
        GeomKind::HField => 1,
        GeomKind::Sphere => 2,
        GeomKind::Capsule => 3,
        GeomKind::Ellipsoid => 4,
        GeomKind::Cylinder => 5,
        GeomKind::Box => 6,
    }
}

/// The collider for kinds `(k1, k2)` with `rank(k1) <= rank(k2)`, and MuJoCo's maximum number of
/// contacts for it; `None` when MuJoCo never collides the pair.
fn collider_for(k1: GeomKind, k2: GeomKind) -> Option<(Collider, usize)> {
    use GeomKind::*;
    Some(match (k1, k2) {
        (Plane, Plane) | (Plane, HField) | (HField, HField) => return None,
        (Plane, Sphere) => (primitive::plane_sphere as Collider, 1),
        (Plane, Capsule) => (primitive::plane_capsule, 2),
        (Plane, Ellipsoid) => (primitive::plane_ellipsoid, 1),
        (Plane, Cylinder) => (primitive::plane_cylinder, 4),
        (Plane, Box) => (primitive::plane_box, 4),
        (HField, _) => (hfield::hfield_geom, MAX_CON_PAIR),
        (Sphere, Sphere) => (primitive::sphere_sphere, 1),
        (Sphere, Capsule) => (primitive::sphere_capsule, 1),
        (Sphere, Cylinder) => (primitive::sphere_cylinder, 1),
        (Sphere, Box) => (boxes::sphere_box, 1),
        (Capsule, Capsule) => (primitive::capsule_capsule, 2),
        (Capsule, Box) => (boxes::capsule_box, 4),
        (Box, Box) => (convex::box_box, 8),
        (Sphere, Ellipsoid) => (convex::convex_convex, 1),
        (Capsule, Ellipsoid) | (Capsule, Cylinder) => (convex::convex_convex, 1),
        (Cylinder, Box) => (convex::cylinder_box, cylinder_box::CYLINDER_BOX_CONTACTS),
        (Ellipsoid, _) | (Cylinder, _) => (convex::convex_convex, 1),
        _ => return None,
    })
}

/// MuJoCo's contact-parameter mixing for a geom pair.
fn mix(g1: &GeomInfo, g2: &GeomInfo) -> (usize, [f64; 5], [f64; 2], [f64; 5]) {
    let (dim, fri, solref, solimp);
    if g1.priority != g2.priority {
        let g = if g1.priority > g2.priority { g1 } else { g2 };
        dim = g.condim;
        fri = g.friction;
        solref = g.solref;
        solimp = g.solimp;
    } else {
        dim = g1.condim.max(g2.condim);
        let m = if g1.solmix >= MINVAL && g2.solmix >= MINVAL {
            g1.solmix / (g1.solmix + g2.solmix)
        } else if g1.solmix < MINVAL && g2.solmix < MINVAL {
            0.5
        } else if g1.solmix < MINVAL {
            0.0
        } else {
            1.0
        };
        let mut r = [0.0; 2];
        if g1.solref[0] > 0.0 && g2.solref[0] > 0.0 {
            for k in 0..2 {
                r[k] = m * g1.solref[k] + (1.0 - m) * g2.solref[k];
            }
        } else {
            for k in 0..2 {
                r[k] = g1.solref[k].min(g2.solref[k]);
            }
        }
        solref = r;
        let mut s = [0.0; 5];
        for k in 0..5 {
            s[k] = m * g1.solimp[k] + (1.0 - m) * g2.solimp[k];
        }
        solimp = s;
        fri = [
            g1.friction[0].max(g2.friction[0]),
            g1.friction[1].max(g2.friction[1]),
            g1.friction[2].max(g2.friction[2]),
        ];
    }
    let f5 = [fri[0], fri[0], fri[1], fri[2], fri[2]].map(|f| f.max(MINMU));
    (dim, f5, solref, solimp)
}

impl PairTable {
    /// Lists the pairs of `model` that may ever collide.
    pub fn new(lay: &Layout, model: &Model) -> PairTable {
        let mut pairs = Vec::new();
        if !lay.disable_contact {
            let ng = lay.geoms.len();
            let weld = &lay.body_weld;
            let weld_parent = |b: usize| weld[lay.body_parent[weld[b]]];
            for a in 0..ng {
                for b in a + 1..ng {
                    let (ga, gb) = (&lay.geoms[a], &lay.geoms[b]);
                    let (ba, bb) = (ga.body, gb.body);
                    let (wa, wb) = (weld[ba], weld[bb]);
                    if wa == wb {
                        continue;
                    }
                    if lay.body_dof_num[wa] == 0 && lay.body_dof_num[wb] == 0 {
                        continue;
                    }
                    if wa != 0 && wb != 0 && (wa == weld_parent(wb) || wb == weld_parent(wa)) {
                        continue;
                    }
                    if model
                        .contact_excludes
                        .iter()
                        .any(|&(x, y)| (x == ba && y == bb) || (x == bb && y == ba))
                    {
                        continue;
                    }
                    if (ga.contype & gb.conaffinity) == 0 && (gb.contype & ga.conaffinity) == 0 {
                        continue;
                    }
                    // order by kind as MuJoCo does (normal points from the lower kind)
                    let (g1, g2) = if kind_rank(ga.kind) > kind_rank(gb.kind) {
                        (b, a)
                    } else {
                        (a, b)
                    };
                    let (k1, k2) = (lay.geoms[g1].kind, lay.geoms[g2].kind);
                    let Some((collider, max_contacts)) = collider_for(k1, k2) else {
                        continue;
                    };
                    let (dim, friction, solref, solimp) = mix(&lay.geoms[g1], &lay.geoms[g2]);
                    pairs.push(GeomPair {
                        g1,
                        g2,
                        margin: lay.geoms[g1].margin + lay.geoms[g2].margin,
                        gap: lay.geoms[g1].gap + lay.geoms[g2].gap,
                        dim,
                        friction,
                        solref,
                        solimp,
                        max_contacts,
                        collider,
                    });
                }
            }
        }
        let capacity = pairs.iter().map(|p| p.max_contacts).sum();
        PairTable {
            pairs,
            capacity,
            scratch: vec![PreContact::default(); MAX_CON_PAIR],
        }
    }

    /// Runs broad and narrow phase; replaces `out` with the contacts found.
    pub fn detect(&mut self, scene: &Scene, out: &mut Vec<ContactPoint>) {
        out.clear();
        for pair in &self.pairs {
            let (g1, g2) = (pair.g1, pair.g2);
            let reach = pair.margin + pair.gap;
            if !bounds_overlap(scene, g1, g2, reach) {
                continue;
            }
            let n = (pair.collider)(scene, g1, g2, reach, &mut self.scratch[..pair.max_contacts]);
            for pc in &self.scratch[..n] {
                let mut frame = [pc.normal, pc.tangent, [0.0; 3]];
                make_frame(&mut frame);
                out.push(ContactPoint {
                    geom: [g1, g2],
                    pos: pc.pos,
                    frame,
                    dist: pc.dist,
                    includemargin: pair.margin,
                    dim: pair.dim,
                    friction: pair.friction,
                    solref: pair.solref,
                    solimp: pair.solimp,
                    exclude: pc.dist >= pair.margin,
                    efc_adr: usize::MAX,
                    force: 0.0,
                });
            }
        }
    }
}

/// Bounding-sphere test (plane: distance of the other geom's centre from the plane; height
/// field: its box).
fn bounds_overlap(s: &Scene, g1: usize, g2: usize, reach: f64) -> bool {
    let (a, b) = (&s.geoms[g1], &s.geoms[g2]);
    match a.kind {
        GeomKind::Plane => {
            let m = &s.xmat[g1];
            let n = [m[2], m[5], m[8]];
            dot3(sub3(s.xpos[g2], s.xpos[g1]), n) <= reach + b.rbound
        }
        GeomKind::HField => hfield::bounds_overlap(s, g1, g2, reach),
        _ => {
            let d = sub3(s.xpos[g1], s.xpos[g2]);
            let r = a.rbound + b.rbound + reach;
            if dot3(d, d) > r * r {
                return false;
            }
            // a box (large terrain blocks): distance from the other geom's bounding sphere
            if b.kind == GeomKind::Box {
                return sphere_box_overlap(
                    s.xpos[g1],
                    a.rbound + reach,
                    s.xpos[g2],
                    &s.xmat[g2],
                    b.size,
                );
            }
            true
        }
    }
}

/// Whether a sphere (`c`, `r`) reaches a box (`bpos`, `bmat`, half-sizes `h`).
fn sphere_box_overlap(c: V3, r: f64, bpos: V3, bmat: &M3, h: V3) -> bool {
    let l = mat_t_vec(bmat, sub3(c, bpos));
    let mut d2 = 0.0;
    for k in 0..3 {
        let e = l[k].abs() - h[k];
        if e > 0.0 {
            d2 += e * e;
        }
    }
    d2 <= r * r
}

/// Completes a contact frame from its normal and optional first tangent (MuJoCo's
/// `mju_makeFrame`).
pub fn make_frame(frame: &mut [V3; 3]) {
    normalize3(&mut frame[0]);
    let n = frame[0];
    let mut t = frame[1];
    if dot3(t, t) < 0.25 {
        t = if n[1] < 0.5 && n[1] > -0.5 {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
    }
    t = sub3(t, scl3(n, dot3(n, t)));
    normalize3(&mut t);
    frame[1] = t;
    frame[2] = cross3(n, t);
}

/// Helpers for the colliders' unit tests.
#[cfg(test)]
pub(crate) mod testutil {
    use super::*;

    /// A geom of `kind` and `size` with MuJoCo's default contact parameters.
    pub fn geom(kind: GeomKind, size: V3) -> GeomInfo {
        geom_on(kind, size, usize::MAX)
    }

    /// Like [`geom`], for a height field `hfield` (or a geom with its bounding radius set).
    pub fn geom_on(kind: GeomKind, size: V3, hfield: usize) -> GeomInfo {
        GeomInfo {
            kind,
            body: 0,
            size,
            pos: [0.0; 3],
            quat: [1.0, 0.0, 0.0, 0.0],
            rbound: super::super::layout::geom_rbound(kind, size),
            contype: 1,
            conaffinity: 1,
            condim: 3,
            priority: 0,
            margin: 0.0,
            gap: 0.0,
            solref: [0.02, 1.0],
            solimp: [0.9, 0.95, 0.001, 0.5, 2.0],
            solmix: 1.0,
            friction: [1.0, 0.005, 0.0001],
            hfield,
        }
    }

    /// A scene without height fields.
    pub fn scene<'a>(geoms: &'a [GeomInfo], xpos: &'a [V3], xmat: &'a [M3]) -> Scene<'a> {
        Scene {
            geoms,
            xpos,
            xmat,
            hfields: &[],
            hfield_zmax: &[],
        }
    }
}
