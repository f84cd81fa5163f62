//! The constraint solver: MuJoCo's primal Newton method.
//!
//! The constrained acceleration minimises the convex, piecewise-quadratic cost
//! `½ (a − a₀)ᵀ M (a − a₀) + Σᵢ sᵢ(Jᵢ a − arefᵢ)` (Gauss's principle plus the soft
//! constraints), where `a₀ = M⁻¹ f_smooth` and, with `r = Jᵢ a − arefᵢ`, `sᵢ = ½ Dᵢ r²` for an
//! inequality row with `r < 0` (0 otherwise), and the Huber function with threshold
//! `Rᵢ·floss` for a dry-friction row (`Dᵢ = 1/Rᵢ`). Its unique minimiser equals the solution
//! of the dual (the regularised LCP on `J M⁻¹ Jᵀ + R`), so the forces are those of MuJoCo's
//! solvers up to the tolerance. Each iteration solves `(M + Jₐᵀ D Jₐ) p = −∇` over the rows in
//! their quadratic zone and minimises exactly along `p` (safeguarded Newton on the 1-D
//! piecewise quadratic). Warm start: the better of the last solution and `a₀`. Convergence:
//! MuJoCo's scaled gradient norm or cost improvement below `tolerance`.
//!
//! The linear algebra is abstract ([`LinearAlgebra`]): [`DenseLa`] forms `M + Jₐᵀ D Jₐ`
//! densely and factorises it by Cholesky (fastest for small trees), [`TreeLa`] never forms it
//! and factorises it by the articulated-body recursion of [`super::tree`] with the contact
//! rows folded into body inertias (O(n) per iteration).

use super::constraint::{RowKind, Rows, dot};
use super::data::Data;
use super::layout::{Layout, NONE};
use super::mass_matrix;
use super::tree::{M6, Tree, m6_add_outer};

/// The operations the Newton method needs.
pub trait LinearAlgebra {
    /// `out = M x`.
    fn mul_m(&mut self, x: &[f64], out: &mut [f64]);
    /// `out = J x`.
    fn mul_j(&mut self, rows: &Rows, x: &[f64], out: &mut [f64]);
    /// `out = Jᵀ f`.
    fn mul_jt(&mut self, rows: &Rows, f: &[f64], out: &mut [f64]);
    /// Brings `M + Σ D Jᵀ J` over the rows with `quad[i]` up to date (from scratch when
    /// `first`, else for the rows where `quad` differs from `prev`) and factorises it.
    fn factor_newton(&mut self, rows: &Rows, quad: &[bool], prev: &[bool], first: bool) -> bool;
    /// Solves with the last factorisation.
    fn solve_newton(&mut self, rhs: &[f64], out: &mut [f64]);
}

/// Buffers of the dense path.
#[derive(Debug, Clone)]
pub struct DenseBufs {
    mdense: Vec<f64>,
    hq: Vec<f64>,
    h: Vec<f64>,
}

impl DenseBufs {
    pub fn new(nv: usize) -> DenseBufs {
        DenseBufs {
            mdense: vec![0.0; nv * nv],
            hq: vec![0.0; nv * nv],
            h: vec![0.0; nv * nv],
        }
    }
}

/// Dense linear algebra: explicit `M` (from the CRB mass matrix) and explicit row Jacobians.
pub struct DenseLa<'a> {
    nv: usize,
    b: &'a mut DenseBufs,
}

impl<'a> DenseLa<'a> {
    /// Uses the mass matrix `qm` of `lay`'s sparsity.
    pub fn new(lay: &Layout, qm: &[f64], b: &'a mut DenseBufs) -> DenseLa<'a> {
        mass_matrix::to_dense(lay, qm, &mut b.mdense);
        DenseLa { nv: lay.nv, b }
    }
}

impl LinearAlgebra for DenseLa<'_> {
    fn mul_m(&mut self, x: &[f64], out: &mut [f64]) {
        let n = self.nv;
        for i in 0..n {
            out[i] = dot(&self.b.mdense[i * n..i * n + n], x);
        }
    }

