//! Diversity and novelty of designs with the `ted` crate (paper Appendices D–E): the pairwise
//! diversity of a set (Table 4: mean normalised topology TED, mean limb-length JSD; also the
//! mean normalised kinematic TED), and a design's similarity to the seed designs
//! (Table 3: 1 − normalised TED to the closest seed).

use ted::{Bins, DiversityReport, KinematicCost, RobotTree};

use crate::error::{ReportError, Result};

/// Table 4's numbers for one set of designs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DiversitySummary {
    /// Designs in the set.
    pub designs: usize,
    /// Mean normalised topology TED over pairs ("TED (structural diversity)").
    pub ted_topology: f64,
    /// Mean normalised kinematic TED over pairs (geometry, joints and motors too).
    pub ted_kinematic: f64,
    /// Mean limb-length JSD over pairs, in bits ("JSD (parameter diversity)").
    pub jsd: f64,
}

impl DiversitySummary {
    /// From the `ted` crate's full report.
    pub fn from_report(r: &DiversityReport) -> Self {
        DiversitySummary {
            designs: r.robots,
            ted_topology: r.mean_topology(),
            ted_kinematic: r.mean_kinematic(),
            jsd: r.mean_jsd(),
        }
    }
}

/// The robot tree of a design given as XML; `label` names it in errors.
pub fn robot_tree(xml: &str, label: &str) -> Result<RobotTree> {
    let model = mjcf::parse_str(xml, ".", label).map_err(|e| ReportError::Design {
        design: label.to_string(),
        message: e.to_string(),
    })?;
    RobotTree::from_model(&model).map_err(|e| ReportError::Design {
        design: label.to_string(),
        message: e.to_string(),
    })
}

/// The pairwise diversity of designs `(label, xml)` with the default bins and costs;
/// `None` for fewer than two designs.
pub fn diversity_of(designs: &[(String, String)]) -> Result<Option<DiversitySummary>> {
    if designs.len() < 2 {
        return Ok(None);
    }
    let trees: Vec<RobotTree> = designs
        .iter()
        .map(|(l, x)| robot_tree(x, l))
        .collect::<Result<_>>()?;
    let r = ted::diversity(&trees, &KinematicCost::default(), &Bins::default()).map_err(|e| {
        ReportError::Design {
            design: match e {
                ted::DiversityError::NoLimbs { index } => designs[index].0.clone(),
                _ => "set".into(),
            },
            message: e.to_string(),
        }
    })?;
    Ok(Some(DiversitySummary::from_report(&r)))
}

/// How close a design is to the closest of the seed designs (Table 3).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Similarity {
    /// Label of the closest seed design (by topology TED; ties: kinematic, then order).
    pub closest_seed: String,
    /// 1 − normalised topology TED to it.
    pub topology: f64,
    /// 1 − normalised kinematic TED to it.
    pub kinematic: f64,
}

/// The similarity of `design` to its closest seed among `seeds` (`(label, xml)`); `None`
/// when there are no seeds.
pub fn similarity_to_seeds(
    design: &(String, String),
    seeds: &[(String, String)],
) -> Result<Option<Similarity>> {
    let t = robot_tree(&design.1, &design.0)?;
    let cost = KinematicCost::default();
    let mut best: Option<Similarity> = None;
    for (label, xml) in seeds {
        let s = robot_tree(xml, label)?;
        let d = t.distance(&s, &cost).map_err(|e| ReportError::Design {
            design: design.0.clone(),
            message: e.to_string(),
        })?;
        let cand = Similarity {
            closest_seed: label.clone(),
            topology: 1.0 - d.topology.normalized,
            kinematic: 1.0 - d.kinematic.normalized,
        };
        let better = best
            .as_ref()
            .is_none_or(|b| (cand.topology, cand.kinematic) > (b.topology, b.kinematic));
        if better {
            best = Some(cand);
        }
    }
    Ok(best)
}
