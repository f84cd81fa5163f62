//! The all-path single-path function: any root-leaf path γ of F_v against G_w.
//!
//! **F side.** Bottom-up along γ = p₀ (= v) … p_k (leaf), the relevant subforests of F_v grow
//! one node at a time: below level i we have F_{p(i+1)}; its right part (the siblings right
//! of p(i+1) and their subtrees) is added in reverse right-to-left preorder, so each new node
//! is the forest's rightmost root (an *R-block*); then the left part, in reverse preorder,
//! each new node the leftmost root (an *L-block*); then p_i itself (a *top step*).
//!
//! **G side.** Every forest obtained from G_w by deleting leftmost and rightmost roots is
//! `S(l, r)` = the nodes with local preorder ≥ l and local right-to-left preorder ≥ r; it is
//! canonical when its first node in each order is exactly at l and r, i.e. the node at l is
//! the node at r or left of it. There are |G_w| + #(pairs a left of b) canonical forests.
//! An L-block deletes leftmost roots only, so for a fixed r it stays in the family of forests
//! with that r (a *column*), except that removing the root of the tree S(l, r) = G_x gives
//! x's children forest, which lies in column r + 1: columns are processed from the last r
//! down, and that one value per node is still in the block table from the previous column.
//! R-blocks work per fixed l symmetrically; top steps run over columns like L-blocks.
//!
//! **Tables.** `t[l][r]` holds δ(A, S(l, r)) for the current boundary forest A (the forest
//! before the current block); a block keeps δ(A_j, ·) for its own forests A_j in one
//! (|G_w|+1)×(k+1) table for the current column only. So memory is |G_w|² + |G_w|·|F_v|
//! and work |F_v| · #canonical forests of G_w.

use super::{DMat, Scratch, View, min2};
use crate::error::TedError;

/// One canonical forest of a column (or row): its position, and the positions of the forests
/// left after deleting its outermost root (`next_node`) and its outermost tree (`next_tree`);
/// `EMPTY` (= |G_w|) is the empty forest.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Entry {
    idx: u32,
    next_node: u32,
    next_tree: u32,
}

/// Builds the canonical forests of every column (`other[idx]` is the position of the same
/// node in the other order, `size[idx]` its subtree size, `other_of[o]` the inverse): for
/// column `c` (its first node, in the other order, is the node at `other_of[c]`) the entries,
/// outermost-first positions decreasing. Returns them flattened with `starts`.
fn families(
    other: &[usize],
    other_of: &[usize],
    size: &[usize],
    next: &mut Vec<usize>,
    entries: &mut Vec<Entry>,
    starts: &mut Vec<usize>,
) {
    let mw = other.len();
    let empty = mw as u32;
    entries.clear();
    starts.clear();
    next.clear();
    next.resize(mw + 1, 0);
    for (c, &top) in other_of.iter().enumerate() {
        starts.push(entries.len());
        // `top`: the node opening this column, at its position in the varying order
        next[top] = top;
        for i in (0..top).rev() {
            // valid: the node at i comes after the column's node in the other order (it is
            // left of it); otherwise it is one of its ancestors
            next[i] = if other[i] > c { i } else { next[i + 1] };
        }
        entries.push(Entry {
            idx: top as u32,
            next_node: if size[top] > 1 { top as u32 + 1 } else { empty },
            next_tree: empty,
        });
        for i in (0..top).rev() {
            if other[i] > c {
                entries.push(Entry {
                    idx: i as u32,
                    next_node: next[i + 1] as u32,
                    next_tree: next[i + size[i]] as u32,
                });
            }
        }
    }
    starts.push(entries.len());
}

