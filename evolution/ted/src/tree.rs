//! Ordered labelled trees stored flat in preorder ([`Tree`]) and an iterative builder
//! ([`TreeBuilder`]).
//!
//! Node `0` is the root; node `i`'s subtree is the contiguous range `i..i + size(i)`; its first
//! child is `i + 1` and the next sibling of a child `c` is `c + size(c)`. Nothing here recurses,
//! so trees of any depth (10⁴-deep chains included) are built, walked, compared and dropped
//! without touching the call stack.

use crate::error::TreeError;

/// An ordered, labelled, non-empty tree. Nodes are numbered in (left-to-right) preorder.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Tree<L> {
    labels: Vec<L>,
    sizes: Vec<usize>,
    parents: Vec<usize>,
}

/// Marks "no parent" in the internal parent array (only the root has none).
const NO_PARENT: usize = usize::MAX;

impl<L> Tree<L> {
    /// A single-node tree.
    pub fn leaf(label: L) -> Self {
        Tree {
            labels: vec![label],
            sizes: vec![1],
            parents: vec![NO_PARENT],
        }
    }

    /// A tree with root `label` and the given subtrees as its children, in order.
    ///
    /// This copies the children's node arrays, so building a deep tree by nesting calls is
    /// quadratic in its depth; use [`TreeBuilder`] for large or deep trees.
    pub fn node(label: L, children: impl IntoIterator<Item = Tree<L>>) -> Self {
        let mut tree = Tree::leaf(label);
        for child in children {
            let offset = tree.labels.len();
            tree.sizes[0] += child.len();
            tree.labels.extend(child.labels);
            tree.sizes.extend(child.sizes);
            tree.parents.extend(
                child
                    .parents
                    .into_iter()
                    .map(|p| if p == NO_PARENT { 0 } else { p + offset }),
            );
        }
        tree
    }

    /// Number of nodes (at least 1).
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Always `false`: a tree has at least its root. (Present for the `len`/`is_empty` pair.)
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// The label of node `i` (preorder index).
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn label(&self, i: usize) -> &L {
        &self.labels[i]
    }

    /// All labels, in preorder.
    pub fn labels(&self) -> &[L] {
        &self.labels
    }

    /// Size of the subtree rooted at `i` (the node itself included).
    pub fn size(&self, i: usize) -> usize {
        self.sizes[i]
    }

    /// Parent of node `i`, `None` for the root.
    pub fn parent(&self, i: usize) -> Option<usize> {
        match self.parents[i] {
            NO_PARENT => None,
            p => Some(p),
        }
    }

    /// Whether node `i` has no children.
    pub fn is_leaf(&self, i: usize) -> bool {
        self.sizes[i] == 1
    }

