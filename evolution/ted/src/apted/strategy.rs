//! The optimal all-path strategy: for every subtree pair (F_v, G_w) the path whose
//! decomposition costs the fewest subproblems.
//!
//! For a path γ in F_v the cost is `|F_v| · k(G_w) + Σ cost(F', G_w)` over the relevant
//! subtrees F' (those hanging off γ), where `k` counts the subforests the single-path function
//! visits per node: left-relevant ones for the leftmost path, right-relevant ones for the
//! rightmost path, all relevant ones for any other path. Among "other" paths the best one
//! minimises the Σ term, which satisfies `best(v) = Σ_c cost(c) + min_c (best(c) − cost(c))`.
//! Paths in G_w are symmetric. One-node subtrees cost the other subtree's size (the
//! single-node function).
//!
//! Pairs are visited with v in postorder (outer, each node's largest child first) and w in
//! postorder (inner); the per-child sums are accumulated into the parent's row (F side) or
//! slot (G side) as soon as a child is done, and a row is freed (pooled) once its node is
//! done. A row lives while its node has some but not all children done, which with the
//! largest child first happens for at most log₂(n) + 1 nodes at a time.

use crate::index::{NONE, TreeIndex};

/// Flag bit of a strategy code: the path is in the second tree. The low bits are the path's
/// leaf (preorder id).
pub(crate) const IN_G: u32 = 1 << 31;

/// Per-child sums of one node at one position (a column on the F side, a slot on the G side).
#[derive(Clone, Copy)]
struct Cell {
    /// Σ cost of the children.
    sum: f64,
    /// Σ over relevant subtrees of the leftmost path (first child's value + other children's costs).
    left: f64,
    /// The same for the rightmost path.
    right: f64,
    /// min over children c of (best path sum of c − cost of c).
    best: f64,
    /// Leaf of the path achieving `best`.
    leaf: u32,
}

const EMPTY_CELL: Cell = Cell {
    sum: 0.0,
    left: 0.0,
    right: 0.0,
    best: f64::INFINITY,
    leaf: 0,
};

/// Per-child sums of one node over all positions.
#[derive(Clone)]
struct Acc(Vec<Cell>);

impl Acc {
    fn new(len: usize) -> Self {
        Acc(vec![EMPTY_CELL; len])
    }

    fn clear(&mut self) {
        self.0.fill(EMPTY_CELL);
    }

    fn reset(&mut self, i: usize) {
        self.0[i] = EMPTY_CELL;
    }

    /// The sums at position `i` as the values of the pair.
    fn values(&self, i: usize) -> Values {
        let c = &self.0[i];
        Values {
            cost: 0.0,
            left: c.left,
            right: c.right,
            best: c.sum + c.best,
            leaf: c.leaf,
        }
    }

    /// Adds child values at position `i`.
    #[inline]
    fn add(&mut self, i: usize, first: bool, last: bool, child: &Values) {
        let c = &mut self.0[i];
        c.sum += child.cost;
        c.left += if first { child.left } else { child.cost };
        c.right += if last { child.right } else { child.cost };
        let cand = child.best - child.cost;
        if cand < c.best {
            c.best = cand;
            c.leaf = child.leaf;
        }
    }
}

/// The values of one pair that its parents need.
#[derive(Clone, Copy)]
struct Values {
    cost: f64,
    left: f64,
    right: f64,
    best: f64,
    leaf: u32,
}

impl Values {
    /// The values of a one-node side `node`: no relevant subtrees, the path is the node.
    fn single(node: usize) -> Self {
        Values {
            cost: 0.0,
            left: 0.0,
            right: 0.0,
            best: 0.0,
            leaf: node as u32,
        }
    }
}