/// Fills TED(F_p, G_y) for every node p on the path v..leaf of F and every y in G_w.
pub(super) fn spfa<'t, V: View<'t>>(
    view: &V,
    dm: &mut DMat<'_>,
    v: usize,
    w: usize,
    leaf: usize,
    scratch: &mut Scratch,
) -> Result<(), TedError> {
    let (f, g) = (view.f(), view.g());
    let mw = g.size[w];
    let base_r = g.pre_r[w];

    // local orders of G_w: l = preorder − w, r = right-to-left preorder − base_r
    let Scratch {
        a: t,
        b: blk,
        c: dblk,
        e,
        u: lr,
        u2: rl,
        u3: next,
        u4: path,
        entries,
        starts,
        entries2,
        starts2,
    } = scratch;
    lr.clear();
    lr.extend((0..mw).map(|l| g.pre_r[w + l] - base_r));
    rl.clear();
    rl.extend((0..mw).map(|r| g.pre_r_to_l[base_r + r] - w));
    let size_l: Vec<usize> = (0..mw).map(|l| g.size[w + l]).collect();
    let size_r: Vec<usize> = (0..mw).map(|r| g.size[w + rl[r]]).collect();
    // columns (fixed r, varying l) and rows (fixed l, varying r)
    families(lr, rl, &size_l, next, entries, starts);
    families(rl, lr, &size_r, next, entries2, starts2);
    let (cols, col_starts, rows, row_starts) =
        (&entries[..], &starts[..], &entries2[..], &starts2[..]);

    // the path, top first
    path.clear();
    let mut u = leaf;
    path.push(u);
    while u != v {
        u = f.parent[u];
        path.push(u);
    }
    path.reverse();

    // A = ∅: t[l][r] = Σ ins over S(l, r)
    t.clear();
    t.resize(mw * mw, 0.0);
    e.clear();
    e.resize(mw + 1, 0.0);
    for r in 0..mw {
        for en in &cols[col_starts[r]..col_starts[r + 1]] {
            let l = en.idx as usize;
            let y = w + l;
            e[l] = if l == rl[r] {
                view.ins_sum(y)
            } else {
                view.ins(y) + e[en.next_node as usize]
            };
            t[l * mw + r] = e[l];
        }
    }
    let mut dsum = 0.0; // δ(A, ∅)

    let mut delx: Vec<f64> = Vec::new();
    let mut szx: Vec<usize> = Vec::new();
    let mut dsums: Vec<f64> = Vec::new();
    let k_path = path.len() - 1;
    top_step(
        view,
        dm,
        path[k_path],
        w,
        t,
        e,
        cols,
        col_starts,
        rl,
        &size_l,
        &size_r,
        &mut dsum,
    )?;
    for i in (0..k_path).rev() {
        let (p, c) = (path[i], path[i + 1]);
        // R-block: the right part, nodes at right-to-left preorder pre_r(c) − 1 … pre_r(p) + 1
        let k = f.pre_r[c] - f.pre_r[p] - 1;
        if k > 0 {
            block_nodes(
                view,
                k,
                |j| f.pre_r_to_l[f.pre_r[c] - j],
                dsum,
                &mut delx,
                &mut szx,
                &mut dsums,
            );
            let stride = k + 1;
            prepare_block(
                dm,
                blk,
                dblk,
                stride,
                mw,
                &dsums,
                |r| w + rl[r],
                |j| f.pre_r_to_l[f.pre_r[c] - j],
            );
            for l in (0..mw).rev() {
                let fam = &rows[row_starts[l]..row_starts[l + 1]];
                for en in fam {
                    blk[en.idx as usize * stride] = t[l * mw + en.idx as usize];
                }
                for en in fam {
                    let r = en.idx as usize;
                    let value =
                        block_cell(blk, dblk, stride, k, en, view.ins(w + rl[r]), &delx, &szx);
                    t[l * mw + r] = value;
                }
            }
            dsum = dsums[k];
        }
        // L-block: the left part, nodes c − 1 … p + 1
        let k = c - p - 1;
        if k > 0 {
            block_nodes(view, k, |j| c - j, dsum, &mut delx, &mut szx, &mut dsums);
            let stride = k + 1;
            prepare_block(dm, blk, dblk, stride, mw, &dsums, |l| w + l, |j| c - j);
            for r in (0..mw).rev() {
                let fam = &cols[col_starts[r]..col_starts[r + 1]];
                for en in fam {
                    blk[en.idx as usize * stride] = t[en.idx as usize * mw + r];
                }
                for en in fam {
                    let l = en.idx as usize;
                    let value = block_cell(blk, dblk, stride, k, en, view.ins(w + l), &delx, &szx);
                    t[l * mw + r] = value;
                }
            }
            dsum = dsums[k];
        }
        top_step(
            view, dm, p, w, t, e, cols, col_starts, rl, &size_l, &size_r, &mut dsum,
        )?;
    }
    Ok(())
}

/// The nodes x_1..x_k of a block (`node(j)`), their deletion costs and subtree sizes (index
/// 0 unused), and δ(A_j, ∅) for j = 0..k starting from `dsum`.
fn block_nodes<'t, V: View<'t>>(
    view: &V,
    k: usize,
    node: impl Fn(usize) -> usize,
    dsum: f64,
    delx: &mut Vec<f64>,
    szx: &mut Vec<usize>,
    dsums: &mut Vec<f64>,
) {
    let f = view.f();
    delx.clear();
    szx.clear();
    dsums.clear();
    delx.push(0.0);
    szx.push(0);
    dsums.push(dsum);
    for j in 1..=k {
        let x = node(j);
        delx.push(view.del(x));
        szx.push(f.size[x]);
        dsums.push(dsums[j - 1] + delx[j]);
    }
}