    /// The children of node `i`, left to right.
    pub fn children(&self, i: usize) -> Children<'_> {
        Children {
            sizes: &self.sizes,
            next: i + 1,
            end: i + self.sizes[i],
        }
    }

    /// Number of children of node `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.children(i).count()
    }

    /// Depth of the tree: the number of nodes on its longest root-to-leaf path (1 for a leaf).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.len()];
        let mut best = 0;
        for i in 0..self.len() {
            depth[i] = match self.parent(i) {
                None => 1,
                Some(p) => depth[p] + 1,
            };
            best = best.max(depth[i]);
        }
        best
    }

    /// Number of leaves.
    pub fn leaves(&self) -> usize {
        self.sizes.iter().filter(|&&s| s == 1).count()
    }

    /// The same shape with every label mapped through `f` (called in preorder).
    pub fn map_labels<M>(&self, f: impl FnMut(&L) -> M) -> Tree<M> {
        Tree {
            labels: self.labels.iter().map(f).collect(),
            sizes: self.sizes.clone(),
            parents: self.parents.clone(),
        }
    }

    /// Rebuilds the tree with the children of every node put in a new order: `order(node,
    /// children)` receives a node and its children (left to right, as preorder indices of
    /// `self`) and must rearrange the slice in place. Labels are cloned.
    ///
    /// # Panics
    /// If `order` changes the set of children (rather than only their order).
    pub fn reorder_children(&self, mut order: impl FnMut(usize, &mut [usize])) -> Tree<L>
    where
        L: Clone,
    {
        let mut builder = TreeBuilder::with_capacity(self.len());
        // explicit stack of (node, its reordered children, next child position)
        let mut stack: Vec<(Vec<usize>, usize)> = Vec::new();
        let mut open = |node: usize, builder: &mut TreeBuilder<L>, stack: &mut Vec<_>| {
            builder.open(self.labels[node].clone());
            let mut kids: Vec<usize> = self.children(node).collect();
            let before = {
                let mut k = kids.clone();
                k.sort_unstable();
                k
            };
            order(node, &mut kids);
            let mut after = kids.clone();
            after.sort_unstable();
            assert_eq!(
                before, after,
                "reorder_children: the order function changed the children"
            );
            stack.push((kids, 0));
        };
        open(0, &mut builder, &mut stack);
        while let Some((kids, pos)) = stack.last_mut() {
            if let Some(&next) = kids.get(*pos) {
                *pos += 1;
                open(next, &mut builder, &mut stack);
            } else {
                stack.pop();
                builder.close_unchecked();
            }
        }
        builder.finish_unchecked()
    }
}

/// Iterator over the children of a node (see [`Tree::children`]).
#[derive(Debug, Clone)]
pub struct Children<'a> {
    sizes: &'a [usize],
    next: usize,
    end: usize,
}

impl Iterator for Children<'_> {
    type Item = usize;
    fn next(&mut self) -> Option<usize> {
        if self.next >= self.end {
            return None;
        }
        let c = self.next;
        self.next += self.sizes[c];
        Some(c)
    }
}

/// Builds a [`Tree`] in preorder without recursion: [`open`](Self::open) a node (it becomes a
/// child of the innermost open node), [`close`](Self::close) it after its children, then
/// [`finish`](Self::finish).
///
/// ```
/// let mut b = ted::TreeBuilder::new();
/// b.open("a");
/// b.open("b");
/// b.close().unwrap();
/// b.open("c");
/// b.close().unwrap();
/// b.close().unwrap();
/// let t = b.finish().unwrap();
/// assert_eq!(t.len(), 3);
/// assert_eq!(t.children(0).collect::<Vec<_>>(), vec![1, 2]);
/// ```
#[derive(Debug, Clone)]
pub struct TreeBuilder<L> {
    labels: Vec<L>,
    sizes: Vec<usize>,
    parents: Vec<usize>,
    open: Vec<usize>,
    roots: usize,
}

impl<L> Default for TreeBuilder<L> {
    fn default() -> Self {
        Self::new()
    }
}

impl<L> TreeBuilder<L> {
    /// An empty builder.
    pub fn new() -> Self {
        Self::with_capacity(0)
    }

    /// An empty builder with room for `n` nodes.
    pub fn with_capacity(n: usize) -> Self {
        TreeBuilder {
            labels: Vec::with_capacity(n),
            sizes: Vec::with_capacity(n),
            parents: Vec::with_capacity(n),
            open: Vec::new(),
            roots: 0,
        }
    }

    /// Opens a node as the next child of the innermost open node (or as the root).
    /// Returns its preorder index.
    pub fn open(&mut self, label: L) -> usize {
        let id = self.labels.len();
        let parent = self.open.last().copied().unwrap_or(NO_PARENT);
        if parent == NO_PARENT {
            // a second root is remembered here and reported by `finish`
            self.roots += 1;
        }
        self.parents.push(parent);
        self.labels.push(label);
        self.sizes.push(1);
        self.open.push(id);
        id
    }

    /// Closes the innermost open node.
    pub fn close(&mut self) -> Result<(), TreeError> {
        if self.open.is_empty() {
            return Err(TreeError::CloseWithoutOpen);
        }
        self.close_unchecked();
        Ok(())
    }

