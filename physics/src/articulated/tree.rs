//! O(n) joint-space linear algebra on the kinematic tree, without forming the mass matrix.
//!
//! All spatial quantities are in the com-based world frame of [`super::kinematics`], so no
//! frame transforms are needed between bodies. With the body spatial inertias `I_b` (plus
//! optional extra body terms `K_b`) and a DoF diagonal `a` (armature, and the `D` of joint
//! rows), the matrix `H = Σ_b J_bᵀ (I_b + K_b) J_b + diag(a)` is never built:
//!
//! * [`Tree::factor`] runs the articulated-body inertia recursion over the DoF tree
//!   (`I^A_parent += I^A_j − U_j U_jᵀ / D_j`, `U_j = I^A_j s_j`, `D_j = s_jᵀ U_j + a_j`), and
//!   [`Tree::solve`] the two passes of the articulated-body algorithm with zero velocity, which
//!   solve `H x = r` exactly (Featherstone's ABA);
//! * [`Tree::mul_m`] is `M x` by a Newton–Euler pass, [`Tree::motion`] the body motions
//!   `V_b = J_b x` and [`Tree::project`] the joint-space image `Σ_b J_bᵀ F_b` of body forces.
//!
//! Every operation costs O(bodies + DoFs) whatever the depth of the tree, so the solver built
//! on them scales linearly with the body count (the dense path scales as nv³).

use super::data::Data;
use super::layout::{Layout, NONE};
use super::spatial::{Inert, V6, dot6};

/// A dense 6×6 matrix, row-major.
pub type M6 = [f64; 36];

/// The 6×6 matrix of a spatial inertia `[I, [mc]×; [mc]×ᵀ, m·1]`.
pub fn inert_to_m6(i: &Inert) -> M6 {
    let (cx, cy, cz) = (i[6], i[7], i[8]);
    [
        i[0], i[3], i[4], 0.0, -cz, cy, //
        i[3], i[1], i[5], cz, 0.0, -cx, //
        i[4], i[5], i[2], -cy, cx, 0.0, //
        0.0, cz, -cy, i[9], 0.0, 0.0, //
        -cz, 0.0, cx, 0.0, i[9], 0.0, //
        cy, -cx, 0.0, 0.0, 0.0, i[9],
    ]
}

#[inline(always)]
fn m6_mul(m: &M6, v: &V6) -> V6 {
    let mut r = [0.0; 6];
    for k in 0..6 {
        let row = &m[6 * k..6 * k + 6];
        r[k] = row[0] * v[0]
            + row[1] * v[1]
            + row[2] * v[2]
            + row[3] * v[3]
            + row[4] * v[4]
            + row[5] * v[5];
    }
    r
}

/// `m += s · u vᵀ`.
#[inline(always)]
pub fn m6_add_outer(m: &mut M6, u: &V6, v: &V6, s: f64) {
    for k in 0..6 {
        let a = s * u[k];
        let row = &mut m[6 * k..6 * k + 6];
        for l in 0..6 {
            row[l] += a * v[l];
        }
    }
}

/// Buffers of the tree operations (allocated once).
#[derive(Debug, Clone)]
pub struct Tree {
    /// Per body: its inertia plus those of the bodies welded to it (only for bodies with
    /// DoFs), as 6×6.
    pub body_inertia: Vec<M6>,
    ia: Vec<M6>,
    u: Vec<V6>,
    dinv: Vec<f64>,
    pa: Vec<V6>,
    acc: Vec<V6>,
    uu: Vec<f64>,
    /// Body motions or forces (scratch, per body).
    pub body6: Vec<V6>,
    ok: bool,
}

impl Tree {
    pub fn new(lay: &Layout) -> Tree {
        Tree {
            body_inertia: vec![[0.0; 36]; lay.nbody],
            ia: vec![[0.0; 36]; lay.nv],
            u: vec![[0.0; 6]; lay.nv],
            dinv: vec![0.0; lay.nv],
            pa: vec![[0.0; 6]; lay.nv],
            acc: vec![[0.0; 6]; lay.nv],
            uu: vec![0.0; lay.nv],
            body6: vec![[0.0; 6]; lay.nbody],
            ok: false,
        }
    }

