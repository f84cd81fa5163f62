//! The constraint solver: MuJoCo's primal Newton method.
//!
//! The constrained acceleration minimises the convex, piecewise-quadratic cost
//! `½ (a − a₀)ᵀ M (a − a₀) + Σᵢ sᵢ(Jᵢ a − arefᵢ)` (Gauss's principle plus the soft
//! constraints), where `a₀ = M⁻¹ f_smooth` and, with `r = Jᵢ a − arefᵢ`, `sᵢ = ½ Dᵢ r²` for an
//! inequality row with `r < 0` (0 otherwise), and the Huber function with threshold
//! `Rᵢ·floss` for a dry-friction row (`Dᵢ = 1/Rᵢ`). Its unique minimiser equals the solution
//! of the dual (the regularised LCP on `J M⁻¹ Jᵀ + R`), so the forces are those of MuJoCo's
//! solvers up to the tolerance. Each iteration solves `(M + Jₐᵀ D Jₐ) p = −∇` (dense Cholesky
//! over the quadratic rows) and minimises exactly along `p` (safeguarded Newton on the 1-D
//! piecewise quadratic). Warm start: the better of last step's acceleration and `a₀`.
//! Convergence: MuJoCo's scaled gradient norm or cost improvement below `tolerance`.

use super::constraint::{RowKind, Rows, dot};
use super::data::Data;
use super::layout::Layout;
use super::mass_matrix;

/// Solver buffers (allocated once).
#[derive(Debug, Clone)]
pub struct Solver {
    nv: usize,
    /// Dense mass matrix of the current solve.
    mdense: Vec<f64>,
    /// `M + Jₐᵀ D Jₐ` (lower triangle), kept across Newton iterations.
    hq: Vec<f64>,
    /// Its Cholesky factor.
    h: Vec<f64>,
    /// Whether each row is in its quadratic zone in `hq`.
    quad: Vec<bool>,
    x: Vec<f64>,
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

/// Row state of the piecewise-quadratic cost.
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
            mdense: vec![0.0; nv * nv],
            hq: vec![0.0; nv * nv],
            h: vec![0.0; nv * nv],
            quad: Vec::new(),
            x: vec![0.0; nv],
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
        self.jar.reserve(rows);
        self.quad.reserve(rows);
        self.jp.reserve(rows);
        self.force.reserve(rows);
    }

    /// Cost of `x` (with `ma = M x`, `jar = J x − aref` filled in).
    fn cost(&self, d: &Data, rows: &Rows, x: &[f64], ma: &[f64], jar: &[f64]) -> f64 {
        let mut c = 0.0;
        for i in 0..self.nv {
            c += 0.5 * (ma[i] - d.qfrc_smooth[i]) * (x[i] - d.qacc_smooth[i]);
        }
        for i in 0..rows.n {
            c += row_cost(rows.kind[i], jar[i], rows.d[i], rows.r[i], rows.floss[i]);
        }
        c
    }

    /// Solves for `d.qacc`, `d.qfrc_constraint` and `rows.force`. Returns false when the
    /// Hessian could not be factorised (non-finite state).
    pub fn solve(&mut self, lay: &Layout, d: &mut Data, rows: &mut Rows) -> bool {
        let (nv, n) = (self.nv, rows.n);
        self.iterations = 0;
        self.jar.resize(n, 0.0);
        self.jp.resize(n, 0.0);
        self.force.resize(n, 0.0);
        self.quad.resize(n, false);
        mass_matrix::to_dense(lay, &d.qm, &mut self.mdense);
        // warm start: the better of qacc_warmstart and qacc_smooth
        self.x.copy_from_slice(&d.qacc_warmstart);
        dense_mul(&self.mdense, nv, &self.x, &mut self.ma);
        rows.mul_j(&self.x, &mut self.jar);
        for i in 0..n {
            self.jar[i] -= rows.aref[i];
        }
        let cost_ws = self.cost(d, rows, &self.x, &self.ma, &self.jar);
        rows.mul_j(&d.qacc_smooth, &mut self.jp);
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
        for _ in 0..lay.iterations {
            self.gradient(d, rows);
            let gnorm = self.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
            if !gnorm.is_finite() {
                ok = false;
                break;
            }
            if self.scale * gnorm < lay.tolerance {
                break;
            }
            // Hessian M + Σ D Jᵀ J over the quadratic rows (lower triangle: chains ascend),
            // updated for the rows whose state changed since the last iteration
            let first = self.iterations == 0;
            if first {
                self.hq.copy_from_slice(&self.mdense);
            }
            for i in 0..n {
                let (_, quad) = row_force(
                    rows.kind[i],
                    self.jar[i],
                    rows.d[i],
                    rows.r[i],
                    rows.floss[i],
                );
                let was = !first && self.quad[i];
                if quad != was {
                    let a = rows.jadr[i];
                    let nz = rows.jnnz[i];
                    let s = if quad { rows.d[i] } else { -rows.d[i] };
                    add_outer(
                        &mut self.hq,
                        nv,
                        &rows.jind[a..a + nz],
                        &rows.jval[a..a + nz],
                        s,
                    );
                }
                self.quad[i] = quad;
            }
            self.h.copy_from_slice(&self.hq);
            if !cholesky(&mut self.h, nv) {
                ok = false;
                break;
            }
            for i in 0..nv {
                self.p[i] = -self.grad[i];
            }
            chol_solve(&self.h, nv, &mut self.p);
            dense_mul(&self.mdense, nv, &self.p, &mut self.mp);
            rows.mul_j(&self.p, &mut self.jp);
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
            let new_cost = self.cost(d, rows, &self.x, &self.ma, &self.jar);
            let improvement = self.scale * (cost - new_cost);
            cost = new_cost;
            if improvement < lay.tolerance {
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
        rows.mul_jt(&rows.force, &mut self.tmp);
        d.qfrc_constraint.copy_from_slice(&self.tmp);
        d.qacc.copy_from_slice(&self.x);
        ok && self.x.iter().all(|v| v.is_finite())
    }

    /// `grad = M x − f_smooth − Jᵀ f(x)`.
    fn gradient(&mut self, d: &Data, rows: &Rows) {
        for i in 0..rows.n {
            self.force[i] = row_force(
                rows.kind[i],
                self.jar[i],
                rows.d[i],
                rows.r[i],
                rows.floss[i],
            )
            .0;
        }
        rows.mul_jt(&self.force, &mut self.tmp);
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

/// `res = m · v` for a dense symmetric `n × n` matrix.
fn dense_mul(m: &[f64], n: usize, v: &[f64], res: &mut [f64]) {
    for i in 0..n {
        res[i] = dot(&m[i * n..i * n + n], v);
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