/// The strategy matrix: `code[v * m + w]` for the pair (F_v, G_w) (unused for pairs where one
/// side is a single node). `predicted` receives the root pair's cost.
pub(crate) fn compute(f: &TreeIndex, g: &TreeIndex, predicted: Option<&mut f64>) -> Vec<u32> {
    let (n, m) = (f.n, g.n);
    let mut code = vec![0u32; n * m];
    let (f_first, f_last) = (&f.first_child, &f.last_child);
    let (g_first, g_last) = (&g.first_child, &g.last_child);
    // F-side accumulators, one row per node with a finished child; freed rows are reused
    let mut rows: Vec<Option<Acc>> = vec![None; n];
    let mut pool: Vec<Acc> = Vec::new();
    // G-side accumulators for the current v, one slot per G node
    let mut slots = Acc::new(m);
    // this row's values, folded into the parent's row when the row is done
    let mut row: Vec<Values> = vec![Values::single(0); m];
    let budget = n as f64 * m as f64;
    let mut root_cost = 0.0;

    for &v in &f.heavy_first_post {
        let sv = f.size[v] as f64;
        match rows[v].take() {
            // a leaf of F: the one-node function against every G_w; its G-side sums are
            // never needed (every pair (v, ·) is a one-node pair)
            None => {
                for (w, slot) in row.iter_mut().enumerate() {
                    let cost = if g.size[w] == 1 {
                        1.0
                    } else {
                        g.size[w] as f64
                    };
                    *slot = Values {
                        cost,
                        ..Values::single(v)
                    };
                }
            }
            Some(acc_f) => {
                for &w in &g.left.post_to_pre {
                    let sw = g.size[w] as f64;
                    // F-side sums of (v, w): over the relevant subtrees of v's paths
                    let fv = acc_f.values(w);
                    let (cost, gw) = if g.size[w] == 1 {
                        (sv, Values::single(w))
                    } else {
                        let gw = slots.values(w);
                        slots.reset(w);
                        // candidates in a fixed order; ties keep the earlier one
                        let mut best = sv * g.count_left[w] + fv.left;
                        let mut choice = f.lld[v] as u32;
                        let c = sv * g.count_right[w] + fv.right;
                        if c < best {
                            best = c;
                            choice = f.rld[v] as u32;
                        }
                        let c = sw * f.count_left[v] + gw.left;
                        if c < best {
                            best = c;
                            choice = IN_G | g.lld[w] as u32;
                        }
                        let c = sw * f.count_right[v] + gw.right;
                        if c < best {
                            best = c;
                            choice = IN_G | g.rld[w] as u32;
                        }
                        // the all-path function keeps a (size of the other subtree)² table
                        if sw * sw <= budget {
                            let c = sv * g.count_all[w]
                                + 2.0 * (g.count_all[w] + g.count_desc[w])
                                + fv.best;
                            if c < best {
                                best = c;
                                choice = fv.leaf;
                            }
                        }
                        if sv * sv <= budget {
                            let c = sw * f.count_all[v]
                                + 2.0 * (f.count_all[v] + f.count_desc[v])
                                + gw.best;
                            if c < best {
                                best = c;
                                choice = IN_G | gw.leaf;
                            }
                        }
                        code[v * m + w] = choice;
                        (best, gw)
                    };
                    row[w] = Values { cost, ..fv };
                    // fold (v, w) into w's parent slot (G-side sums for (v, parent(w)))
                    let p = g.parent[w];
                    if p != NONE {
                        slots.add(p, g_first[w], g_last[w], &Values { cost, ..gw });
                    }
                }
                pool.push(acc_f);
            }
        }
        if v == 0 {
            root_cost = row[0].cost;
        }
        // fold the row into v's parent row (F-side sums for (parent(v), ·))
        let p = f.parent[v];
        if p != NONE {
            let acc = rows[p].get_or_insert_with(|| match pool.pop() {
                Some(mut a) => {
                    a.clear();
                    a
                }
                None => Acc::new(m),
            });
            for (w, values) in row.iter().enumerate() {
                acc.add(w, f_first[v], f_last[v], values);
            }
        }
    }
    if let Some(p) = predicted {
        *p = root_cost;
    }
    code
}

/// A strategy with an arbitrary path per pair (side and leaf drawn from a hash of `seed`, v
/// and w), for testing: the distance must not depend on the paths chosen.
pub(crate) fn random(f: &TreeIndex, g: &TreeIndex, seed: u64) -> Vec<u32> {
    let (n, m) = (f.n, g.n);
    let mut code = vec![0u32; n * m];
    for v in 0..n {
        for w in 0..m {
            let mut h = mix(seed ^ mix((v as u64) << 32 | w as u64));
            let in_g = h & 1 == 1;
            let t = if in_g { g } else { f };
            // random walk down to a leaf
            let mut u = if in_g { w } else { v };
            while t.size[u] > 1 {
                h = mix(h);
                let kids = t.kids(u);
                u = kids[(h % kids.len() as u64) as usize];
            }
            code[v * m + w] = if in_g { IN_G | u as u32 } else { u as u32 };
        }
    }
    code
}

/// SplitMix64's finaliser: a cheap, well-mixed hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
