//! Constraint rows in MuJoCo's soft-constraint formulation: DoF dry friction (`frictionloss`),
//! joint limits and contacts (frictionless, or the pyramidal cone with `2·(condim − 1)` edge
//! rows).
//!
//! Each row `i` has a sparse Jacobian `Jᵢ` (only the DoFs that move its bodies relative to
//! each other), a violation `posᵢ` (distance) and margin, and the soft-constraint parameters:
//! impedance `dᵢ = imp(posᵢ − marginᵢ; solimp)`, regulariser
//! `Rᵢ = (1 − dᵢ)/dᵢ · Âᵢ` with `Âᵢ` MuJoCo's diagonal approximation of `J M⁻¹ Jᵀ` (from the body
//! and DoF inverse weights at `qpos0`), stiffness `K = 1/(dmax² τ² ζ²)` and damping
//! `B = 2/(dmax τ)` from `solref = (τ, ζ)` (or `K = −solref₀/dmax²`, `B = −solref₁/dmax` when
//! negative), with `τ ≥ 2·timestep`. The reference acceleration is
//! `arefᵢ = −B·(Jᵢ q̇) − K·dᵢ·(posᵢ − marginᵢ)`. Pyramid edges of one contact share one `R`
//! chosen so the cone matches MuJoCo's elliptic model: `R = 2 μ²/impratio · R_normal`.

use mjcf::JointKind;

use super::collision::ContactPoint;
use super::data::Data;
use super::layout::{Layout, NONE};
use super::spatial::*;

/// What a row constrains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// Dry friction of one DoF (box-constrained force).
    FrictionDof,
    /// One side of a joint limit (force ≥ 0).
    Limit,
    /// A frictionless contact (force ≥ 0).
    Frictionless,
    /// One edge of a pyramidal friction cone (force ≥ 0).
    Pyramidal,
}

/// All constraint rows of one evaluation.
#[derive(Debug, Clone, Default)]
pub struct Rows {
    pub n: usize,
    /// Number of leading friction rows.
    pub nf: usize,
    pub kind: Vec<RowKind>,
    /// DoF (friction), joint (limit) or contact index.
    pub id: Vec<usize>,
    pub jadr: Vec<usize>,
    pub jnnz: Vec<usize>,
    /// First DoF of a row whose DoFs are contiguous (a chain), [`NONE`] otherwise.
    pub jbase: Vec<usize>,
    /// Body-level Jacobian of contact rows: up to two (weld body, spatial direction) sides,
    /// `Jᵢ q̇ = Σ cᵢ · V_body` ([`NONE`] for an unused side).
    pub side_body: Vec<[usize; 2]>,
    pub side_c: Vec<[V6; 2]>,
    /// Whether contact rows also carry explicit sparse Jacobians (the dense path); joint
    /// rows always do.
    pub explicit: bool,
    /// Whether some row couples two moving bodies or several DoFs of a ball joint (then the
    /// explicit, dense path is used).
    pub coupled: bool,
    pub jind: Vec<usize>,
    pub jval: Vec<f64>,
    pub pos: Vec<f64>,
    pub margin: Vec<f64>,
    pub floss: Vec<f64>,
    pub diag: Vec<f64>,
    pub r: Vec<f64>,
    pub d: Vec<f64>,
    pub k: Vec<f64>,
    pub b: Vec<f64>,
    pub imp: Vec<f64>,
    pub vel: Vec<f64>,
    pub aref: Vec<f64>,
    pub force: Vec<f64>,
}

impl Rows {
    /// Preallocates for `rows` rows of at most `nv` non-zeros each.
    pub fn with_capacity(rows: usize, nv: usize) -> Rows {
        let v = || Vec::with_capacity(rows);
        Rows {
            n: 0,
            nf: 0,
            kind: Vec::with_capacity(rows),
            id: Vec::with_capacity(rows),
            jadr: Vec::with_capacity(rows),
            jnnz: Vec::with_capacity(rows),
            jbase: Vec::with_capacity(rows),
            side_body: Vec::with_capacity(rows),
            side_c: Vec::with_capacity(rows),
            explicit: true,
            coupled: false,
            jind: Vec::with_capacity(rows * nv.max(1)),
            jval: Vec::with_capacity(rows * nv.max(1)),
            pos: v(),
            margin: v(),
            floss: v(),
            diag: v(),
            r: v(),
            d: v(),
            k: v(),
            b: v(),
            imp: v(),
            vel: v(),
            aref: v(),
            force: v(),
        }
    }

