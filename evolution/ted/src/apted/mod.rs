//! APTED, the all-path tree edit distance algorithm of Pawlik & Augsten ("Efficient
//! computation of the tree edit distance", ACM TODS 40(1), 2015; "Tree edit distance: robust
//! and memory-efficient", Information Systems 56, 2016). Written from the papers, in-house.
//!
//! Two phases:
//! 1. `strategy`: for every pair of subtrees (F_v, G_w), the root-leaf path (in F_v or in
//!    G_w; leftmost, rightmost or any other) whose decomposition needs the fewest
//!    subproblems, by a dynamic program over all pairs (O(n·m) time and memory).
//! 2. The general decomposition (`gted`): for the chosen path, first solve every
//!    relevant subtree (hanging off the path) against the other subtree, then run a
//!    single-path function that fills the distances of all path nodes against all nodes of
//!    the other subtree: `spf` (one-node trees; leftmost and rightmost paths, Zhang–Shasha
//!    style) or `spfa` (any path, forests shrinking from both sides).
//!
//! The decomposition runs on an explicit task stack, so deep trees never recurse. Memory:
//! the n×m distance and strategy matrices plus tables of at most n·m cells (the all-path
//! function is only chosen where its (size of the other subtree)² table fits in n·m).

mod spf;
mod spfa;
mod strategy;

use crate::cost::{CostModel, check};
use crate::error::TedError;
use crate::index::{IndexedTree, NONE, TreeIndex};
use crate::options::TedOptions;
use crate::tree::Tree;

/// The tree edit distance by APTED, with the default [`TedOptions`].
///
/// ```
/// let a = ted::parse_bracket("{a{b}{c}}").unwrap();
/// let b = ted::parse_bracket("{a{b{d}}}").unwrap();
/// assert_eq!(ted::apted(&a, &b, &ted::UnitCost).unwrap(), 2.0);
/// ```
pub fn apted<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
) -> Result<f64, TedError> {
    let (i1, i2) = (TreeIndex::new(t1), TreeIndex::new(t2));
    compute(
        &i1,
        t1.labels(),
        &i2,
        t2.labels(),
        cost,
        &TedOptions::default(),
    )
}

/// The tree edit distance by APTED between two pre-indexed trees (no per-call indexing).
pub fn apted_indexed<L, C: CostModel<L> + ?Sized>(
    t1: &IndexedTree<L>,
    t2: &IndexedTree<L>,
    cost: &C,
    options: &TedOptions,
) -> Result<f64, TedError> {
    compute(
        t1.index(),
        t1.tree().labels(),
        t2.index(),
        t2.tree().labels(),
        cost,
        options,
    )
}

/// Cells of the n×m matrices APTED keeps (distances and strategy, counted as 1.5 cells per
/// pair) plus the largest single-path table.
fn cells_needed(n: usize, m: usize) -> u128 {
    let nm = n as u128 * m as u128;
    nm + nm / 2 + 2 * (n as u128 + 1) * (m as u128 + 1)
}

/// What one APTED run did: how often each single-path function ran and how many
/// subproblems (table cells) the chosen strategy predicted.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Runs of the one-node function.
    pub spf1: usize,
    /// Runs of the leftmost-path function.
    pub spf_left: usize,
    /// Runs of the rightmost-path function.
    pub spf_right: usize,
    /// Runs of the all-path function (any other path).
    pub spf_all: usize,
    /// Predicted subproblems of the strategy for the root pair (0 when a tree is one node).
    pub predicted: f64,
}

/// [`apted_indexed`] that also reports what the run did.
pub fn apted_with_stats<L, C: CostModel<L> + ?Sized>(
    t1: &IndexedTree<L>,
    t2: &IndexedTree<L>,
    cost: &C,
    options: &TedOptions,
) -> Result<(f64, Stats), TedError> {
    let mut stats = Stats::default();
    let d = compute_with(
        t1.index(),
        t1.tree().labels(),
        t2.index(),
        t2.tree().labels(),
        cost,
        options,
        Plan::Optimal,
        &mut stats,
    )?;
    Ok((d, stats))
}

/// APTED with an arbitrary (seeded pseudo-random) path for every subtree pair instead of the
/// optimal one. Slower, same distance: for testing the single-path functions on paths the
/// optimal strategy rarely picks.
#[doc(hidden)]
pub fn apted_random_paths<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
    seed: u64,
) -> Result<(f64, Stats), TedError> {
    let (i1, i2) = (TreeIndex::new(t1), TreeIndex::new(t2));
    let mut stats = Stats::default();
    let d = compute_with(
        &i1,
        t1.labels(),
        &i2,
        t2.labels(),
        cost,
        &TedOptions::default(),
        Plan::Random(seed),
        &mut stats,
    )?;
    Ok((d, stats))
}

