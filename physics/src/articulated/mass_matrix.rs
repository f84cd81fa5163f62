//! The joint-space mass matrix by the composite-rigid-body algorithm, stored tree-sparse (row
//! `i` = the ancestors of DoF `i`, then the diagonal), its in-place `LᵀDL` factorisation (no
//! fill-in: the pattern of a DoF's row is a prefix of its descendants' rows) and the solves.
//!
//! Costs are O(Σ row lengths) = O(nv · depth), not O(nv³).

use super::data::Data;
use super::layout::{Layout, NONE};
use super::spatial::{Inert, dot6, inert_mul};

/// Composite inertias and the mass matrix `d.qm` (armature on the diagonal).
pub fn crb(lay: &Layout, d: &mut Data) {
    d.crb.copy_from_slice(&d.cinert);
    for i in (1..lay.nbody).rev() {
        let p = lay.body_parent[i];
        if p > 0 {
            let c: Inert = d.crb[i];
            for (a, b) in d.crb[p].iter_mut().zip(c.iter()) {
                *a += b;
            }
        }
    }
    d.qm.fill(0.0);
    for i in 0..lay.nv {
        let adr = lay.m_rowadr[i];
        let mut madr = adr + lay.m_rownnz[i] - 1;
        d.qm[madr] = lay.dof_armature[i];
        let buf = inert_mul(&d.crb[lay.dof_body[i]], &d.cdof[i]);
        let mut j = i;
        loop {
            d.qm[madr] += dot6(&d.cdof[j], &buf);
            j = lay.dof_parent[j];
            if j == NONE {
                break;
            }
            madr -= 1;
        }
    }
}

/// In-place `LᵀDL` factorisation of a matrix with the mass-matrix pattern; writes the inverse
/// diagonal. Returns false when a pivot is not positive and finite (the matrix is not SPD).
pub fn factor(lay: &Layout, mat: &mut [f64], diag_inv: &mut [f64]) -> bool {
    for k in (0..lay.nv).rev() {
        let start = lay.m_rowadr[k];
        let diag = lay.m_rownnz[k] - 1;
        let end = start + diag;
        let pivot = mat[end];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let inv_d = 1.0 / pivot;
        diag_inv[k] = inv_d;
        for adr in (start..end).rev() {
            let i = lay.m_colind[adr];
            let s = -mat[adr] * inv_d;
            let ri = lay.m_rowadr[i];
            let n = lay.m_rownnz[i];
            // row i (ancestors of i, then i) is the prefix of row k up to column i
            let (head, tail) = mat.split_at_mut(start);
            let src = &tail[..n];
            let dst = &mut head[ri..ri + n];
            for (x, y) in dst.iter_mut().zip(src) {
                *x += s * y;
            }
        }
        for v in &mut mat[start..end] {
            *v *= inv_d;
        }
    }
    true
}

/// Solves `(LᵀDL) x = x` in place with a factor from [`factor`].
pub fn solve(lay: &Layout, ld: &[f64], diag_inv: &[f64], x: &mut [f64]) {
    // x ← L⁻ᵀ x
    for i in (0..lay.nv).rev() {
        let n = lay.m_rownnz[i];
        if n == 1 {
            continue;
        }
        let xi = x[i];
        if xi != 0.0 {
            let start = lay.m_rowadr[i];
            for adr in start..start + n - 1 {
                x[lay.m_colind[adr]] -= ld[adr] * xi;
            }
        }
    }
    // x ← D⁻¹ x
    for i in 0..lay.nv {
        x[i] *= diag_inv[i];
    }
    // x ← L⁻¹ x
    for i in 0..lay.nv {
        let n = lay.m_rownnz[i];
        if n == 1 {
            continue;
        }
        let start = lay.m_rowadr[i];
        let mut s = 0.0;
        for adr in start..start + n - 1 {
            s += ld[adr] * x[lay.m_colind[adr]];
        }
        x[i] -= s;
    }
}

/// `res = M · v` with the sparse mass matrix.
pub fn mul_m(lay: &Layout, qm: &[f64], v: &[f64], res: &mut [f64]) {
    for i in 0..lay.nv {
        let adr = lay.m_rowadr[i];
        let n = lay.m_rownnz[i];
        let diag = adr + n - 1;
        res[i] = qm[diag] * v[i];
    }
    for i in 0..lay.nv {
        let adr = lay.m_rowadr[i];
        let n = lay.m_rownnz[i];
        for a in adr..adr + n - 1 {
            let j = lay.m_colind[a];
            res[i] += qm[a] * v[j];
            res[j] += qm[a] * v[i];
        }
    }
}

/// Copies the sparse mass matrix into a dense, row-major `nv × nv` buffer.
pub fn to_dense(lay: &Layout, qm: &[f64], dense: &mut [f64]) {
    let nv = lay.nv;
    dense[..nv * nv].fill(0.0);
    for i in 0..nv {
        let adr = lay.m_rowadr[i];
        for a in adr..adr + lay.m_rownnz[i] {
            let j = lay.m_colind[a];
            dense[i * nv + j] = qm[a];
            dense[j * nv + i] = qm[a];
        }
    }
}