    fn clear(&mut self) {
        self.n = 0;
        self.nf = 0;
        self.kind.clear();
        self.id.clear();
        self.jadr.clear();
        self.jnnz.clear();
        self.jbase.clear();
        self.side_body.clear();
        self.side_c.clear();
        self.jind.clear();
        self.jval.clear();
        self.pos.clear();
        self.margin.clear();
        self.floss.clear();
        self.diag.clear();
    }

    /// Appends a row; its Jacobian entries are pushed by the caller afterwards.
    fn begin_row(
        &mut self,
        kind: RowKind,
        id: usize,
        pos: f64,
        margin: f64,
        floss: f64,
        diag: f64,
    ) {
        self.kind.push(kind);
        self.id.push(id);
        self.side_body.push([NONE; 2]);
        self.side_c.push([[0.0; 6]; 2]);
        self.jadr.push(self.jind.len());
        self.jnnz.push(0);
        self.pos.push(pos);
        self.margin.push(margin);
        self.floss.push(floss);
        self.diag.push(diag);
        self.n += 1;
    }

    fn push_entry(&mut self, dof: usize, v: f64) {
        self.jind.push(dof);
        self.jval.push(v);
        let last = self.n - 1;
        self.jnnz[last] += 1;
    }

    /// `res = J · v`.
    pub fn mul_j(&self, v: &[f64], res: &mut [f64]) {
        for i in 0..self.n {
            let a = self.jadr[i];
            let nz = self.jnnz[i];
            let val = &self.jval[a..a + nz];
            let base = self.jbase[i];
            res[i] = if base != NONE {
                dot(val, &v[base..base + nz])
            } else {
                val.iter()
                    .zip(&self.jind[a..a + nz])
                    .map(|(x, &j)| x * v[j])
                    .sum()
            };
        }
    }

    /// `res = Jᵀ · f`.
    pub fn mul_jt(&self, f: &[f64], res: &mut [f64]) {
        res.fill(0.0);
        for i in 0..self.n {
            let fi = f[i];
            if fi == 0.0 {
                continue;
            }
            let a = self.jadr[i];
            let nz = self.jnnz[i];
            let val = &self.jval[a..a + nz];
            let base = self.jbase[i];
            if base != NONE {
                for (r, x) in res[base..base + nz].iter_mut().zip(val) {
                    *r += x * fi;
                }
            } else {
                for (x, &j) in val.iter().zip(&self.jind[a..a + nz]) {
                    res[j] += x * fi;
                }
            }
        }
    }

    /// `res = J · x` given the body motions `body_v = J_b x` (tree path: contact rows through
    /// their sides, joint rows through their explicit entries).
    pub fn mul_j_tree(&self, body_v: &[V6], x: &[f64], res: &mut [f64]) {
        for i in 0..self.n {
            let mut s = 0.0;
            let sb = &self.side_body[i];
            for k in 0..2 {
                if sb[k] != NONE {
                    s += dot6(&self.side_c[i][k], &body_v[sb[k]]);
                }
            }
            let a = self.jadr[i];
            for k in a..a + self.jnnz[i] {
                s += self.jval[k] * x[self.jind[k]];
            }
            res[i] = s;
        }
    }

