//! Robots as kinematic trees ([`RobotTree`]) and distances between them.
//!
//! A robot's tree has one node per MJCF body ([`label`] says what a node carries), rooted at
//! its root body (a virtual "world" root when the world has several top-level bodies), with
//! children put in canonical order ([`canonical`](crate::canonical())), so sibling order in the
//! XML never matters. Two distances are offered:
//!
//! * **kinematic**: the labelled tree under [`KinematicCost`] — structure *and* limb
//!   geometry, joints and motors; what evolution's diversity sampling maximises;
//! * **topology**: the unlabelled tree under unit costs ([`TopologyCost`]) — structure only,
//!   the paper's "TED (structural diversity)" (designs that only differ in parameters score 0).
//!
//! Both come normalised ([`Normalized`]): `TED / (Σ del(T1) + Σ ins(T2))`, similarity `1 −`
//! that (for topology, `TED / (|T1| + |T2|)`).
//!
//! Build a [`RobotTree`] once per robot; pairwise calls then only run the distance.

pub mod cost;
pub mod label;

pub use cost::{KinematicCost, TopologyCost};
pub use label::{BodyLabel, JointLabel, Kind, Shape};

use crate::canonical::{canonical, canonical_by};
use crate::cost::CostModel;
use crate::error::KinematicError;
use crate::index::IndexedTree;
use crate::normalize::Normalized;
use crate::options::TedOptions;
use crate::tree::{Tree, TreeBuilder};

/// A robot, precomputed for distance computations: its canonical labelled tree, its
/// canonical shape-only tree (both indexed), the body names in node order, and its limb
/// lengths.
#[derive(Debug, Clone)]
pub struct RobotTree {
    labelled: IndexedTree<BodyLabel>,
    shape: IndexedTree<()>,
    names: Vec<String>,
    limb_lengths: Vec<f64>,
}

/// Both distances between two robots.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RobotDistance {
    /// The labelled tree under the kinematic cost model.
    pub kinematic: Normalized,
    /// The shape-only tree under unit costs.
    pub topology: Normalized,
}

impl RobotTree {
    /// Builds the trees of a model.
    pub fn from_model(model: &mjcf::Model) -> Result<Self, KinematicError> {
        let infos = label::read_bodies(model)?;
        let nb = model.bodies.len();
        if nb < 2 {
            return Err(KinematicError::NoBodies);
        }
        let mut kids: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for (b, body) in model.bodies.iter().enumerate().skip(1) {
            // `read_bodies` checked parent < b
            kids[body.parent].push(b);
        }
        // the root: the world's only child body, or the world itself
        let root = if kids[0].len() == 1 { kids[0][0] } else { 0 };
        // (body, label) tree in body order, children in index order
        let mut builder = TreeBuilder::with_capacity(nb);
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        builder.open((root, infos[root].label.clone()));
        while let Some((node, next)) = stack.last_mut() {
            if let Some(&c) = kids[*node].get(*next) {
                *next += 1;
                builder.open((c, infos[c].label.clone()));
                stack.push((c, 0));
            } else {
                stack.pop();
                builder
                    .close()
                    .map_err(|_| KinematicError::NotATree { body: root })?;
            }
        }
        let raw = builder
            .finish()
            .map_err(|_| KinematicError::NotATree { body: root })?;
        // canonical order by label; the body index travels along
        let sorted = canonical_by(&raw, |(_, l)| l);
        let names = sorted
            .labels()
            .iter()
            .map(|(b, _)| body_name(model, *b))
            .collect();
        let limb_lengths = sorted
            .labels()
            .iter()
            .filter_map(|(b, _)| infos[*b].limb_length)
            .collect();
        let labelled = sorted.map_labels(|(_, l)| l.clone());
        let shape = canonical(&raw.map_labels(|_| ()));
        Ok(RobotTree {
            labelled: IndexedTree::new(labelled),
            shape: IndexedTree::new(shape),
            names,
            limb_lengths,
        })
    }

    /// The canonical labelled tree.
    pub fn tree(&self) -> &Tree<BodyLabel> {
        self.labelled.tree()
    }

    /// The canonical shape-only tree.
    pub fn shape(&self) -> &Tree<()> {
        self.shape.tree()
    }

    /// Number of nodes (bodies, plus the virtual world root if there is one).
    pub fn len(&self) -> usize {
        self.labelled.len()
    }

    /// Always `false`.
    pub fn is_empty(&self) -> bool {
        self.labelled.is_empty()
    }

    /// Body names in the order of [`tree`](Self::tree)'s nodes (`world` for a virtual root).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Lengths (m) of the limbs, in node order: one per body whose limb is a capsule,
    /// cylinder, box or ellipsoid. See [`crate::jsd`] for their distribution.
    pub fn limb_lengths(&self) -> &[f64] {
        &self.limb_lengths
    }

    /// Both distances to `other`, with the given kinematic weights.
    pub fn distance(
        &self,
        other: &RobotTree,
        cost: &KinematicCost,
    ) -> Result<RobotDistance, crate::TedError> {
        Ok(RobotDistance {
            kinematic: self.kinematic(other, cost)?,
            topology: self.topology(other)?,
        })
    }

    /// The kinematic distance to `other`, normalised.
    pub fn kinematic(
        &self,
        other: &RobotTree,
        cost: &KinematicCost,
    ) -> Result<Normalized, crate::TedError> {
        let d = crate::apted::apted_indexed(
            &self.labelled,
            &other.labelled,
            cost,
            &TedOptions::default(),
        )?;
        let bound: f64 = self
            .tree()
            .labels()
            .iter()
            .map(|l| cost.del(l))
            .sum::<f64>()
            + other
                .tree()
                .labels()
                .iter()
                .map(|l| cost.ins(l))
                .sum::<f64>();
        Ok(Normalized::new(d, bound))
    }

    /// The topology distance to `other` (unit costs on the shapes), normalised.
    pub fn topology(&self, other: &RobotTree) -> Result<Normalized, crate::TedError> {
        let d = crate::apted::apted_indexed(
            &self.shape,
            &other.shape,
            &TopologyCost,
            &TedOptions::default(),
        )?;
        Ok(Normalized::new(d, (self.len() + other.len()) as f64))
    }
}

/// A body's name, or `body<i>` (`world` for the world).
fn body_name(model: &mjcf::Model, b: usize) -> String {
    match model.bodies.get(b) {
        Some(body) if b == 0 => {
            if body.name.is_empty() {
                "world".into()
            } else {
                body.name.clone()
            }
        }
        Some(body) if !body.name.is_empty() => body.name.clone(),
        _ => format!("body{b}"),
    }
}

/// Both distances between two models with the default kinematic weights.
///
/// For repeated use build [`RobotTree`]s once and call [`RobotTree::distance`].
pub fn model_distance(a: &mjcf::Model, b: &mjcf::Model) -> Result<RobotDistance, KinematicError> {
    let (ta, tb) = (RobotTree::from_model(a)?, RobotTree::from_model(b)?);
    Ok(ta.distance(&tb, &KinematicCost::default())?)
}