    fn mul_j(&mut self, rows: &Rows, x: &[f64], out: &mut [f64]) {
        rows.mul_j(x, out);
    }

    fn mul_jt(&mut self, rows: &Rows, f: &[f64], out: &mut [f64]) {
        rows.mul_jt(f, out);
    }

    fn factor_newton(&mut self, rows: &Rows, quad: &[bool], prev: &[bool], first: bool) -> bool {
        let nv = self.nv;
        if first {
            self.b.hq.copy_from_slice(&self.b.mdense);
        }
        for i in 0..rows.n {
            let was = !first && prev[i];
            if quad[i] != was {
                let a = rows.jadr[i];
                let nz = rows.jnnz[i];
                let s = if quad[i] { rows.d[i] } else { -rows.d[i] };
                add_outer(
                    &mut self.b.hq,
                    nv,
                    &rows.jind[a..a + nz],
                    &rows.jval[a..a + nz],
                    s,
                );
            }
        }
        self.b.h.copy_from_slice(&self.b.hq);
        cholesky(&mut self.b.h, nv)
    }

    fn solve_newton(&mut self, rhs: &[f64], out: &mut [f64]) {
        out.copy_from_slice(rhs);
        chol_solve(&self.b.h, self.nv, out);
    }
}

/// Buffers of the tree path.
#[derive(Debug, Clone)]
pub struct TreeBufs {
    /// Contact terms `Σ D c cᵀ` per (weld) body.
    k: Vec<M6>,
    /// DoF diagonal: armature plus the `D` of joint rows.
    diag: Vec<f64>,
    tmp: Vec<f64>,
}

impl TreeBufs {
    pub fn new(lay: &Layout) -> TreeBufs {
        TreeBufs {
            k: vec![[0.0; 36]; lay.nbody],
            diag: vec![0.0; lay.nv],
            tmp: vec![0.0; lay.nv],
        }
    }
}

/// O(n) linear algebra on the tree (rows must be uncoupled: one moving body per contact row,
/// one DoF per joint row).
pub struct TreeLa<'a> {
    lay: &'a Layout,
    d: &'a Data,
    tree: &'a mut Tree,
    b: &'a mut TreeBufs,
}

impl<'a> TreeLa<'a> {
    /// `tree` must hold the body inertias of `d` ([`Tree::set_inertia`]).
    pub fn new(
        lay: &'a Layout,
        d: &'a Data,
        tree: &'a mut Tree,
        b: &'a mut TreeBufs,
    ) -> TreeLa<'a> {
        TreeLa { lay, d, tree, b }
    }
}

impl LinearAlgebra for TreeLa<'_> {
    fn mul_m(&mut self, x: &[f64], out: &mut [f64]) {
        self.tree.mul_m(self.lay, self.d, x, out);
    }

    fn mul_j(&mut self, rows: &Rows, x: &[f64], out: &mut [f64]) {
        self.tree.motion(self.lay, self.d, x);
        rows.mul_j_tree(&self.tree.body6, x, out);
    }

    fn mul_jt(&mut self, rows: &Rows, f: &[f64], out: &mut [f64]) {
        for v in self.tree.body6.iter_mut() {
            *v = [0.0; 6];
        }
        self.b.tmp.fill(0.0);
        rows.scatter_jt_tree(f, &mut self.tree.body6, &mut self.b.tmp);
        self.tree.project(self.lay, self.d, out);
        for (o, t) in out.iter_mut().zip(&self.b.tmp) {
            *o += t;
        }
    }

    fn factor_newton(&mut self, rows: &Rows, quad: &[bool], prev: &[bool], first: bool) -> bool {
        if first {
            for m in self.b.k.iter_mut() {
                *m = [0.0; 36];
            }
            self.b.diag.copy_from_slice(&self.lay.dof_armature);
        }
        for i in 0..rows.n {
            let was = !first && prev[i];
            if quad[i] == was {
                continue;
            }
            let s = if quad[i] { rows.d[i] } else { -rows.d[i] };
            let sb = &rows.side_body[i];
            for k in 0..2 {
                if sb[k] != NONE {
                    let c = &rows.side_c[i][k];
                    m6_add_outer(&mut self.b.k[sb[k]], c, c, s);
                }
            }
            let a = rows.jadr[i];
            for p in a..a + rows.jnnz[i] {
                let v = rows.jval[p];
                self.b.diag[rows.jind[p]] += s * v * v;
            }
        }
        self.tree
            .factor(self.lay, self.d, Some(&self.b.k), &self.b.diag)
    }

    fn solve_newton(&mut self, rhs: &[f64], out: &mut [f64]) {
        self.tree.solve(self.lay, self.d, rhs, out);
    }
}

