//! Zhang & Shasha (1989), "Simple fast algorithms for the editing distance between trees and
//! related problems", SIAM J. Comput. 18(6). The classic keyroot dynamic program.
//!
//! Kept deliberately plain and separate from [`apted`](mod@crate::apted) (its own postorder
//! indexing, no shared code) so the two can check each other. Time O(n·m·min(depth₁,
//! leaves₁)·min(depth₂, leaves₂)); memory two n×m tables; no recursion.

use crate::cost::{CostModel, check};
use crate::error::TedError;
use crate::options::TedOptions;
use crate::tree::Tree;

/// A tree in postorder with leftmost-leaf descendants and keyroots.
struct Post<'a, L> {
    /// Labels in postorder.
    labels: Vec<&'a L>,
    /// `lml[i]`: postorder index of the leftmost leaf descendant of node `i`.
    lml: Vec<usize>,
    /// Keyroots in increasing postorder: the root and every node with a left sibling.
    keyroots: Vec<usize>,
}

impl<'a, L> Post<'a, L> {
    fn new(tree: &'a Tree<L>) -> Self {
        let n = tree.len();
        // depth (root 0) and leftmost leaf, both in preorder indices
        let mut depth = vec![0usize; n];
        for v in 1..n {
            // parents precede children in preorder
            depth[v] = tree.parent(v).map_or(0, |p| depth[p] + 1);
        }
        let mut leftmost_leaf = vec![0usize; n];
        for v in (0..n).rev() {
            leftmost_leaf[v] = if tree.is_leaf(v) {
                v
            } else {
                leftmost_leaf[v + 1]
            };
        }
        let post = |v: usize| v - depth[v] + tree.size(v) - 1;
        let mut order = vec![0usize; n];
        let mut lml = vec![0usize; n];
        let mut keyroots = Vec::new();
        for (v, &leaf) in leftmost_leaf.iter().enumerate() {
            let i = post(v);
            order[i] = v;
            lml[i] = post(leaf);
            // a keyroot: the root, or not the first child of its parent
            if tree.parent(v).is_none_or(|p| p + 1 != v) {
                keyroots.push(i);
            }
        }
        keyroots.sort_unstable();
        let labels = order.iter().map(|&v| tree.label(v)).collect();
        Post {
            labels,
            lml,
            keyroots,
        }
    }
}

/// The tree edit distance by Zhang–Shasha.
///
/// ```
/// let a = ted::parse_bracket("{f{d{a}{c{b}}}{e}}").unwrap();
/// let b = ted::parse_bracket("{f{c{d{a}{b}}}{e}}").unwrap();
/// assert_eq!(ted::zhang_shasha(&a, &b, &ted::UnitCost).unwrap(), 2.0);
/// ```
pub fn zhang_shasha<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
) -> Result<f64, TedError> {
    zhang_shasha_with(t1, t2, cost, &TedOptions::default())
}

