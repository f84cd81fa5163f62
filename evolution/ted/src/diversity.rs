//! Pairwise diversity of a set of robots (paper Appendix E, Table 4): every pair's TED
//! (topology and kinematic, raw and normalised) and limb-length JSD, and their means over the
//! pairs i < j.
//!
//! The paper's "TED (structural diversity)" is the mean normalised *topology* TED
//! ([`DiversityReport::mean_topology`]); its "JSD (parameter diversity)" is
//! [`DiversityReport::mean_jsd`]. The mean normalised kinematic TED
//! ([`DiversityReport::mean_kinematic`]) adds limb geometry, joints and motors. All costs
//! used here are symmetric, so each pair is computed once and the matrices are symmetric with
//! a zero diagonal.

use crate::error::DiversityError;
use crate::jsd::{Bins, divergence};
use crate::kinematic::{KinematicCost, RobotTree};

/// A symmetric matrix over the robots, with the mean of its entries above the diagonal.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairTable {
    /// `values[i][j]`, symmetric, zero diagonal.
    pub values: Vec<Vec<f64>>,
    /// Mean over the pairs i < j.
    pub mean: f64,
}

impl PairTable {
    fn new(n: usize) -> Self {
        PairTable {
            values: vec![vec![0.0; n]; n],
            mean: 0.0,
        }
    }

    fn set(&mut self, i: usize, j: usize, v: f64) {
        self.values[i][j] = v;
        self.values[j][i] = v;
    }

    fn finish(mut self) -> Self {
        let n = self.values.len();
        let pairs = n * n.saturating_sub(1) / 2;
        let sum: f64 = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .map(|(i, j)| self.values[i][j])
            .sum();
        self.mean = if pairs > 0 { sum / pairs as f64 } else { 0.0 };
        self
    }
}

/// Everything `morphogen diversity` reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DiversityReport {
    /// Number of robots.
    pub robots: usize,
    /// Number of pairs i < j.
    pub pairs: usize,
    /// Topology TED (unit costs on the tree shapes).
    pub topology: PairTable,
    /// Topology TED / (|T1| + |T2|): the paper's structural diversity is its mean.
    pub topology_normalized: PairTable,
    /// Kinematic TED (labelled trees, [`KinematicCost`]).
    pub kinematic: PairTable,
    /// Kinematic TED / (Σ del + Σ ins).
    pub kinematic_normalized: PairTable,
    /// JSD of the limb-length distributions (bits): the paper's parameter diversity is its mean.
    pub jsd: PairTable,
    /// The bins used for the JSD.
    pub bins: Bins,
    /// The kinematic cost weights used.
    pub cost: KinematicCost,
}

impl DiversityReport {
    /// Mean normalised topology TED ("TED (structural diversity)", Table 4).
    pub fn mean_topology(&self) -> f64 {
        self.topology_normalized.mean
    }

    /// Mean normalised kinematic TED.
    pub fn mean_kinematic(&self) -> f64 {
        self.kinematic_normalized.mean
    }

    /// Mean JSD ("JSD (parameter diversity)", Table 4).
    pub fn mean_jsd(&self) -> f64 {
        self.jsd.mean
    }
}

/// The pairwise diversity of `robots` (at least two).
pub fn diversity(
    robots: &[RobotTree],
    cost: &KinematicCost,
    bins: &Bins,
) -> Result<DiversityReport, DiversityError> {
    let n = robots.len();
    if n < 2 {
        return Err(DiversityError::TooFew(n));
    }
    let dists: Vec<Vec<f64>> = robots
        .iter()
        .enumerate()
        .map(|(i, r)| bins.distribution(r.limb_lengths(), i))
        .collect::<Result<_, _>>()?;
    let mut topology = PairTable::new(n);
    let mut topology_normalized = PairTable::new(n);
    let mut kinematic = PairTable::new(n);
    let mut kinematic_normalized = PairTable::new(n);
    let mut jsd = PairTable::new(n);
    for i in 0..n {
        for j in i + 1..n {
            let d = robots[i].distance(&robots[j], cost)?;
            topology.set(i, j, d.topology.distance);
            topology_normalized.set(i, j, d.topology.normalized);
            kinematic.set(i, j, d.kinematic.distance);
            kinematic_normalized.set(i, j, d.kinematic.normalized);
            jsd.set(i, j, divergence(&dists[i], &dists[j]));
        }
    }
    Ok(DiversityReport {
        robots: n,
        pairs: n * (n - 1) / 2,
        topology: topology.finish(),
        topology_normalized: topology_normalized.finish(),
        kinematic: kinematic.finish(),
        kinematic_normalized: kinematic_normalized.finish(),
        jsd: jsd.finish(),
        bins: *bins,
        cost: *cost,
    })
}

/// The normalised kinematic TED between every pair of `robots` (symmetric, zero diagonal):
/// the structural distance evolution's diversity sampling maximises.
pub fn kinematic_matrix(
    robots: &[RobotTree],
    cost: &KinematicCost,
) -> Result<Vec<Vec<f64>>, crate::TedError> {
    let n = robots.len();
    let mut table = PairTable::new(n);
    for i in 0..n {
        for j in i + 1..n {
            table.set(i, j, robots[i].kinematic(&robots[j], cost)?.normalized);
        }
    }
    Ok(table.values)
}