    /// Composite inertias of the weld groups from `d.cinert` (needs `com_pos`).
    pub fn set_inertia(&mut self, lay: &Layout, d: &Data) {
        for m in self.body_inertia.iter_mut() {
            *m = [0.0; 36];
        }
        for b in 1..lay.nbody {
            let w = lay.body_weld[b];
            if w == 0 {
                continue;
            }
            let m = inert_to_m6(&d.cinert[b]);
            for (x, y) in self.body_inertia[w].iter_mut().zip(m.iter()) {
                *x += y;
            }
        }
    }

    /// Articulated-body factorisation of `H = Σ J_bᵀ (I_b + K_b) J_b + diag(a)`; `extra`
    /// holds the `K_b` per body (or none). False when a pivot is not positive and finite.
    pub fn factor(&mut self, lay: &Layout, d: &Data, extra: Option<&[M6]>, a: &[f64]) -> bool {
        let nv = lay.nv;
        for m in self.ia.iter_mut() {
            *m = [0.0; 36];
        }
        for b in 1..lay.nbody {
            let n = lay.body_dof_num[b];
            if n == 0 {
                continue;
            }
            let last = lay.body_dof_start[b] + n - 1;
            let ia = &mut self.ia[last];
            *ia = self.body_inertia[b];
            if let Some(k) = extra {
                for (x, y) in ia.iter_mut().zip(k[b].iter()) {
                    *x += y;
                }
            }
        }
        self.ok = false;
        for j in (0..nv).rev() {
            let s = &d.cdof[j];
            let u = m6_mul(&self.ia[j], s);
            let dj = dot6(s, &u) + a[j];
            if !(dj > 0.0 && dj.is_finite()) {
                return false;
            }
            let dinv = 1.0 / dj;
            self.u[j] = u;
            self.dinv[j] = dinv;
            let p = lay.dof_parent[j];
            if p != NONE {
                let (lo, hi) = self.ia.split_at_mut(j);
                let parent = &mut lo[p];
                for (x, y) in parent.iter_mut().zip(hi[0].iter()) {
                    *x += y;
                }
                m6_add_outer(parent, &u, &u, -dinv);
            }
        }
        self.ok = true;
        true
    }

    /// Solves `H x = r` with the last factorisation.
    pub fn solve(&mut self, lay: &Layout, d: &Data, r: &[f64], x: &mut [f64]) {
        debug_assert!(self.ok);
        let nv = lay.nv;
        for v in self.pa.iter_mut() {
            *v = [0.0; 6];
        }
        for j in (0..nv).rev() {
            let uj = r[j] - dot6(&d.cdof[j], &self.pa[j]);
            self.uu[j] = uj;
            let p = lay.dof_parent[j];
            if p != NONE {
                let c = uj * self.dinv[j];
                let (lo, hi) = self.pa.split_at_mut(j);
                let (child, u) = (&hi[0], &self.u[j]);
                for k in 0..6 {
                    lo[p][k] += child[k] + u[k] * c;
                }
            }
        }
        for j in 0..nv {
            let p = lay.dof_parent[j];
            let ap = if p != NONE { self.acc[p] } else { [0.0; 6] };
            let xj = (self.uu[j] - dot6(&self.u[j], &ap)) * self.dinv[j];
            x[j] = xj;
            let s = &d.cdof[j];
            let mut a = ap;
            for k in 0..6 {
                a[k] += s[k] * xj;
            }
            self.acc[j] = a;
        }
    }

    /// Body motions `V_b = J_b x` into `self.body6` (world body and welded bodies included).
    pub fn motion(&mut self, lay: &Layout, d: &Data, x: &[f64]) {
        self.body6[0] = [0.0; 6];
        for b in 1..lay.nbody {
            let mut v = self.body6[lay.body_parent[b]];
            let ds = lay.body_dof_start[b];
            for j in ds..ds + lay.body_dof_num[b] {
                let s = &d.cdof[j];
                let xj = x[j];
                for k in 0..6 {
                    v[k] += s[k] * xj;
                }
            }
            self.body6[b] = v;
        }
    }