/// [`zhang_shasha`] with explicit options (the table-size limit).
pub fn zhang_shasha_with<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
    options: &TedOptions,
) -> Result<f64, TedError> {
    let (n, m) = (t1.len(), t2.len());
    let cells = 2 * (n as u128 + 1) * (m as u128 + 1);
    if cells > options.max_cells as u128 {
        return Err(TedError::TooLarge {
            n,
            m,
            cells,
            limit: options.max_cells,
        });
    }
    let a = Post::new(t1);
    let b = Post::new(t2);
    let del: Vec<f64> = a
        .labels
        .iter()
        .map(|l| check("delete", cost.del(l)))
        .collect::<Result<_, _>>()?;
    let ins: Vec<f64> = b
        .labels
        .iter()
        .map(|l| check("insert", cost.ins(l)))
        .collect::<Result<_, _>>()?;

    // treedist[i * m + j] = d(T1[i], T2[j]) for postorder i, j
    let mut treedist = vec![0.0f64; n * m];
    // forest distances; row stride m + 1
    let stride = m + 1;
    let mut fd = vec![0.0f64; (n + 1) * stride];
    for &k1 in &a.keyroots {
        for &k2 in &b.keyroots {
            let (l1, l2) = (a.lml[k1], b.lml[k2]);
            // fd[(x + 1) * stride + (y + 1)] is the distance between forests
            // T1[l1..=x] and T2[l2..=y]; index 0 is the empty forest.
            let rows = k1 - l1 + 1;
            let cols = k2 - l2 + 1;
            fd[0] = 0.0;
            for x in 0..rows {
                fd[(x + 1) * stride] = fd[x * stride] + del[l1 + x];
            }
            for y in 0..cols {
                fd[y + 1] = fd[y] + ins[l2 + y];
            }
            for x in 0..rows {
                let i = l1 + x;
                for y in 0..cols {
                    let j = l2 + y;
                    let remove = fd[x * stride + y + 1] + del[i];
                    let insert = fd[(x + 1) * stride + y] + ins[j];
                    let value = if a.lml[i] == l1 && b.lml[j] == l2 {
                        // both forests are whole trees: map their roots
                        let ren = check("rename", cost.ren(a.labels[i], b.labels[j]))?;
                        let v = remove.min(insert).min(fd[x * stride + y] + ren);
                        treedist[i * m + j] = v;
                        v
                    } else {
                        let before = (a.lml[i] - l1) * stride + (b.lml[j] - l2);
                        remove.min(insert).min(fd[before] + treedist[i * m + j])
                    };
                    fd[(x + 1) * stride + y + 1] = value;
                }
            }
        }
    }
    Ok(treedist[(n - 1) * m + (m - 1)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PerOpCost, UnitCost, parse_bracket};

    fn zs(a: &str, b: &str) -> f64 {
        zhang_shasha(
            &parse_bracket(a).unwrap(),
            &parse_bracket(b).unwrap(),
            &UnitCost,
        )
        .unwrap()
    }

    #[test]
    fn hand_checked_examples() {
        assert_eq!(zs("{a}", "{a}"), 0.0);
        assert_eq!(zs("{a}", "{b}"), 1.0);
        assert_eq!(zs("{a{b}{c}}", "{a{b{d}}}"), 2.0);
        assert_eq!(zs("{f{d{a}{c{b}}}{e}}", "{f{c{d{a}{b}}}{e}}"), 2.0);
        // delete the middle node of a chain
        assert_eq!(zs("{a{b{c}}}", "{a{c}}"), 1.0);
        // chain of 4 vs star of 4: root + one node map
        assert_eq!(zs("{a{a{a{a}}}}", "{a{a}{a}{a}}"), 4.0);
    }

    #[test]
    fn custom_costs_follow_the_cheapest_script() {
        let t1 = parse_bracket("{b}").unwrap();
        let t2 = parse_bracket("{c{a}}").unwrap();
        // rename b→c (0.5) + insert a (0.1); the python apted port under-counts this as 0.4
        let cost = PerOpCost {
            del: 1.0,
            ins: 0.1,
            ren: 0.5,
        };
        let d = zhang_shasha(&t1, &t2, &cost).unwrap();
        assert!((d - 0.6).abs() < 1e-12, "{d}");
    }

    #[test]
    fn invalid_costs_and_huge_inputs_are_errors() {
        let t = parse_bracket("{a{b}}").unwrap();
        let bad = PerOpCost {
            del: -1.0,
            ins: 1.0,
            ren: 1.0,
        };
        assert!(matches!(
            zhang_shasha(&t, &t, &bad),
            Err(TedError::InvalidCost { op: "delete", .. })
        ));
        let nan = PerOpCost {
            del: 1.0,
            ins: 1.0,
            ren: f64::NAN,
        };
        let u = parse_bracket("{c{d}}").unwrap();
        assert!(matches!(
            zhang_shasha(&t, &u, &nan),
            Err(TedError::InvalidCost { op: "rename", .. })
        ));
        let tiny = TedOptions { max_cells: 10 };
        assert!(matches!(
            zhang_shasha_with(&t, &u, &UnitCost, &tiny),
            Err(TedError::TooLarge { .. })
        ));
    }
}
