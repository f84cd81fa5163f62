//! Tree edit distance (TED) for MorphoGen, written in-house: ordered labelled trees, pluggable
//! cost models, APTED (the fast, shape-robust algorithm) and Zhang–Shasha (the simple one,
//! kept as an independent oracle), plus the paper's diversity metrics over robots.
//!
//! * Trees: [`Tree`], [`TreeBuilder`], bracket notation ([`parse_bracket`], [`to_bracket`]).
//! * Costs: [`CostModel`] with [`UnitCost`], [`PerOpCost`], [`FnCost`].
//! * Distances: [`distance`] (APTED), [`apted()`], [`apted_indexed`] for pre-indexed
//!   [`IndexedTree`]s, [`zhang_shasha()`]; normalised distance and similarity in [`normalize`].
//! * Robots: [`kinematic`] turns an [`mjcf::Model`] into a canonical kinematic tree
//!   ([`RobotTree`]) with a kinematic cost model and a topology-only variant;
//!   [`model_distance`] for one pair; [`jsd`] (limb-length Jensen–Shannon divergence) and
//!   [`diversity()`] (pairwise tables and means of a set, paper Appendix E).
//!
//! Edit operations (Zhang & Shasha 1989): *delete* a node (its children take its place, in
//! order), *insert* a node above a run of consecutive siblings, *rename* a node. TED is the
//! cheapest edit script, equivalently the cheapest mapping that keeps ancestry and sibling
//! order. Everything is iterative: trees of any depth are fine; memory is O(n·m).

#![warn(missing_docs)]

pub mod apted;
pub mod bracket;
pub mod canonical;
pub mod cost;
pub mod diversity;
pub mod error;
pub mod index;
pub mod jsd;
pub mod kinematic;
pub mod normalize;
pub mod options;
pub mod tree;
pub mod zhang_shasha;

pub use apted::{Stats, apted, apted_indexed, apted_with_stats};
pub use bracket::{parse_bracket, to_bracket};
pub use canonical::{canonical, canonical_by};
pub use cost::{CostModel, FnCost, PerOpCost, UnitCost};
pub use diversity::{DiversityReport, PairTable, diversity, kinematic_matrix};
pub use error::{BracketError, DiversityError, KinematicError, TedError, TreeError};
pub use index::{IndexedTree, TreeIndex};
pub use jsd::Bins;
pub use kinematic::{KinematicCost, RobotDistance, RobotTree, TopologyCost, model_distance};
pub use normalize::{Normalized, normalized};
pub use options::TedOptions;
pub use tree::{Tree, TreeBuilder};
pub use zhang_shasha::{zhang_shasha, zhang_shasha_with};

/// The tree edit distance from `t1` to `t2` under `cost` (APTED, default options).
///
/// ```
/// use ted::{parse_bracket, distance, UnitCost};
/// let a = parse_bracket("{a{b}{c}}").unwrap();
/// let b = parse_bracket("{a{c}}").unwrap();
/// assert_eq!(distance(&a, &b, &UnitCost).unwrap(), 1.0);
/// ```
pub fn distance<L, C: CostModel<L> + ?Sized>(
    t1: &Tree<L>,
    t2: &Tree<L>,
    cost: &C,
) -> Result<f64, TedError> {
    apted::apted(t1, t2, cost)
}
