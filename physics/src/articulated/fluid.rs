//! MuJoCo's inertia-box fluid model (`option density`/`viscosity`/`wind`, no geom
//! `fluidshape`): every body is replaced by the box with its mass and principal inertia, and
//! receives quadratic drag (density) and linear viscous resistance (viscosity) on its linear
//! and angular velocity at the centre of mass, in its inertia frame.
//!
//! Box full sizes `b = sqrt(6/M · (Iyy + Izz − Ixx, Izz + Ixx − Iyy, Ixx + Iyy − Izz))`,
//! `d = (bx + by + bz)/3`; in the inertia frame, with `v`, `ω` relative to the wind:
//! `f = −3πdμ v − ½ρ (by bz, bx bz, bx by) |v| v`,
//! `τ = −πd³μ ω − ρ/64 · bᵢ (bⱼ⁴ + bₖ⁴) |ωᵢ| ωᵢ`.

use super::data::Data;
use super::forces::apply_ft;
use super::layout::Layout;
use super::spatial::*;

/// Adds the fluid forces of every body to `qfrc`.
pub fn inertia_box(lay: &Layout, d: &Data, qfrc: &mut [f64]) {
    let (rho, mu) = (lay.density, lay.viscosity);
    for b in 1..lay.nbody {
        let mass = lay.body_mass[b];
        if mass < MINVAL {
            continue;
        }
        let inr = lay.body_inertia[b];
        let bx = ((inr[1] + inr[2] - inr[0]).max(MINVAL) / mass * 6.0).sqrt();
        let by = ((inr[0] + inr[2] - inr[1]).max(MINVAL) / mass * 6.0).sqrt();
        let bz = ((inr[0] + inr[1] - inr[2]).max(MINVAL) / mass * 6.0).sqrt();
        // body velocity at the COM, in the inertia frame
        let cv = &d.cvel[b];
        let w = [cv[0], cv[1], cv[2]];
        let com = d.subtree_com[lay.body_root[b]];
        let v = add3([cv[3], cv[4], cv[5]], cross3(w, sub3(d.xipos[b], com)));
        let rot = &d.ximat[b];
        let lw = mat_t_vec(rot, w);
        let lv = sub3(mat_t_vec(rot, v), mat_t_vec(rot, lay.wind));
        let mut lt = [0.0; 3];
        let mut lf = [0.0; 3];
        if mu > 0.0 {
            let diam = (bx + by + bz) / 3.0;
            let ka = -std::f64::consts::PI * diam * diam * diam * mu;
            let kl = -3.0 * std::f64::consts::PI * diam * mu;
            lt = scl3(lw, ka);
            lf = scl3(lv, kl);
        }
        if rho > 0.0 {
            lf[0] -= 0.5 * rho * by * bz * lv[0].abs() * lv[0];
            lf[1] -= 0.5 * rho * bx * bz * lv[1].abs() * lv[1];
            lf[2] -= 0.5 * rho * bx * by * lv[2].abs() * lv[2];
            let (bx4, by4, bz4) = (bx.powi(4), by.powi(4), bz.powi(4));
            lt[0] -= rho * bx * (by4 + bz4) * lw[0].abs() * lw[0] / 64.0;
            lt[1] -= rho * by * (bx4 + bz4) * lw[1].abs() * lw[1] / 64.0;
            lt[2] -= rho * bz * (bx4 + by4) * lw[2].abs() * lw[2] / 64.0;
        }
        let force = mat_vec(rot, lf);
        let torque = mat_vec(rot, lt);
        apply_ft(lay, d, force, torque, d.xipos[b], b, qfrc);
    }
}
