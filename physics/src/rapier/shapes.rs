//! MJCF geoms as parry collision shapes.
//!
//! Exact shapes: sphere, capsule, cylinder, box, plane (a half-space: MuJoCo planes are
//! infinite for collision) and height field. An ellipsoid has no parry primitive; it becomes
//! the convex hull of a subdivided icosphere scaled to the radii (its surface is within
//! [`ELLIPSOID_REL_ERROR`] of the true one, relative to the smallest radius, inside).

use std::f64::consts::FRAC_PI_2;

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::geometry::SharedShape;
use rapier3d::math::Vector;
use rapier3d::parry::utils::Array2;

use mjcf::{Geom, GeomKind, Model};

use super::math::{Iso, to_rv};
use crate::sim::SimError;

/// Icosphere subdivisions used for ellipsoids.
const ELLIPSOID_SUBDIVISIONS: usize = 2;
/// Worst radial gap of the ellipsoid hull (1 − cos of the largest vertex spacing / 2).
#[cfg(test)]
const ELLIPSOID_REL_ERROR: f64 = 0.014;

/// A collision shape and its pose in the geom frame.
pub(crate) struct GeomShape {
    /// The parry shape.
    pub shape: SharedShape,
    /// Pose of the shape's own frame in the geom frame.
    pub in_geom: Iso,
}

fn bad_size(model: &Model, g: usize, what: &str) -> SimError {
    let geom = &model.geoms[g];
    let name = if geom.name.is_empty() {
        format!("geom {g}")
    } else {
        format!("geom `{}`", geom.name)
    };
    SimError::InvalidModel(format!("{name}: {what} (size {:?})", geom.size))
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The collision shape of geom `g`.
pub(crate) fn geom_shape(model: &Model, g: usize) -> Result<GeomShape, SimError> {
    let geom: &Geom = &model.geoms[g];
    let s = geom.size;
    let identity = Iso::identity();
    let shape = match geom.kind {
        GeomKind::Sphere => {
            if !positive(s[0]) {
                return Err(bad_size(model, g, "sphere radius must be positive"));
            }
            GeomShape {
                shape: SharedShape::ball(s[0] as f32),
                in_geom: identity,
            }
        }
        GeomKind::Capsule => {
            if !(positive(s[0]) && s[1].is_finite() && s[1] >= 0.0) {
                return Err(bad_size(
                    model,
                    g,
                    "capsule needs a positive radius and half-length",
                ));
            }
            GeomShape {
                shape: SharedShape::capsule_z(s[1] as f32, s[0] as f32),
                in_geom: identity,
            }
        }
        GeomKind::Cylinder => {
            if !positive(s[0]) || !positive(s[1]) {
                return Err(bad_size(
                    model,
                    g,
                    "cylinder needs a positive radius and half-length",
                ));
            }
            // parry's cylinder is along y; MuJoCo's along z.
            GeomShape {
                shape: SharedShape::cylinder(s[1] as f32, s[0] as f32),
                in_geom: Iso::from_parts(
                    Default::default(),
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
                ),
            }
        }
        GeomKind::Box => {
            if !(positive(s[0]) && positive(s[1]) && positive(s[2])) {
                return Err(bad_size(model, g, "box half-sizes must be positive"));
            }
            GeomShape {
                shape: SharedShape::cuboid(s[0] as f32, s[1] as f32, s[2] as f32),
                in_geom: identity,
            }
        }
        GeomKind::Ellipsoid => {
            if !(positive(s[0]) && positive(s[1]) && positive(s[2])) {
                return Err(bad_size(model, g, "ellipsoid radii must be positive"));
            }
            let pts: Vec<Vector> = icosphere(ELLIPSOID_SUBDIVISIONS)
                .into_iter()
                .map(|p| to_rv(&Vector3::new(p.x * s[0], p.y * s[1], p.z * s[2])))
                .collect();
            let shape = SharedShape::convex_hull(&pts)
                .ok_or_else(|| bad_size(model, g, "degenerate ellipsoid"))?;
            GeomShape {
                shape,
                in_geom: identity,
            }
        }
        GeomKind::Plane => GeomShape {
            shape: SharedShape::halfspace(Vector::Z),
            in_geom: identity,
        },
        GeomKind::HField => hfield_shape(model, g)?,
    };
    Ok(shape)
}

/// MuJoCo height field (z-up, row 0 at y = −radius_y) as a parry height field (y-up, rows along
/// local z), rotated +90° about x so local y is world z (and local z is world −y, hence the row
/// flip).
fn hfield_shape(model: &Model, g: usize) -> Result<GeomShape, SimError> {
    let geom = &model.geoms[g];
    let idx = geom
        .hfield
        .ok_or_else(|| bad_size(model, g, "height-field geom names no <hfield>"))?;
    let hf = model
        .hfields
        .get(idx)
        .ok_or_else(|| bad_size(model, g, "height-field index out of range"))?;
    let [rx, ry, elev, _base] = hf.size;
    if !(positive(rx) && positive(ry) && elev.is_finite() && elev >= 0.0) {
        return Err(bad_size(
            model,
            g,
            "height field needs positive radii and elevation",
        ));
    }
    if hf.nrow < 2 || hf.ncol < 2 || hf.data.len() != hf.nrow * hf.ncol {
        return Err(SimError::InvalidModel(format!(
            "height field `{}`: {}×{} samples but {} values (at least 2×2 needed)",
            hf.name,
            hf.nrow,
            hf.ncol,
            hf.data.len()
        )));
    }
    if hf.data.iter().any(|v| !v.is_finite()) {
        return Err(SimError::InvalidModel(format!(
            "height field `{}` has non-finite samples",
            hf.name
        )));
    }
    let (nrow, ncol) = (hf.nrow, hf.ncol);
    let heights = Array2::from_fn(nrow, ncol, |i, j| hf.data[(nrow - 1 - i) * ncol + j]);
    let scale = Vector::new((2.0 * rx) as f32, elev as f32, (2.0 * ry) as f32);
    Ok(GeomShape {
        shape: SharedShape::heightfield(heights, scale),
        in_geom: Iso::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        ),
    })
}

