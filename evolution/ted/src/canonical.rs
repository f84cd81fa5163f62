//! Canonical sibling order ([`canonical`]): the children of every node sorted by a key that
//! depends only on their subtree's content, so two trees that differ only in sibling order
//! (MJCF lists child bodies in arbitrary order) become identical, and the ordered tree edit
//! distance between them is 0.
//!
//! The key is AHU-style (Aho, Hopcroft & Ullman's tree isomorphism ranks): nodes are ranked
//! level by level from the leaves up, a node's rank ordering its (label, sorted child keys)
//! among the nodes of the same height; a child's key is (height, rank). Everything is
//! iterative, O(n log n) label comparisons.

use crate::tree::Tree;

/// A node's sort item: its label key, its sorted child keys, the node.
type Item<'k, K> = (&'k K, Vec<(usize, usize)>, usize);

/// The subtree key of every node: (height, rank among nodes of that height), comparing
/// labels by `label(l)`.
fn keys<L, K: Ord + ?Sized>(tree: &Tree<L>, label: impl Fn(&L) -> &K) -> Vec<(usize, usize)> {
    let n = tree.len();
    let mut height = vec![0usize; n];
    for v in (0..n).rev() {
        height[v] = tree.children(v).map(|c| height[c] + 1).max().unwrap_or(0);
    }
    let max_h = height.iter().copied().max().unwrap_or(0);
    let mut by_height: Vec<Vec<usize>> = vec![Vec::new(); max_h + 1];
    for v in 0..n {
        by_height[height[v]].push(v);
    }
    let mut key = vec![(0usize, 0usize); n];
    for (h, nodes) in by_height.iter().enumerate() {
        // (label, sorted child keys) for each node of this height
        let mut items: Vec<Item<'_, K>> = nodes
            .iter()
            .map(|&v| {
                let mut kids: Vec<(usize, usize)> = tree.children(v).map(|c| key[c]).collect();
                kids.sort_unstable();
                (label(tree.label(v)), kids, v)
            })
            .collect();
        items.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
        let mut rank = 0;
        for i in 0..items.len() {
            if i > 0 && (items[i - 1].0, &items[i - 1].1) != (items[i].0, &items[i].1) {
                rank += 1;
            }
            key[items[i].2] = (h, rank);
        }
    }
    key
}

/// The tree with every node's children sorted by subtree content (see the module docs).
/// Isomorphic trees (equal up to sibling order) give equal results.
///
/// ```
/// let a = ted::parse_bracket("{r{b{x}}{a}{b}}").unwrap();
/// let b = ted::parse_bracket("{r{b}{a}{b{x}}}").unwrap();
/// assert_eq!(ted::canonical(&a), ted::canonical(&b));
/// ```
pub fn canonical<L: Ord + Clone>(tree: &Tree<L>) -> Tree<L> {
    canonical_by(tree, |l| l)
}

/// [`canonical`] comparing labels by a part of them (`key`), so the rest of a label (an
/// index, a name) travels along without influencing the order. Siblings with equal keys and
/// equal subtrees keep their relative order.
pub fn canonical_by<L: Clone, K: Ord + ?Sized>(tree: &Tree<L>, key: impl Fn(&L) -> &K) -> Tree<L> {
    let key = keys(tree, key);
    tree.reorder_children(|_, kids| kids.sort_by_key(|&c| key[c]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{UnitCost, apted, parse_bracket, to_bracket};

    #[test]
    fn sibling_order_disappears() {
        let a = parse_bracket("{t{l{s{f}}}{r{s{f}{g}}}{h}}").unwrap();
        let b = parse_bracket("{t{h}{r{s{g}{f}}}{l{s{f}}}}").unwrap();
        assert_ne!(apted(&a, &b, &UnitCost).unwrap(), 0.0);
        let (ca, cb) = (canonical(&a), canonical(&b));
        assert_eq!(ca, cb);
        assert_eq!(apted(&ca, &cb, &UnitCost).unwrap(), 0.0);
        // leaves first (height), then by label
        assert_eq!(to_bracket(&ca), "{t{h}{l{s{f}}}{r{s{f}{g}}}}");
    }

    #[test]
    fn non_isomorphic_trees_stay_apart() {
        let a = canonical(&parse_bracket("{r{a{b}}{a}}").unwrap());
        let b = canonical(&parse_bracket("{r{a}{a}{b}}").unwrap());
        assert_ne!(a, b);
        // b must leave a's subtree: delete and re-insert it (or a), 2 operations
        assert_eq!(apted(&a, &b, &UnitCost).unwrap(), 2.0);
    }

    #[test]
    fn deep_trees_are_fine() {
        let n = 20_000;
        let text = "{x{y}".repeat(n) + &"}".repeat(n);
        let t = parse_bracket(&text).unwrap();
        let c = canonical(&t);
        assert_eq!(c.len(), t.len());
        // at each level the leaf y (height 0) comes before the deeper x
        assert_eq!(c.labels()[1], "y");
    }
}
