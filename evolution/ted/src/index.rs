//! The structural index APTED works on ([`TreeIndex`]): node orders, leftmost/rightmost leaves,
//! keyroots and the subproblem counts of the strategy, computed once per tree and
//! independent of labels and costs. [`IndexedTree`] pairs a tree with its index so repeated
//! pairwise distances do not rebuild it.
//!
//! Node ids are left-to-right preorder positions (as in [`Tree`]). Other orders:
//! right-to-left preorder `preR(v) = n−1−postL(v)`, left-to-right postorder
//! `postL(v) = v − depth(v) + size(v) − 1`, right-to-left postorder `postR(v) = n−1−v`.

use crate::tree::Tree;

/// Sentinel for "no node".
pub(crate) const NONE: usize = usize::MAX;

/// One traversal orientation (left-to-right or right-to-left) of a tree, as Zhang–Shasha-style
/// single-path functions need it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Orientation {
    /// Postorder position → preorder id.
    pub post_to_pre: Vec<usize>,
    /// Preorder id → postorder position.
    pub pre_to_post: Vec<usize>,
    /// Postorder position → postorder position of the first leaf (in this orientation) of its
    /// subtree.
    pub lml: Vec<usize>,
    /// Keyroots in increasing postorder: the root and every node that is not the first child
    /// (in this orientation) of its parent.
    pub keyroots: Vec<usize>,
}

/// Label-free structure of one tree, as used by [`apted`](mod@crate::apted).
#[derive(Debug, Clone, Default)]
pub struct TreeIndex {
    pub(crate) n: usize,
    pub(crate) size: Vec<usize>,
    pub(crate) parent: Vec<usize>,
    /// Children of `v` are `children[child_start[v]..child_start[v + 1]]`, left to right.
    pub(crate) child_start: Vec<usize>,
    pub(crate) children: Vec<usize>,
    /// Whether each node is the first (last) child of its parent (the root is neither).
    pub(crate) first_child: Vec<bool>,
    pub(crate) last_child: Vec<bool>,
    /// Preorder id → right-to-left preorder position, and back.
    pub(crate) pre_r: Vec<usize>,
    pub(crate) pre_r_to_l: Vec<usize>,
    /// Leftmost and rightmost leaf of each subtree (preorder ids).
    pub(crate) lld: Vec<usize>,
    pub(crate) rld: Vec<usize>,
    pub(crate) left: Orientation,
    pub(crate) right: Orientation,
    /// A postorder that visits each node's largest child first: iterating over it, at most
    /// log₂(n) + 1 ancestors have some but not all children done (the strategy keeps a row
    /// for each).
    pub(crate) heavy_first_post: Vec<usize>,
    /// Number of left-relevant subforests of each subtree (Σ of its left keyroots' sizes).
    pub(crate) count_left: Vec<f64>,
    /// Number of right-relevant subforests of each subtree.
    pub(crate) count_right: Vec<f64>,
    /// Number of all relevant subforests of each subtree (its size plus the number of node
    /// pairs (a, b) in it with a left of b): the work per node of the all-path function.
    pub(crate) count_all: Vec<f64>,
    /// Σ over each subtree of (size − 1): the total depth of its nodes, the extra work of
    /// enumerating its canonical forests.
    pub(crate) count_desc: Vec<f64>,
}