    fn close_unchecked(&mut self) {
        if let Some(id) = self.open.pop() {
            let size = self.labels.len() - id;
            self.sizes[id] = size;
        }
    }

    /// Number of nodes opened so far.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether no node was opened yet.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Number of currently open nodes (the depth of the insertion point).
    pub fn open_depth(&self) -> usize {
        self.open.len()
    }

    /// The finished tree: exactly one root, every node closed.
    pub fn finish(self) -> Result<Tree<L>, TreeError> {
        if self.labels.is_empty() {
            return Err(TreeError::Empty);
        }
        if !self.open.is_empty() {
            return Err(TreeError::Unclosed {
                open: self.open.len(),
            });
        }
        if self.roots > 1 {
            return Err(TreeError::SeveralRoots);
        }
        Ok(self.finish_unchecked())
    }

    fn finish_unchecked(self) -> Tree<L> {
        debug_assert!(self.open.is_empty() && self.roots == 1);
        Tree {
            labels: self.labels,
            sizes: self.sizes,
            parents: self.parents,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Tree<char> {
        // a(b(d, e), c)
        Tree::node(
            'a',
            [
                Tree::node('b', [Tree::leaf('d'), Tree::leaf('e')]),
                Tree::leaf('c'),
            ],
        )
    }

    #[test]
    fn node_builds_preorder_arrays() {
        let t = sample();
        assert_eq!(t.labels(), &['a', 'b', 'd', 'e', 'c']);
        assert_eq!(t.size(0), 5);
        assert_eq!(t.size(1), 3);
        assert_eq!(t.parent(0), None);
        assert_eq!(t.parent(2), Some(1));
        assert_eq!(t.parent(4), Some(0));
        assert_eq!(t.children(0).collect::<Vec<_>>(), vec![1, 4]);
        assert_eq!(t.children(1).collect::<Vec<_>>(), vec![2, 3]);
        assert_eq!(t.depth(), 3);
        assert_eq!(t.leaves(), 3);
        assert_eq!(t.degree(0), 2);
    }

    #[test]
    fn builder_matches_nested_construction() {
        let mut b = TreeBuilder::new();
        for c in ['a', 'b', 'd'] {
            if c == 'd' {
                b.open(c);
                b.close().unwrap();
            } else {
                b.open(c);
            }
        }
        b.open('e');
        b.close().unwrap();
        b.close().unwrap();
        b.open('c');
        b.close().unwrap();
        b.close().unwrap();
        assert_eq!(b.finish().unwrap(), sample());
    }

    #[test]
    fn builder_reports_misuse() {
        assert_eq!(TreeBuilder::<u8>::new().finish(), Err(TreeError::Empty));
        let mut b = TreeBuilder::new();
        b.open(1);
        assert_eq!(b.clone().finish(), Err(TreeError::Unclosed { open: 1 }));
        b.close().unwrap();
        assert_eq!(b.clone().close(), Err(TreeError::CloseWithoutOpen));
        b.open(2);
        b.close().unwrap();
        assert_eq!(b.finish(), Err(TreeError::SeveralRoots));
    }

    #[test]
    fn deep_chain_builds_and_drops_without_recursion() {
        let n = 100_000;
        let mut b = TreeBuilder::with_capacity(n);
        for i in 0..n {
            b.open(i);
        }
        for _ in 0..n {
            b.close().unwrap();
        }
        let t = b.finish().unwrap();
        assert_eq!(t.depth(), n);
        assert_eq!(t.leaves(), 1);
        let r = t.reorder_children(|_, kids| kids.reverse());
        assert_eq!(r, t);
    }

    #[test]
    fn reorder_children_reverses_siblings() {
        let t = sample();
        let r = t.reorder_children(|_, kids| kids.reverse());
        assert_eq!(r.labels(), &['a', 'c', 'b', 'e', 'd']);
        assert_eq!(r.map_labels(|c| c.to_ascii_uppercase()).label(1), &'C');
    }
}