/// Which strategy to run.
#[derive(Clone, Copy)]
enum Plan {
    Optimal,
    Random(u64),
}

fn compute<L, C: CostModel<L> + ?Sized>(
    f: &TreeIndex,
    lf: &[L],
    g: &TreeIndex,
    lg: &[L],
    cost: &C,
    options: &TedOptions,
) -> Result<f64, TedError> {
    compute_with(
        f,
        lf,
        g,
        lg,
        cost,
        options,
        Plan::Optimal,
        &mut Stats::default(),
    )
}

#[allow(clippy::too_many_arguments)]
fn compute_with<L, C: CostModel<L> + ?Sized>(
    f: &TreeIndex,
    lf: &[L],
    g: &TreeIndex,
    lg: &[L],
    cost: &C,
    options: &TedOptions,
    plan: Plan,
    stats: &mut Stats,
) -> Result<f64, TedError> {
    let (n, m) = (f.n, g.n);
    let cells = cells_needed(n, m);
    if cells > options.max_cells as u128 || n >= (1 << 31) || m >= (1 << 31) {
        return Err(TedError::TooLarge {
            n,
            m,
            cells,
            limit: options.max_cells,
        });
    }
    let del_f: Vec<f64> = lf
        .iter()
        .map(|l| check("delete", cost.del(l)))
        .collect::<Result<_, _>>()?;
    let ins_g: Vec<f64> = lg
        .iter()
        .map(|l| check("insert", cost.ins(l)))
        .collect::<Result<_, _>>()?;
    // tiny trees: the single-node function is the whole answer
    let ctx = Ctx {
        f,
        g,
        lf,
        lg,
        cost,
        del_sum_f: subtree_sums(f, &del_f),
        ins_sum_g: subtree_sums(g, &ins_g),
        del_f,
        ins_g,
    };
    let mut d = vec![0.0; n * m];
    let strategy = match plan {
        _ if n == 1 || m == 1 => Vec::new(),
        Plan::Optimal => strategy::compute(f, g, Some(&mut stats.predicted)),
        Plan::Random(seed) => strategy::random(f, g, seed),
    };
    let mut scratch = Scratch::default();
    gted(&ctx, &mut d, &strategy, &mut scratch, stats)?;
    Ok(d[0])
}

/// Σ of `cost` over each subtree.
fn subtree_sums(t: &TreeIndex, cost: &[f64]) -> Vec<f64> {
    let mut sums = cost.to_vec();
    for v in (1..t.n).rev() {
        let p = t.parent[v];
        sums[p] += sums[v];
    }
    sums
}

/// What one distance computation shares, read-only: the two trees and per-node costs.
pub(crate) struct Ctx<'a, L, C: ?Sized> {
    f: &'a TreeIndex,
    g: &'a TreeIndex,
    lf: &'a [L],
    lg: &'a [L],
    cost: &'a C,
    del_f: Vec<f64>,
    ins_g: Vec<f64>,
    del_sum_f: Vec<f64>,
    ins_sum_g: Vec<f64>,
}

/// The distance matrix `TED(F_x, G_y)` as seen from a [`View`]: `data[x * sx + y * sy]`
/// (row-major n×m for [`Normal`], transposed for [`Swapped`]).
pub(crate) struct DMat<'d> {
    data: &'d mut [f64],
    sx: usize,
    sy: usize,
}

impl<'d> DMat<'d> {
    /// The matrix seen from the first tree (`swapped == false`) or from the second.
    fn new(data: &'d mut [f64], m: usize, swapped: bool) -> Self {
        if swapped {
            DMat { data, sx: 1, sy: m }
        } else {
            DMat { data, sx: m, sy: 1 }
        }
    }
    /// TED(F_x, G_y).
    #[inline(always)]
    pub fn get(&self, x: usize, y: usize) -> f64 {
        self.data[x * self.sx + y * self.sy]
    }
    /// Stores TED(F_x, G_y).
    #[inline(always)]
    pub fn set(&mut self, x: usize, y: usize, value: f64) {
        self.data[x * self.sx + y * self.sy] = value;
    }
}