    /// `out = Σ_b J_bᵀ F_b` for body forces `F_b` in `self.body6` (consumed: subtree sums are
    /// accumulated in place).
    pub fn project(&mut self, lay: &Layout, d: &Data, out: &mut [f64]) {
        for b in (1..lay.nbody).rev() {
            let p = lay.body_parent[b];
            if p > 0 {
                let f = self.body6[b];
                for k in 0..6 {
                    self.body6[p][k] += f[k];
                }
            }
        }
        for j in 0..lay.nv {
            out[j] = dot6(&d.cdof[j], &self.body6[lay.dof_body[j]]);
        }
    }

    /// `out = M x` (armature included).
    pub fn mul_m(&mut self, lay: &Layout, d: &Data, x: &[f64], out: &mut [f64]) {
        self.motion(lay, d, x);
        for b in 1..lay.nbody {
            let v = self.body6[b];
            self.body6[b] = super::spatial::inert_mul(&d.cinert[b], &v);
        }
        self.body6[0] = [0.0; 6];
        self.project(lay, d, out);
        for j in 0..lay.nv {
            out[j] += lay.dof_armature[j] * x[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::articulated::kinematics;
    use crate::articulated::mass_matrix;

    fn model(name: &str) -> mjcf::Model {
        let path = format!(
            "{}/../tests/data/reference/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        mjcf::parse_str(json["xml"].as_str().unwrap(), ".", name).unwrap()
    }

    /// ABA solves and M·x agree with the CRB mass matrix and its LDLᵀ factor.
    #[test]
    fn articulated_recursions_match_the_mass_matrix() {
        for name in [
            "e_swimmer_wave",
            "c_hopper_zero",
            "f_ant_zero",
            "a_chain3_swing",
        ] {
            let m = model(name);
            let lay = Layout::new(&m).unwrap();
            let mut d = Data::new(&lay);
            let nv = lay.nv;
            // a generic configuration
            for (k, q) in d.qpos.iter_mut().enumerate() {
                *q += 0.3 * ((k as f64) * 1.7).sin();
            }
            kinematics::kinematics(&lay, &mut d);
            kinematics::com_pos(&lay, &mut d);
            mass_matrix::crb(&lay, &mut d);
            d.qld.copy_from_slice(&d.qm);
            assert!(mass_matrix::factor(&lay, &mut d.qld, &mut d.qld_diag_inv));
            let mut t = Tree::new(&lay);
            t.set_inertia(&lay, &d);
            assert!(t.factor(&lay, &d, None, &lay.dof_armature));
            let r: Vec<f64> = (0..nv).map(|k| ((k as f64) * 0.9 + 0.4).cos()).collect();
            let mut x_tree = vec![0.0; nv];
            t.solve(&lay, &d, &r, &mut x_tree);
            let mut x_ldl = r.clone();
            mass_matrix::solve(&lay, &d.qld, &d.qld_diag_inv, &mut x_ldl);
            let mut m_x = vec![0.0; nv];
            t.mul_m(&lay, &d, &x_ldl, &mut m_x);
            let mut m_ref = vec![0.0; nv];
            mass_matrix::mul_m(&lay, &d.qm, &x_ldl, &mut m_ref);
            for k in 0..nv {
                assert!(
                    (x_tree[k] - x_ldl[k]).abs() < 1e-9 * (1.0 + x_ldl[k].abs()),
                    "{name} solve dof {k}: {} vs {}",
                    x_tree[k],
                    x_ldl[k]
                );
                assert!(
                    (m_x[k] - m_ref[k]).abs() < 1e-9 * (1.0 + m_ref[k].abs()),
                    "{name} M·x dof {k}: {} vs {}",
                    m_x[k],
                    m_ref[k]
                );
            }
        }
    }
}
