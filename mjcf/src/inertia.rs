//! Volume and principal inertia of a solid geom of uniform density, with MuJoCo's formulas
//! (a capsule is a cylinder plus two hemispheres, the hemispheres' inertia taken about the
//! capsule centre as MuJoCo's compiler does).

use crate::math::PI;
use crate::model::{GeomKind, Vec3};

/// Volume (m³) of a geom with MuJoCo's `size` convention; 0 for planes. Height fields count as
/// their bounding box, as in MuJoCo.
pub fn geom_volume(kind: GeomKind, size: &Vec3) -> f64 {
    match kind {
        GeomKind::Sphere => 4.0 * PI * size[0] * size[0] * size[0] / 3.0,
        GeomKind::Capsule => {
            let (r, h) = (size[0], 2.0 * size[1]);
            PI * (r * r * h + 4.0 * r * r * r / 3.0)
        }
        GeomKind::Cylinder => {
            let (r, h) = (size[0], 2.0 * size[1]);
            PI * r * r * h
        }
        GeomKind::Ellipsoid => 4.0 * PI * size[0] * size[1] * size[2] / 3.0,
        GeomKind::Box | GeomKind::HField => size[0] * size[1] * size[2] * 8.0,
        GeomKind::Plane => 0.0,
    }
}

/// Principal moments of inertia (kg·m²) about the geom's centre, in its frame, for `mass`.
pub fn geom_inertia(kind: GeomKind, size: &Vec3, mass: f64) -> Vec3 {
    match kind {
        GeomKind::Sphere => {
            let i = 2.0 * mass * size[0] * size[0] / 5.0;
            [i, i, i]
        }
        GeomKind::Capsule => {
            let (r, h) = (size[0], 2.0 * size[1]);
            let sphere_mass = mass * 4.0 * r / (4.0 * r + 3.0 * h);
            let cylinder_mass = mass - sphere_mass;
            let mut i = [0.0; 3];
            i[0] = cylinder_mass * (3.0 * r * r + h * h) / 12.0;
            i[1] = i[0];
            i[2] = cylinder_mass * r * r / 2.0;
            let sphere_inertia = 2.0 * sphere_mass * r * r / 5.0;
            let shift = sphere_mass * h * (3.0 * r + 2.0 * h) / 8.0;
            i[0] += sphere_inertia + shift;
            i[1] += sphere_inertia + shift;
            i[2] += sphere_inertia;
            i
        }
        GeomKind::Cylinder => {
            let (r, h) = (size[0], 2.0 * size[1]);
            let a = mass * (3.0 * r * r + h * h) / 12.0;
            [a, a, mass * r * r / 2.0]
        }
        GeomKind::Ellipsoid => {
            let (s0, s1, s2) = (size[0] * size[0], size[1] * size[1], size[2] * size[2]);
            [
                mass * (s1 + s2) / 5.0,
                mass * (s0 + s2) / 5.0,
                mass * (s0 + s1) / 5.0,
            ]
        }
        GeomKind::Box | GeomKind::HField => {
            let (s0, s1, s2) = (size[0] * size[0], size[1] * size[1], size[2] * size[2]);
            [
                mass * (s1 + s2) / 3.0,
                mass * (s0 + s2) / 3.0,
                mass * (s0 + s1) / 3.0,
            ]
        }
        GeomKind::Plane => [0.0; 3],
    }
}