/// `min` for values known not to be NaN (every cost is checked), without the NaN handling
/// of `f64::min` in the innermost loops.
#[inline(always)]
pub(crate) fn min2(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// Reusable buffers of the single-path functions.
#[derive(Default)]
pub(crate) struct Scratch {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub e: Vec<f64>,
    pub u: Vec<usize>,
    pub u2: Vec<usize>,
    pub u3: Vec<usize>,
    pub u4: Vec<usize>,
    pub entries: Vec<spfa::Entry>,
    pub starts: Vec<usize>,
    pub entries2: Vec<spfa::Entry>,
    pub starts2: Vec<usize>,
}

/// A single-path problem seen from the tree that holds the path ("F") and the other tree
/// ("G"). [`Normal`] is the problem as given; [`Swapped`] puts the second tree first, with
/// insertions and deletions exchanged, so every single-path function is written once.
pub(crate) trait View<'t> {
    /// The tree holding the path.
    fn f(&self) -> &'t TreeIndex;
    /// The other tree.
    fn g(&self) -> &'t TreeIndex;
    /// Cost of removing F-node `x`.
    fn del(&self, x: usize) -> f64;
    /// Cost of adding G-node `y`.
    fn ins(&self, y: usize) -> f64;
    /// Σ [`ins`](Self::ins) over G_y.
    fn ins_sum(&self, y: usize) -> f64;
    /// Cost of mapping F-node `x` to G-node `y`.
    fn ren(&self, x: usize, y: usize) -> Result<f64, TedError>;
}

/// The problem as given: F = first tree.
pub(crate) struct Normal<'c, 'a, L, C: ?Sized>(&'c Ctx<'a, L, C>);
/// The problem mirrored: F = second tree.
pub(crate) struct Swapped<'c, 'a, L, C: ?Sized>(&'c Ctx<'a, L, C>);

impl<'a, L, C: CostModel<L> + ?Sized> View<'a> for Normal<'_, 'a, L, C> {
    #[inline(always)]
    fn f(&self) -> &'a TreeIndex {
        self.0.f
    }
    #[inline(always)]
    fn g(&self) -> &'a TreeIndex {
        self.0.g
    }
    #[inline(always)]
    fn del(&self, x: usize) -> f64 {
        self.0.del_f[x]
    }
    #[inline(always)]
    fn ins(&self, y: usize) -> f64 {
        self.0.ins_g[y]
    }
    #[inline(always)]
    fn ins_sum(&self, y: usize) -> f64 {
        self.0.ins_sum_g[y]
    }
    #[inline(always)]
    fn ren(&self, x: usize, y: usize) -> Result<f64, TedError> {
        check("rename", self.0.cost.ren(&self.0.lf[x], &self.0.lg[y]))
    }
}

// the swap is the point: the path tree is the second tree
#[allow(clippy::misnamed_getters)]
impl<'a, L, C: CostModel<L> + ?Sized> View<'a> for Swapped<'_, 'a, L, C> {
    #[inline(always)]
    fn f(&self) -> &'a TreeIndex {
        self.0.g
    }
    #[inline(always)]
    fn g(&self) -> &'a TreeIndex {
        self.0.f
    }
    #[inline(always)]
    fn del(&self, x: usize) -> f64 {
        self.0.ins_g[x]
    }
    #[inline(always)]
    fn ins(&self, y: usize) -> f64 {
        self.0.del_f[y]
    }
    #[inline(always)]
    fn ins_sum(&self, y: usize) -> f64 {
        self.0.del_sum_f[y]
    }
    #[inline(always)]
    fn ren(&self, x: usize, y: usize) -> Result<f64, TedError> {
        check("rename", self.0.cost.ren(&self.0.lf[y], &self.0.lg[x]))
    }
}

/// One step of the decomposition.
enum Task {
    /// Fill TED(F_x, G_y) for all x in F_v, y in G_w.
    Solve(usize, usize),
    /// Run the single-path function for the path from `v` (or `w`) down to `leaf`.
    Path {
        v: usize,
        w: usize,
        in_g: bool,
        leaf: usize,
    },
}