    /// Tree path of `Jᵀ f`: adds the row forces of contact rows to the body forces
    /// `body_f` and those of joint rows to `qfrc`.
    pub fn scatter_jt_tree(&self, f: &[f64], body_f: &mut [V6], qfrc: &mut [f64]) {
        for i in 0..self.n {
            let fi = f[i];
            if fi == 0.0 {
                continue;
            }
            let sb = &self.side_body[i];
            for k in 0..2 {
                if sb[k] != NONE {
                    add_to_scl6(&mut body_f[sb[k]], &self.side_c[i][k], fi);
                }
            }
            let a = self.jadr[i];
            for k in a..a + self.jnnz[i] {
                qfrc[self.jind[k]] += self.jval[k] * fi;
            }
        }
    }

    /// Marks the rows whose DoFs are contiguous.
    fn set_bases(&mut self) {
        for i in 0..self.n {
            let a = self.jadr[i];
            let nz = self.jnnz[i];
            let base = if nz > 0 && self.jind[a + nz - 1] - self.jind[a] == nz - 1 {
                self.jind[a]
            } else {
                NONE
            };
            self.jbase.push(base);
        }
    }
}

/// Dot product with four accumulators (lets the compiler vectorise the reduction).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Constant per-model inverse weights at `qpos0` (MuJoCo's `body_invweight0`, `dof_invweight0`).
#[derive(Debug, Clone)]
pub struct InvWeights {
    /// Per body: (translation, rotation).
    pub body: Vec<[f64; 2]>,
    pub dof: Vec<f64>,
}

/// Scratch for the contact Jacobians.
#[derive(Debug, Clone)]
pub struct JacScratch {
    chain1: Vec<usize>,
    chain2: Vec<usize>,
    chain: Vec<(usize, f64)>,
    rows: Vec<[f64; 6]>,
}

impl JacScratch {
    pub fn new(nv: usize) -> JacScratch {
        JacScratch {
            chain1: Vec::with_capacity(nv),
            chain2: Vec::with_capacity(nv),
            chain: Vec::with_capacity(nv),
            rows: Vec::with_capacity(nv),
        }
    }
}

/// DoFs moving `body`, in decreasing order.
fn ancestors(lay: &Layout, body: usize, out: &mut Vec<usize>) {
    out.clear();
    let mut j = lay.body_last_dof[body];
    while j != NONE {
        out.push(j);
        j = lay.dof_parent[j];
    }
}