impl TreeIndex {
    /// Indexes the shape of `tree`.
    pub fn new<L>(tree: &Tree<L>) -> Self {
        let n = tree.len();
        let size: Vec<usize> = (0..n).map(|v| tree.size(v)).collect();
        let parent: Vec<usize> = (0..n).map(|v| tree.parent(v).unwrap_or(NONE)).collect();
        let mut child_start = Vec::with_capacity(n + 1);
        let mut children = Vec::with_capacity(n.saturating_sub(1));
        for v in 0..n {
            child_start.push(children.len());
            children.extend(tree.children(v));
        }
        child_start.push(children.len());

        let mut depth = vec![0usize; n];
        for v in 1..n {
            depth[v] = depth[parent[v]] + 1;
        }
        let post_l: Vec<usize> = (0..n).map(|v| v - depth[v] + size[v] - 1).collect();
        let pre_r: Vec<usize> = post_l.iter().map(|&p| n - 1 - p).collect();
        let mut pre_r_to_l = vec![0usize; n];
        for v in 0..n {
            pre_r_to_l[pre_r[v]] = v;
        }
        let mut lld = vec![0usize; n];
        for v in (0..n).rev() {
            lld[v] = if size[v] == 1 { v } else { lld[v + 1] };
        }
        let rld: Vec<usize> = (0..n).map(|v| v + size[v] - 1).collect();

        let first_child: Vec<bool> = (0..n)
            .map(|v| parent[v] != NONE && children[child_start[parent[v]]] == v)
            .collect();
        let last_child: Vec<bool> = (0..n)
            .map(|v| parent[v] != NONE && children[child_start[parent[v] + 1] - 1] == v)
            .collect();

        let mut left = Orientation {
            post_to_pre: vec![0; n],
            pre_to_post: post_l.clone(),
            lml: vec![0; n],
            keyroots: Vec::new(),
        };
        let mut right = Orientation {
            post_to_pre: (0..n).map(|i| n - 1 - i).collect(),
            pre_to_post: (0..n).map(|v| n - 1 - v).collect(),
            lml: vec![0; n],
            keyroots: Vec::new(),
        };
        for v in 0..n {
            left.post_to_pre[post_l[v]] = v;
            left.lml[post_l[v]] = post_l[lld[v]];
            right.lml[n - 1 - v] = n - 1 - rld[v];
            if !first_child[v] {
                left.keyroots.push(post_l[v]);
            }
            if !last_child[v] {
                right.keyroots.push(n - 1 - v);
            }
        }
        left.keyroots.sort_unstable();
        right.keyroots.sort_unstable();

        // postorder, largest child first: visit k of v's children is the heavy one for k = 0,
        // then the others left to right
        let heavy_pos: Vec<usize> = (0..n)
            .map(|v| {
                let kids = &children[child_start[v]..child_start[v + 1]];
                // first among equals
                let mut best = 0;
                for (k, &c) in kids.iter().enumerate() {
                    if size[c] > size[kids[best]] {
                        best = k;
                    }
                }
                best
            })
            .collect();
        let mut heavy_first_post = Vec::with_capacity(n);
        let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
        while let Some((v, next)) = stack.last_mut() {
            let (v, k) = (*v, *next);
            let kids = &children[child_start[v]..child_start[v + 1]];
            if k < kids.len() {
                *next += 1;
                let h = heavy_pos[v];
                let pos = match k {
                    0 => h,
                    _ if k - 1 < h => k - 1,
                    _ => k,
                };
                stack.push((kids[pos], 0));
            } else {
                heavy_first_post.push(v);
                stack.pop();
            }
        }

        // subproblem counts, children before parents (reverse preorder)
        let mut count_left = vec![0.0f64; n];
        let mut count_right = vec![0.0f64; n];
        let mut count_all = vec![0.0f64; n];
        let mut left_pairs = vec![0.0f64; n];
        let mut count_desc = vec![0.0f64; n];
        for v in (0..n).rev() {
            let kids = &children[child_start[v]..child_start[v + 1]];
            let mut cl = size[v] as f64;
            let mut cr = size[v] as f64;
            let mut pairs = 0.0;
            let mut seen = 0.0;
            let mut desc = size[v] as f64 - 1.0;
            for (k, &c) in kids.iter().enumerate() {
                let sc = size[c] as f64;
                // the first (last) child is not a left (right) keyroot inside v's subtree
                cl += count_left[c] - if k == 0 { sc } else { 0.0 };
                cr += count_right[c] - if k + 1 == kids.len() { sc } else { 0.0 };
                pairs += left_pairs[c] + seen * sc;
                desc += count_desc[c];
                seen += sc;
            }
            count_left[v] = cl;
            count_right[v] = cr;
            left_pairs[v] = pairs;
            count_all[v] = size[v] as f64 + pairs;
            count_desc[v] = desc;
        }

        TreeIndex {
            n,
            size,
            parent,
            child_start,
            children,
            first_child,
            last_child,
            pre_r,
            pre_r_to_l,
            lld,
            rld,
            left,
            right,
            heavy_first_post,
            count_left,
            count_right,
            count_all,
            count_desc,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always `false` (a tree has a root).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Children of `v`, left to right.
    #[inline]
    pub(crate) fn kids(&self, v: usize) -> &[usize] {
        &self.children[self.child_start[v]..self.child_start[v + 1]]
    }
}

/// A tree together with its [`TreeIndex`]: build it once per tree when the same trees take
/// part in many distance computations (diversity matrices, sampling).
#[derive(Debug, Clone)]
pub struct IndexedTree<L> {
    tree: Tree<L>,
    index: TreeIndex,
}

impl<L> IndexedTree<L> {
    /// Indexes `tree`.
    pub fn new(tree: Tree<L>) -> Self {
        let index = TreeIndex::new(&tree);
        IndexedTree { tree, index }
    }

    /// The tree.
    pub fn tree(&self) -> &Tree<L> {
        &self.tree
    }

    /// Its index.
    pub fn index(&self) -> &TreeIndex {
        &self.index
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.tree.len()
    }

    /// Always `false` (a tree has a root).
    pub fn is_empty(&self) -> bool {
        self.tree.is_empty()
    }

    /// Gives the tree back.
    pub fn into_tree(self) -> Tree<L> {
        self.tree
    }
}

impl<L> From<Tree<L>> for IndexedTree<L> {
    fn from(tree: Tree<L>) -> Self {
        IndexedTree::new(tree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bracket;

    #[test]
    fn orders_and_counts_of_a_small_tree() {
        // a(b(d, e), c): preorder a b d e c
        let t = parse_bracket("{a{b{d}{e}}{c}}").unwrap();
        let ix = TreeIndex::new(&t);
        // postL: d e b c a
        assert_eq!(ix.left.post_to_pre, vec![2, 3, 1, 4, 0]);
        // preR: a c b e d
        assert_eq!(ix.pre_r_to_l, vec![0, 4, 1, 3, 2]);
        assert_eq!(ix.lld, vec![2, 2, 2, 3, 4]);
        assert_eq!(ix.rld, vec![4, 3, 2, 3, 4]);
        // left keyroots: a, e, c (postL 4, 1, 3); right keyroots: a, b, d (postR 4, 3, 2)
        assert_eq!(ix.left.keyroots, vec![1, 3, 4]);
        assert_eq!(ix.right.keyroots, vec![2, 3, 4]);
        // left-relevant subforests of the whole tree: sizes of a, e, c = 5 + 1 + 1
        assert_eq!(ix.count_left[0], 7.0);
        assert_eq!(ix.count_right[0], 5.0 + 3.0 + 1.0);
        // pairs a-left-of-b: (b,c) (d,e) (d,c) (e,c) = 4
        assert_eq!(ix.count_all[0], 9.0);
        assert_eq!(ix.count_all[1], 4.0);
        // b's subtree (3 nodes) before c
        assert_eq!(ix.heavy_first_post, vec![2, 3, 1, 4, 0]);
        let t = parse_bracket("{r{a}{b{c}{d{e}}}}").unwrap();
        // r: heavy child b (preorder 2); b: heavy child d (4)
        assert_eq!(TreeIndex::new(&t).heavy_first_post, vec![5, 4, 3, 2, 1, 0]);
    }
}