/// The general decomposition, iteratively.
fn gted<L, C: CostModel<L> + ?Sized>(
    ctx: &Ctx<'_, L, C>,
    d: &mut [f64],
    strategy: &[u32],
    scratch: &mut Scratch,
    stats: &mut Stats,
) -> Result<(), TedError> {
    let (f, g, m) = (ctx.f, ctx.g, ctx.g.n);
    let mut stack = vec![Task::Solve(0, 0)];
    while let Some(task) = stack.pop() {
        match task {
            Task::Solve(v, w) => {
                if f.size[v] == 1 {
                    stats.spf1 += 1;
                    spf::spf1(&Normal(ctx), &mut DMat::new(d, m, false), v, w, scratch)?;
                    continue;
                }
                if g.size[w] == 1 {
                    stats.spf1 += 1;
                    spf::spf1(&Swapped(ctx), &mut DMat::new(d, m, true), w, v, scratch)?;
                    continue;
                }
                let code = strategy[v * m + w];
                let in_g = code & strategy::IN_G != 0;
                let leaf = (code & !strategy::IN_G) as usize;
                stack.push(Task::Path { v, w, in_g, leaf });
                let (t, top) = if in_g { (g, w) } else { (f, v) };
                // every subtree hanging off the path top..leaf
                let mut below = NONE;
                let mut u = leaf;
                loop {
                    for &c in t.kids(u) {
                        if c != below {
                            stack.push(if in_g {
                                Task::Solve(v, c)
                            } else {
                                Task::Solve(c, w)
                            });
                        }
                    }
                    if u == top {
                        break;
                    }
                    below = u;
                    u = t.parent[u];
                }
            }
            Task::Path { v, w, in_g, leaf } => {
                if in_g {
                    run_path(
                        &Swapped(ctx),
                        &mut DMat::new(d, m, true),
                        w,
                        v,
                        leaf,
                        scratch,
                        stats,
                    )?;
                } else {
                    run_path(
                        &Normal(ctx),
                        &mut DMat::new(d, m, false),
                        v,
                        w,
                        leaf,
                        scratch,
                        stats,
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Dispatches a path to the cheapest single-path function that handles it.
fn run_path<'t, V: View<'t>>(
    view: &V,
    dm: &mut DMat<'_>,
    v: usize,
    w: usize,
    leaf: usize,
    scratch: &mut Scratch,
    stats: &mut Stats,
) -> Result<(), TedError> {
    if leaf == view.f().lld[v] {
        stats.spf_left += 1;
        spf::spf_lr(view, dm, v, w, false, scratch)
    } else if leaf == view.f().rld[v] {
        stats.spf_right += 1;
        spf::spf_lr(view, dm, v, w, true, scratch)
    } else {
        stats.spf_all += 1;
        spfa::spfa(view, dm, v, w, leaf, scratch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FnCost, PerOpCost, UnitCost, parse_bracket};

    #[test]
    fn invalid_costs_are_errors_not_answers() {
        let a = parse_bracket("{a{b}{c}}").unwrap();
        let b = parse_bracket("{x{y}}").unwrap();
        let neg = PerOpCost {
            del: -1.0,
            ins: 1.0,
            ren: 1.0,
        };
        assert!(matches!(
            apted(&a, &b, &neg),
            Err(TedError::InvalidCost { op: "delete", .. })
        ));
        let inf = PerOpCost {
            del: 1.0,
            ins: f64::INFINITY,
            ren: 1.0,
        };
        assert!(matches!(
            apted(&a, &b, &inf),
            Err(TedError::InvalidCost { op: "insert", .. })
        ));
        let nan = PerOpCost {
            del: 1.0,
            ins: 1.0,
            ren: f64::NAN,
        };
        assert!(matches!(
            apted(&a, &b, &nan),
            Err(TedError::InvalidCost { op: "rename", .. })
        ));
        // a rename that only fails for some pairs is still caught
        let picky = FnCost::new(
            |_: &String| 1.0,
            |_: &String| 1.0,
            |x: &String, y: &String| {
                if x == "c" && y == "y" {
                    -0.5
                } else {
                    f64::from(u8::from(x != y))
                }
            },
        );
        assert!(
            matches!(apted(&a, &b, &picky), Err(TedError::InvalidCost { op: "rename", value }) if value == -0.5)
        );
    }

    #[test]
    fn the_size_limit_is_an_error() {
        let a = parse_bracket("{a{b}{c}}").unwrap();
        let tiny = TedOptions { max_cells: 8 };
        let (ia, ib) = (IndexedTree::new(a.clone()), IndexedTree::new(a));
        let err = apted_indexed(&ia, &ib, &UnitCost, &tiny).unwrap_err();
        assert!(
            matches!(
                err,
                TedError::TooLarge {
                    n: 3,
                    m: 3,
                    limit: 8,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("max_cells"));
    }

    #[test]
    fn one_node_trees() {
        let one = parse_bracket("{a}").unwrap();
        let many = parse_bracket("{b{a}{c{a}}}").unwrap();
        assert_eq!(apted(&one, &one, &UnitCost).unwrap(), 0.0);
        // keep `a` (mapped to either a), insert the other three
        assert_eq!(apted(&one, &many, &UnitCost).unwrap(), 3.0);
        assert_eq!(apted(&many, &one, &UnitCost).unwrap(), 3.0);
        let (d, stats) = apted_with_stats(
            &IndexedTree::new(one.clone()),
            &IndexedTree::new(many),
            &UnitCost,
            &TedOptions::default(),
        )
        .unwrap();
        assert_eq!((d, stats.spf1, stats.predicted), (3.0, 1, 0.0));
    }
}
