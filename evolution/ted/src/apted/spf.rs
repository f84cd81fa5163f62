//! Single-path functions for one-node trees ([`spf1`]) and for the leftmost or rightmost path
//! ([`spf_lr`], Zhang–Shasha's forest recurrence over the keyroots of the other subtree).

use super::{DMat, Scratch, View, min2};
use crate::error::TedError;

/// F_a is the single node `a`: fills TED(a, G_y) for every y in G_w.
///
/// `a` maps to at most one node z of G_y, so TED(a, G_y) = Σins(G_y) + min(del(a),
/// min_z (ren(a, z) − ins(z))); the inner minimum is a subtree minimum, one pass bottom-up.
pub(super) fn spf1<'t, V: View<'t>>(
    view: &V,
    dm: &mut DMat<'_>,
    a: usize,
    w: usize,
    scratch: &mut Scratch,
) -> Result<(), TedError> {
    let g = view.g();
    let size = g.size[w];
    let best = &mut scratch.a;
    best.clear();
    best.resize(size, f64::INFINITY);
    let del_a = view.del(a);
    // children follow their parent in preorder: walk backwards
    for y in (w..w + size).rev() {
        let mut b = view.ren(a, y)? - view.ins(y);
        for &c in g.kids(y) {
            b = min2(b, best[c - w]);
        }
        best[y - w] = b;
        dm.set(a, y, view.ins_sum(y) + min2(del_a, b));
    }
    Ok(())
}

/// The leftmost (`right == false`) or rightmost path of F_v against G_w: fills TED(F_x, G_y)
/// for every x on the path and every y in G_w, by Zhang–Shasha's recurrence with F_v as the
/// only keyroot on the F side (the subtrees hanging off the path are already solved) and all
/// keyroots of G_w on the G side. Work: |F_v| · (left/right-relevant subforests of G_w).
pub(super) fn spf_lr<'t, V: View<'t>>(
    view: &V,
    dm: &mut DMat<'_>,
    v: usize,
    w: usize,
    right: bool,
    scratch: &mut Scratch,
) -> Result<(), TedError> {
    let (f, g) = (view.f(), view.g());
    let (fo, go) = if right {
        (&f.right, &g.right)
    } else {
        (&f.left, &g.left)
    };
    let rows = f.size[v];
    let f0 = fo.pre_to_post[v] + 1 - rows;
    let cols_w = g.size[w];
    let gw = go.pre_to_post[w];
    let g0 = gw + 1 - cols_w;

    let Scratch {
        a: fd,
        b: del_f,
        c: ins_g,
        u: pre_f,
        u2: lml_f,
        u3: pre_g,
        u4: lml_g,
        ..
    } = scratch;
    // F_v in this orientation's postorder: preorder id, deletion cost, local leftmost leaf
    pre_f.clear();
    pre_f.extend((f0..f0 + rows).map(|i| fo.post_to_pre[i]));
    lml_f.clear();
    lml_f.extend((f0..f0 + rows).map(|i| fo.lml[i] - f0));
    del_f.clear();
    del_f.extend(pre_f.iter().map(|&x| view.del(x)));
    // G_w likewise
    pre_g.clear();
    pre_g.extend((g0..=gw).map(|j| go.post_to_pre[j]));
    lml_g.clear();
    lml_g.extend((g0..=gw).map(|j| go.lml[j] - g0));
    ins_g.clear();
    ins_g.extend(pre_g.iter().map(|&y| view.ins(y)));

    let keyroots = &go.keyroots;
    let lo = keyroots.partition_point(|&k| k < g0);
    let hi = keyroots.partition_point(|&k| k < gw);
    // the keyroots strictly inside G_w, then w itself (a keyroot of G_w even when it is a
    // first child in G)
    for k in keyroots[lo..hi]
        .iter()
        .map(|&k| k - g0)
        .chain(std::iter::once(gw - g0))
    {
        let l2 = lml_g[k];
        let cols = k - l2 + 1;
        let stride = cols + 1;
        // the keyroot's nodes: preorder ids, insertion costs, leftmost leaves relative to l2
        let kpre = &pre_g[l2..=k];
        let kins = &ins_g[l2..=k];
        let klml = &lml_g[l2..=k];
        // every cell is written before it is read: only grow the buffer
        let need = (rows + 1) * stride;
        if fd.len() < need {
            fd.resize(need, 0.0);
        }
        fd[0] = 0.0;
        for x in 0..rows {
            fd[(x + 1) * stride] = fd[x * stride] + del_f[x];
        }
        for y in 0..cols {
            fd[y + 1] = fd[y] + kins[y];
        }
        for x in 0..rows {
            let lx = lml_f[x];
            let dx = del_f[x];
            let px = pre_f[x];
            // rows 0..=x (read) and row x + 1 (written)
            let (done, rest) = fd.split_at_mut((x + 1) * stride);
            let here = &mut rest[..stride];
            let above = &done[x * stride..];
            // the forest left of x's subtree: row lx (lx <= x)
            let left_of_x = &done[lx * stride..(lx + 1) * stride];
            let mut prev = here[0];
            if lx == 0 {
                // x is on the path: whole trees where y is on the keyroot's own path
                for y in 0..cols {
                    let ly = klml[y] - l2;
                    // only the last add and min depend on the previous cell
                    prev = if ly == 0 {
                        let other = min2(above[y + 1] + dx, above[y] + view.ren(px, kpre[y])?);
                        let value = min2(other, prev + kins[y]);
                        dm.set(px, kpre[y], value);
                        value
                    } else {
                        let other = min2(above[y + 1] + dx, left_of_x[ly] + dm.get(px, kpre[y]));
                        min2(other, prev + kins[y])
                    };
                    here[y + 1] = prev;
                }
            } else {
                for y in 0..cols {
                    let other = min2(
                        above[y + 1] + dx,
                        left_of_x[klml[y] - l2] + dm.get(px, kpre[y]),
                    );
                    prev = min2(other, prev + kins[y]);
                    here[y + 1] = prev;
                }
            }
        }
    }
    Ok(())
}