/// Solver buffers (allocated once).
#[derive(Debug, Clone)]
pub struct Solver {
    nv: usize,
    quad: Vec<bool>,
    prev: Vec<bool>,
    /// The solution: constrained acceleration.
    pub x: Vec<f64>,
    /// The solution: constraint force in joint space.
    pub qfrc: Vec<f64>,
    ma: Vec<f64>,
    grad: Vec<f64>,
    p: Vec<f64>,
    mp: Vec<f64>,
    jar: Vec<f64>,
    jp: Vec<f64>,
    force: Vec<f64>,
    tmp: Vec<f64>,
    /// `1/(mean diagonal inertia at qpos0 · nv)`.
    scale: f64,
    /// Newton iterations of the last solve.
    pub iterations: usize,
}

/// Row force and whether the row is in its quadratic zone.
#[inline]
fn row_force(kind: RowKind, jar: f64, d: f64, r: f64, floss: f64) -> (f64, bool) {
    match kind {
        RowKind::FrictionDof => {
            if jar <= -r * floss {
                (floss, false)
            } else if jar >= r * floss {
                (-floss, false)
            } else {
                (-d * jar, true)
            }
        }
        _ => {
            if jar >= 0.0 {
                (0.0, false)
            } else {
                (-d * jar, true)
            }
        }
    }
}

#[inline]
fn row_cost(kind: RowKind, jar: f64, d: f64, r: f64, floss: f64) -> f64 {
    match kind {
        RowKind::FrictionDof => {
            if jar <= -r * floss {
                -0.5 * r * floss * floss - floss * jar
            } else if jar >= r * floss {
                -0.5 * r * floss * floss + floss * jar
            } else {
                0.5 * d * jar * jar
            }
        }
        _ => {
            if jar >= 0.0 {
                0.0
            } else {
                0.5 * d * jar * jar
            }
        }
    }
}

impl Solver {
    pub fn new(nv: usize, meaninertia: f64) -> Solver {
        Solver {
            nv,
            quad: Vec::new(),
            prev: Vec::new(),
            x: vec![0.0; nv],
            qfrc: vec![0.0; nv],
            ma: vec![0.0; nv],
            grad: vec![0.0; nv],
            p: vec![0.0; nv],
            mp: vec![0.0; nv],
            jar: Vec::new(),
            jp: Vec::new(),
            force: Vec::new(),
            tmp: vec![0.0; nv],
            scale: 1.0 / (meaninertia.max(1e-300) * nv.max(1) as f64),
            iterations: 0,
        }
    }

    /// Reserves row buffers.
    pub fn reserve(&mut self, rows: usize) {
        self.quad.reserve(rows);
        self.prev.reserve(rows);
        self.jar.reserve(rows);
        self.jp.reserve(rows);
        self.force.reserve(rows);
    }

    /// Cost of `self.x` (with `ma = M x`, `jar = J x − aref` filled in).
    fn cost(&self, d: &Data, rows: &Rows) -> f64 {
        let mut c = 0.0;
        for i in 0..self.nv {
            c += 0.5 * (self.ma[i] - d.qfrc_smooth[i]) * (self.x[i] - d.qacc_smooth[i]);
        }
        for i in 0..rows.n {
            c += row_cost(
                rows.kind[i],
                self.jar[i],
                rows.d[i],
                rows.r[i],
                rows.floss[i],
            );
        }
        c
    }