/// Symmetric difference of the DoFs of two bodies (common ancestors cancel exactly), ascending,
/// with sign −1 for body 1 and +1 for body 2.
fn contact_chain(lay: &Layout, b1: usize, b2: usize, s: &mut JacScratch) {
    ancestors(lay, b1, &mut s.chain1);
    ancestors(lay, b2, &mut s.chain2);
    s.chain.clear();
    let (c1, c2) = (&s.chain1, &s.chain2);
    let (mut i, mut j) = (0, 0);
    while i < c1.len() || j < c2.len() {
        let a = c1.get(i).copied();
        let b = c2.get(j).copied();
        match (a, b) {
            (Some(x), Some(y)) if x == y => {
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x > y => {
                s.chain.push((x, -1.0));
                i += 1;
            }
            (Some(_), Some(y)) => {
                s.chain.push((y, 1.0));
                j += 1;
            }
            (Some(x), None) => {
                s.chain.push((x, -1.0));
                i += 1;
            }
            (None, Some(y)) => {
                s.chain.push((y, 1.0));
                j += 1;
            }
            (None, None) => break,
        }
    }
    s.chain.reverse();
}

/// Standard solref/solimp post-processing (MuJoCo's `getsolparam`).
fn sol_params(lay: &Layout, solref: [f64; 2], solimp: [f64; 5]) -> ([f64; 2], [f64; 5]) {
    let mut r = solref;
    if (r[0] > 0.0) ^ (r[1] > 0.0) {
        r = mjcf::DEFAULT_SOLREF;
    }
    if r[0] > 0.0 {
        r[0] = r[0].max(2.0 * lay.timestep);
    }
    let mut s = solimp;
    s[0] = s[0].clamp(1e-4, 0.9999);
    s[1] = s[1].clamp(1e-4, 0.9999);
    s[2] = s[2].max(0.0);
    s[3] = s[3].clamp(1e-4, 0.9999);
    s[4] = s[4].max(1.0);
    (r, s)
}

/// MuJoCo's impedance function.
fn impedance(solimp: &[f64; 5], pos: f64, margin: f64) -> f64 {
    if solimp[0] == solimp[1] || solimp[2] <= MINVAL {
        return 0.5 * (solimp[0] + solimp[1]);
    }
    let x = ((pos - margin) / solimp[2]).abs();
    if x >= 1.0 {
        return solimp[1];
    }
    if x <= 0.0 {
        return solimp[0];
    }
    let p = solimp[4];
    let pw = |a: f64, b: f64| {
        if b == 1.0 {
            a
        } else if b == 2.0 {
            a * a
        } else {
            a.powf(b)
        }
    };
    let y = if p == 1.0 {
        x
    } else if x <= solimp[3] {
        let a = 1.0 / pw(solimp[3], p - 1.0);
        a * pw(x, p)
    } else {
        let b = 1.0 / pw(1.0 - solimp[3], p - 1.0);
        1.0 - b * pw(1.0 - x, p)
    };
    solimp[0] + y * (solimp[1] - solimp[0])
}

/// K and B of a row.
fn stiff_damp(solref: [f64; 2], dmax: f64) -> (f64, f64) {
    let k = if solref[0] > 0.0 {
        1.0 / (dmax * dmax * solref[0] * solref[0] * solref[1] * solref[1]).max(MINVAL)
    } else {
        -solref[0] / (dmax * dmax).max(MINVAL)
    };
    let b = if solref[1] > 0.0 {
        2.0 / (dmax * solref[0]).max(MINVAL)
    } else {
        -solref[1] / dmax.max(MINVAL)
    };
    (k, b)
}

/// Sets `imp`, `r`, `k`, `b` for rows `start..end` that share `solref`/`solimp` and the
/// violation of row `start`.
fn set_impedance(
    lay: &Layout,
    rows: &mut Rows,
    start: usize,
    end: usize,
    solref: [f64; 2],
    solimp: [f64; 5],
    friction_row: bool,
) {
    let (solref, solimp) = sol_params(lay, solref, solimp);
    let imp = impedance(&solimp, rows.pos[start], rows.margin[start]);
    let (mut k, b) = stiff_damp(solref, solimp[1]);
    if friction_row {
        k = 0.0;
    }
    for i in start..end {
        rows.imp.push(imp);
        rows.r.push(((1.0 - imp) * rows.diag[i] / imp).max(MINVAL));
        rows.k.push(k);
        rows.b.push(b);
    }
}

/// Builds every row for the current kinematics (`contacts` from the collision stage); writes
/// each contact's first row index.
pub fn make_rows(
    lay: &Layout,
    d: &Data,
    invw: &InvWeights,
    contacts: &mut [ContactPoint],
    rows: &mut Rows,
    scratch: &mut JacScratch,
    tree_allowed: bool,
) {
    rows.clear();
    // rows that couple two moving bodies (self-collision, robot–robot) or ball DoFs
    rows.coupled = contacts.iter().any(|c| {
        !c.exclude
            && lay.body_weld[lay.geoms[c.geom[0]].body] != 0
            && lay.body_weld[lay.geoms[c.geom[1]].body] != 0
    });
    rows.imp.clear();
    rows.r.clear();
    rows.k.clear();
    rows.b.clear();
    // dry friction
    if lay.any_frictionloss {
        for dof in 0..lay.nv {
            let fl = lay.dof_frictionloss[dof];
            if fl > 0.0 {
                let start = rows.n;
                rows.begin_row(RowKind::FrictionDof, dof, 0.0, 0.0, fl, invw.dof[dof]);
                rows.push_entry(dof, 1.0);
                set_impedance(
                    lay,
                    rows,
                    start,
                    start + 1,
                    mjcf::DEFAULT_SOLREF,
                    mjcf::DEFAULT_SOLIMP,
                    true,
                );
            }
        }
    }
    rows.nf = rows.n;
    // joint limits
    if lay.any_limit {
        for (j, jt) in lay.jnt.iter().enumerate() {
            if !jt.limited {
                continue;
            }
            match jt.kind {
                JointKind::Hinge | JointKind::Slide => {
                    let value = d.qpos[jt.qadr];
                    for side in [-1.0f64, 1.0] {
                        let lim = if side < 0.0 { jt.range[0] } else { jt.range[1] };
                        let dist = side * (lim - value);
                        if dist < jt.margin {
                            let start = rows.n;
                            rows.begin_row(
                                RowKind::Limit,
                                j,
                                dist,
                                jt.margin,
                                0.0,
                                invw.dof[jt.dadr],
                            );
                            rows.push_entry(jt.dadr, -side);
                            set_impedance(lay, rows, start, start + 1, jt.solref, jt.solimp, false);
                        }
                    }
                }
                JointKind::Ball => {
                    let qa = jt.qadr;
                    let mut q = [d.qpos[qa], d.qpos[qa + 1], d.qpos[qa + 2], d.qpos[qa + 3]];
                    quat_normalize(&mut q);
                    let mut axis = quat_to_rotvec(q);
                    let angle = normalize3(&mut axis);
                    let dist = jt.range[0].max(jt.range[1]) - angle;
                    if dist < jt.margin {
                        rows.coupled = true;
                        let start = rows.n;
                        rows.begin_row(RowKind::Limit, j, dist, jt.margin, 0.0, invw.dof[jt.dadr]);
                        for k in 0..3 {
                            rows.push_entry(jt.dadr + k, -axis[k]);
                        }
                        set_impedance(lay, rows, start, start + 1, jt.solref, jt.solimp, false);
                    }
                }
                JointKind::Free => {}
            }
        }
    }
    // contacts: body-level Jacobians (and explicit ones on the dense path)
    rows.explicit = !tree_allowed || rows.coupled;
    let explicit = rows.explicit;
    for (ci, con) in contacts.iter_mut().enumerate() {
        con.efc_adr = usize::MAX;
        if con.exclude {
            continue;
        }
        let bodies = [lay.geoms[con.geom[0]].body, lay.geoms[con.geom[1]].body];
        let welds = [lay.body_weld[bodies[0]], lay.body_weld[bodies[1]]];
        if welds[0] == 0 && welds[1] == 0 {
            continue;
        }
        let dim = con.dim;
        // per side: spatial directions of [n, t1, t2] (translation) and [n, t1, t2] (rotation)
        let mut cs = [[[0.0; 6]; 6]; 2];
        for k in 0..2 {
            if welds[k] == 0 {
                continue;
            }
            let sgn = if k == 0 { -1.0 } else { 1.0 };
            let r = sub3(con.pos, d.subtree_com[lay.body_root[bodies[k]]]);
            for (row, f) in con.frame.iter().enumerate() {
                let m = cross3(r, *f);
                cs[k][row] = [
                    sgn * m[0],
                    sgn * m[1],
                    sgn * m[2],
                    sgn * f[0],
                    sgn * f[1],
                    sgn * f[2],
                ];
                cs[k][3 + row] = [sgn * f[0], sgn * f[1], sgn * f[2], 0.0, 0.0, 0.0];
            }
        }
        if explicit {
            contact_chain(lay, bodies[0], bodies[1], scratch);
            scratch.rows.clear();
            for &(dof, sgn) in &scratch.chain {
                let side = if sgn < 0.0 { 0 } else { 1 };
                let sj = &d.cdof[dof];
                let mut e = [0.0; 6];
                for (row, v) in e.iter_mut().enumerate().take(if dim > 3 { 6 } else { 3 }) {
                    *v = dot6(&cs[side][row], sj);
                }
                scratch.rows.push(e);
            }
        }
        let wb = |b: usize| invw.body[b];
        let tran = wb(bodies[0])[0] + wb(bodies[1])[0];
        let rot = wb(bodies[0])[1] + wb(bodies[1])[1];
        con.efc_adr = rows.n;
        let start = rows.n;
        let set_sides = |rows: &mut Rows, c: &dyn Fn(usize) -> V6| {
            let last = rows.n - 1;
            for k in 0..2 {
                if welds[k] != 0 {
                    rows.side_body[last][k] = welds[k];
                    rows.side_c[last][k] = c(k);
                }
            }
        };
        if dim == 1 {
            rows.begin_row(
                RowKind::Frictionless,
                ci,
                con.dist,
                con.includemargin,
                0.0,
                tran,
            );
            set_sides(rows, &|k| cs[k][0]);
            if explicit {
                for (k, &(dof, _)) in scratch.chain.iter().enumerate() {
                    let v = scratch.rows[k][0];
                    rows.push_entry(dof, v);
                }
            }
            set_impedance(lay, rows, start, start + 1, con.solref, con.solimp, false);
        } else {
            for kdim in 1..dim {
                let mu = con.friction[kdim - 1];
                let dj = tran + mu * mu * if kdim - 1 < 2 { tran } else { rot };
                for sgn in [1.0, -1.0] {
                    rows.begin_row(RowKind::Pyramidal, ci, con.dist, con.includemargin, 0.0, dj);
                    set_sides(rows, &|k| {
                        let mut c = cs[k][0];
                        add_to_scl6(&mut c, &cs[k][kdim], sgn * mu);
                        c
                    });
                    if explicit {
                        for (k, &(dof, _)) in scratch.chain.iter().enumerate() {
                            let e = &scratch.rows[k];
                            rows.push_entry(dof, e[0] + sgn * mu * e[kdim]);
                        }
                    }
                }
            }
            let end = rows.n;
            set_impedance(lay, rows, start, end, con.solref, con.solimp, false);
            // common R for the edges, matching the elliptic model's friction impedance
            let r0 = rows.r[start];
            let r1 = r0 / lay.impratio.max(MINVAL);
            let mu = con.friction[0] * (r1 / r0).sqrt();
            let rpy = 2.0 * mu * mu * r0;
            for i in start..end {
                rows.r[i] = rpy;
            }
        }
    }
    rows.set_bases();
    rows.d.clear();
    for i in 0..rows.n {
        let r = rows.r[i];
        rows.d.push(1.0 / r);
    }
}

/// Row velocities and reference accelerations (needs `d.qvel` and, on the tree path, the
/// body velocities `d.cvel`).
pub fn reference(rows: &mut Rows, qvel: &[f64], cvel: &[V6]) {
    rows.vel.resize(rows.n, 0.0);
    rows.aref.resize(rows.n, 0.0);
    let mut vel = std::mem::take(&mut rows.vel);
    if rows.explicit {
        rows.mul_j(qvel, &mut vel);
    } else {
        rows.mul_j_tree(cvel, qvel, &mut vel);
    }
    rows.vel = vel;
    for i in 0..rows.n {
        rows.aref[i] =
            -rows.b[i] * rows.vel[i] - rows.k[i] * rows.imp[i] * (rows.pos[i] - rows.margin[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impedance_follows_mujoco_shape() {
        let s = [0.9, 0.95, 0.001, 0.5, 2.0];
        assert_eq!(impedance(&s, 0.0, 0.0), 0.9);
        assert_eq!(impedance(&s, -0.01, 0.0), 0.95);
        // quadratic near zero: x = 0.25 → y = 2 · 0.25² = 0.125
        assert!((impedance(&s, -0.00025, 0.0) - (0.9 + 0.125 * 0.05)).abs() < 1e-15);
        // flat when dmin == dmax
        assert_eq!(impedance(&[0.8, 0.8, 0.01, 0.5, 2.0], -0.3, 0.0), 0.8);
        let (k, b) = stiff_damp([0.02, 1.0], 0.95);
        assert!((k - 1.0 / (0.95 * 0.95 * 0.0004)).abs() < 1e-9);
        assert!((b - 2.0 / (0.95 * 0.02)).abs() < 1e-12);
    }
}