/// Sets the block table's empty-forest row and gathers `dblk[i][j] = TED(F_{x_j}, G_{y_i})`
/// for every position i (`node_at(i)` is its G node).
#[allow(clippy::too_many_arguments)]
fn prepare_block(
    dm: &DMat<'_>,
    blk: &mut Vec<f64>,
    dblk: &mut Vec<f64>,
    stride: usize,
    mw: usize,
    dsums: &[f64],
    node_at: impl Fn(usize) -> usize,
    x_of: impl Fn(usize) -> usize,
) {
    blk.clear();
    blk.resize((mw + 1) * stride, 0.0);
    blk[mw * stride..].copy_from_slice(dsums);
    dblk.clear();
    dblk.resize(mw * stride, 0.0);
    let k = stride - 1;
    for j in 1..=k {
        let x = x_of(j);
        for i in 0..mw {
            dblk[i * stride + j] = dm.get(x, node_at(i));
        }
    }
}

/// One forest of the current column/row for every block forest A_1..A_k:
/// δ(A_j, S) = min(δ(A_{j−1}, S) + del(x_j), δ(A_j, S − s) + ins(s),
/// δ(A_j − F_{x_j}, S − G_s) + TED(F_{x_j}, G_s)), s being S's outermost root on the block's
/// side. Returns δ(A_k, S).
#[allow(clippy::too_many_arguments)]
#[inline]
fn block_cell(
    blk: &mut [f64],
    dblk: &[f64],
    stride: usize,
    k: usize,
    en: &Entry,
    ins_s: f64,
    delx: &[f64],
    szx: &[usize],
) -> f64 {
    let row = en.idx as usize * stride;
    let node_row = en.next_node as usize * stride;
    let tree_row = en.next_tree as usize * stride;
    let mut prev = blk[row];
    for j in 1..=k {
        let insert = blk[node_row + j] + ins_s;
        let subtree = blk[tree_row + j - szx[j]] + dblk[row + j];
        // only the last add and min depend on the previous cell
        prev = min2(min2(insert, subtree), prev + delx[j]);
        blk[row + j] = prev;
    }
    prev
}

/// Adds path node `p` on top of the boundary forest A = F_p − p: t becomes δ(F_p, ·) and
/// TED(F_p, G_y) is stored for every y in G_w. Columns run from the last r down; within a
/// column the outermost-first positions decrease. The tree S(l, r) = G_y needs the *old*
/// value at its children forest (column r + 1, already overwritten): it is read into
/// `stash` before column r + 1 is written.
#[allow(clippy::too_many_arguments)]
fn top_step<'t, V: View<'t>>(
    view: &V,
    dm: &mut DMat<'_>,
    p: usize,
    w: usize,
    t: &mut [f64],
    e: &mut [f64],
    cols: &[Entry],
    col_starts: &[usize],
    rl: &[usize],
    size_l: &[usize],
    size_r: &[usize],
    dsum: &mut f64,
) -> Result<(), TedError> {
    let mw = size_l.len();
    let del_p = view.del(p);
    let old_dsum = *dsum;
    let new_dsum = old_dsum + del_p;
    e[mw] = 0.0;
    let mut stash = 0.0;
    for r in (0..mw).rev() {
        let next_stash = if r > 0 && size_r[r - 1] > 1 {
            t[(rl[r - 1] + 1) * mw + r]
        } else {
            0.0
        };
        for en in &cols[col_starts[r]..col_starts[r + 1]] {
            let l = en.idx as usize;
            let y = w + l;
            let old = t[l * mw + r];
            let value = if l == rl[r] {
                // the tree G_y
                let (new_children, old_children) = if size_l[l] > 1 {
                    (t[(l + 1) * mw + r + 1], stash)
                } else {
                    (new_dsum, old_dsum)
                };
                let value = min2(
                    min2(old + del_p, new_children + view.ins(y)),
                    old_children + view.ren(p, y)?,
                );
                dm.set(p, y, value);
                e[l] = view.ins_sum(y);
                value
            } else {
                let fn_ = en.next_node as usize;
                let value = min2(
                    min2(old + del_p, t[fn_ * mw + r] + view.ins(y)),
                    e[en.next_tree as usize] + dm.get(p, y),
                );
                e[l] = view.ins(y) + e[fn_];
                value
            };
            t[l * mw + r] = value;
        }
        stash = next_stash;
    }
    *dsum = new_dsum;
    Ok(())
}