    /// Solves for the constrained acceleration `self.x`, the constraint force `self.qfrc` and
    /// `rows.force`, from `d.qfrc_smooth`, `d.qacc_smooth` and the warm start
    /// `d.qacc_warmstart`. Returns false when the Newton matrix could not be factorised.
    #[allow(clippy::too_many_arguments)]
    pub fn solve<L: LinearAlgebra>(
        &mut self,
        la: &mut L,
        d: &Data,
        rows: &mut Rows,
        iterations: usize,
        tolerance: f64,
    ) -> bool {
        let (nv, n) = (self.nv, rows.n);
        self.iterations = 0;
        self.jar.resize(n, 0.0);
        self.jp.resize(n, 0.0);
        self.force.resize(n, 0.0);
        self.quad.resize(n, false);
        self.prev.resize(n, false);
        // warm start: the better of the last solution and qacc_smooth
        self.x.copy_from_slice(&d.qacc_warmstart);
        la.mul_m(&self.x, &mut self.ma);
        la.mul_j(rows, &self.x, &mut self.jar);
        for i in 0..n {
            self.jar[i] -= rows.aref[i];
        }
        let cost_ws = self.cost(d, rows);
        la.mul_j(rows, &d.qacc_smooth, &mut self.jp);
        let mut cost_smooth = 0.0;
        for i in 0..n {
            let jar = self.jp[i] - rows.aref[i];
            cost_smooth += row_cost(rows.kind[i], jar, rows.d[i], rows.r[i], rows.floss[i]);
        }
        let mut cost = cost_ws;
        if cost_ws.is_nan() || cost_ws > cost_smooth {
            self.x.copy_from_slice(&d.qacc_smooth);
            self.ma.copy_from_slice(&d.qfrc_smooth);
            for i in 0..n {
                self.jar[i] = self.jp[i] - rows.aref[i];
            }
            cost = cost_smooth;
        }
        let mut ok = true;
        for _ in 0..iterations {
            self.gradient(la, d, rows);
            let gnorm = self.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
            if !gnorm.is_finite() {
                ok = false;
                break;
            }
            if self.scale * gnorm < tolerance {
                break;
            }
            let first = self.iterations == 0;
            if !la.factor_newton(rows, &self.quad, &self.prev, first) {
                ok = false;
                break;
            }
            self.prev.copy_from_slice(&self.quad);
            for i in 0..nv {
                self.tmp[i] = -self.grad[i];
            }
            la.solve_newton(&self.tmp, &mut self.p);
            la.mul_m(&self.p, &mut self.mp);
            la.mul_j(rows, &self.p, &mut self.jp);
            let alpha = self.line_search(d, rows);
            self.iterations += 1;
            if alpha == 0.0 {
                break;
            }
            for i in 0..nv {
                self.x[i] += alpha * self.p[i];
                self.ma[i] += alpha * self.mp[i];
            }
            for i in 0..n {
                self.jar[i] += alpha * self.jp[i];
            }
            let new_cost = self.cost(d, rows);
            let improvement = self.scale * (cost - new_cost);
            cost = new_cost;
            if improvement < tolerance {
                break;
            }
        }
        // final forces at x
        rows.force.clear();
        for i in 0..n {
            let (f, _) = row_force(
                rows.kind[i],
                self.jar[i],
                rows.d[i],
                rows.r[i],
                rows.floss[i],
            );
            rows.force.push(f);
        }
        la.mul_jt(rows, &rows.force, &mut self.qfrc);
        ok && self.x.iter().all(|v| v.is_finite())
    }

    /// `grad = M x − f_smooth − Jᵀ f(x)`, and the quadratic-zone flags at `x`.
    fn gradient<L: LinearAlgebra>(&mut self, la: &mut L, d: &Data, rows: &Rows) {
        for i in 0..rows.n {
            let (f, q) = row_force(
                rows.kind[i],
                self.jar[i],
                rows.d[i],
                rows.r[i],
                rows.floss[i],
            );
            self.force[i] = f;
            self.quad[i] = q;
        }
        la.mul_jt(rows, &self.force, &mut self.tmp);
        for i in 0..self.nv {
            self.grad[i] = self.ma[i] - d.qfrc_smooth[i] - self.tmp[i];
        }
    }