/// Unit icosphere vertices after `n` subdivisions.
fn icosphere(n: usize) -> Vec<Vector3<f64>> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut verts: Vec<Vector3<f64>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|v| Vector3::new(v[0], v[1], v[2]).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut cache = std::collections::BTreeMap::new();
        let mut mid = |a: usize, b: usize, verts: &mut Vec<Vector3<f64>>| -> usize {
            let key = (a.min(b), a.max(b));
            *cache.entry(key).or_insert_with(|| {
                verts.push(((verts[a] + verts[b]) * 0.5).normalize());
                verts.len() - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for f in &faces {
            let ab = mid(f[0], f[1], &mut verts);
            let bc = mid(f[1], f[2], &mut verts);
            let ca = mid(f[2], f[0], &mut verts);
            next.push([f[0], ab, ca]);
            next.push([f[1], bc, ab]);
            next.push([f[2], ca, bc]);
            next.push([ab, bc, ca]);
        }
        faces = next;
    }
    verts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_vertices_are_on_the_unit_sphere() {
        let v = icosphere(ELLIPSOID_SUBDIVISIONS);
        assert_eq!(v.len(), 162);
        assert!(v.iter().all(|p| (p.norm() - 1.0).abs() < 1e-12));
        // Largest angle between a vertex and its nearest neighbour bounds the hull's error.
        let mut worst: f64 = 0.0;
        for (i, p) in v.iter().enumerate() {
            let nearest = v
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| p.dot(q).clamp(-1.0, 1.0).acos())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(nearest);
        }
        // A face's centre is at most ~ worst/√3 from its vertices: radial gap 1 − cos(that).
        let gap = 1.0 - (worst / 3f64.sqrt()).cos();
        assert!(gap < ELLIPSOID_REL_ERROR, "gap {gap}");
    }
}