    /// First and second derivative of the cost along `p` at step `alpha`.
    fn deriv(&self, rows: &Rows, g1: f64, g2: f64, alpha: f64) -> (f64, f64) {
        let mut d1 = g1 + alpha * g2;
        let mut d2 = g2;
        for i in 0..rows.n {
            let jv = self.jp[i];
            if jv == 0.0 {
                continue;
            }
            let r = self.jar[i] + alpha * jv;
            let (f, quad) = row_force(rows.kind[i], r, rows.d[i], rows.r[i], rows.floss[i]);
            d1 -= f * jv;
            if quad {
                d2 += rows.d[i] * jv * jv;
            }
        }
        (d1, d2)
    }

    /// Exact minimisation of the piecewise-quadratic cost along `p`.
    fn line_search(&self, d: &Data, rows: &Rows) -> f64 {
        let mut g1 = 0.0;
        let mut g2 = 0.0;
        for i in 0..self.nv {
            g1 += self.p[i] * (self.ma[i] - d.qfrc_smooth[i]);
            g2 += self.p[i] * self.mp[i];
        }
        let (d0, _) = self.deriv(rows, g1, g2, 0.0);
        if d0.is_nan() || d0 >= 0.0 {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        let mut alpha = 1.0;
        for _ in 0..60 {
            let (d1, d2) = self.deriv(rows, g1, g2, alpha);
            if d1.abs() <= 1e-13 * d0.abs() {
                return alpha;
            }
            if d1 < 0.0 {
                lo = alpha;
            } else {
                hi = alpha;
            }
            let mut next = alpha - d1 / d2;
            if next.is_nan() || next <= lo || next >= hi {
                next = if hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    2.0 * alpha.max(lo)
                };
            }
            if (next - alpha).abs() <= 1e-15 * (1.0 + alpha.abs()) {
                return next;
            }
            alpha = next;
        }
        alpha
    }
}

/// `h += s · v vᵀ` on the lower triangle, `v` sparse with ascending indices `idx`.
#[inline]
fn add_outer(h: &mut [f64], nv: usize, idx: &[usize], val: &[f64], s: f64) {
    let nz = idx.len();
    if nz == 0 {
        return;
    }
    if idx[nz - 1] - idx[0] == nz - 1 {
        // contiguous DoFs (a chain): dense row updates
        let base = idx[0];
        for p in 0..nz {
            let sp = s * val[p];
            let r = (base + p) * nv + base;
            for (h, v) in h[r..r + p + 1].iter_mut().zip(&val[..=p]) {
                *h += sp * v;
            }
        }
    } else {
        for (p, (&ip, &vp)) in idx.iter().zip(val).enumerate() {
            let sp = s * vp;
            let hrow = &mut h[ip * nv..ip * nv + ip + 1];
            for (&iq, &vq) in idx[..=p].iter().zip(&val[..=p]) {
                hrow[iq] += sp * vq;
            }
        }
    }
}

/// In-place dense Cholesky of the lower triangle (row-major). False if not positive definite.
fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let (head, tail) = a.split_at_mut(j * n + n);
        let rj = &head[j * n..j * n + j + 1];
        let s = rj[j] - dot(&rj[..j], &rj[..j]);
        if !(s > 0.0 && s.is_finite()) {
            return false;
        }
        let ljj = s.sqrt();
        head[j * n + j] = ljj;
        let inv = 1.0 / ljj;
        let rj = &head[j * n..j * n + j];
        for i in j + 1..n {
            let off = (i - j - 1) * n;
            let ri = &mut tail[off..off + j + 1];
            let v = (ri[j] - dot(&ri[..j], rj)) * inv;
            ri[j] = v;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place.
fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let row = &l[i * n..i * n + i + 1];
        let bi = b[i] / row[i];
        b[i] = bi;
        for (bk, lk) in b[..i].iter_mut().zip(&row[..i]) {
            *bk -= lk * bi;
        }
    }
}
