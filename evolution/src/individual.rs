//! One candidate design and everything the run learned about it. Every candidate, accepted or
//! rejected, becomes an [`Individual`] and one line of `individuals.jsonl`.

use std::path::PathBuf;

use crate::stats::RolloutStats;

/// Identifier of an individual, unique within a run, assigned in a deterministic order.
pub type IndividualId = u64;

/// Wall-clock seconds spent on one candidate, by phase.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timings {
    /// Producing the XML (operator, LLM call).
    pub operator: f64,
    /// Parsing, tree checks and the stability rollout.
    pub validation: f64,
    /// Stage 1 (zero-shot) evaluation.
    pub stage1: f64,
    /// Stage 2 (fine-tuning and scoring).
    pub stage2: f64,
}

impl Timings {
    /// Total seconds.
    pub fn total(&self) -> f64 {
        self.operator + self.validation + self.stage1 + self.stage2
    }
}

/// What made an individual.
///
/// Its text form (`Display`, `FromStr`, serde) is the `operator` column of run directories:
/// `seed`, `migration`, `<operator>:<edit>`, or `<operator>` alone when the operator failed
/// before naming an edit. Operator names `seed` and `migration` are therefore reserved.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Origin {
    /// A seed design (generation 0).
    Seed,
    /// A migrant's copy on another island (not a new design).
    Migrant,
    /// Made by an operator from its parents.
    Variation {
        /// The operator's name (`builtin`, `blind`, `rgs`, `llm`, or a custom one).
        operator: String,
        /// The edit it made (`scale_length`, `gear+critique`, ...); `None` when it failed.
        edit: Option<String>,
    },
}

impl Origin {
    /// A variation by `operator` with `edit` (`None`: the operator failed).
    pub fn variation(operator: impl Into<String>, edit: Option<String>) -> Origin {
        Origin::Variation {
            operator: operator.into(),
            edit,
        }
    }

    /// The operator's name for a variation (`None` for seeds and migrants).
    pub fn operator(&self) -> Option<&str> {
        match self {
            Origin::Variation { operator, .. } => Some(operator),
            _ => None,
        }
    }
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Seed => f.write_str("seed"),
            Origin::Migrant => f.write_str("migration"),
            Origin::Variation {
                operator,
                edit: Some(edit),
            } => write!(f, "{operator}:{edit}"),
            Origin::Variation {
                operator,
                edit: None,
            } => f.write_str(operator),
        }
    }
}

impl std::str::FromStr for Origin {
    type Err = OriginError;

    fn from_str(s: &str) -> Result<Origin, OriginError> {
        match s {
            "" => Err(OriginError(s.to_string())),
            "seed" => Ok(Origin::Seed),
            "migration" => Ok(Origin::Migrant),
            _ => Ok(match s.split_once(':') {
                Some(("", _)) => return Err(OriginError(s.to_string())),
                Some((op, edit)) => Origin::variation(op, Some(edit.to_string())),
                None => Origin::variation(s, None),
            }),
        }
    }
}

/// An `operator` value that names no origin (empty, or an edit without an operator).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "`{0}` is not an origin: expected `seed`, `migration`, `<operator>` or `<operator>:<edit>`"
)]
pub struct OriginError(String);

impl serde::Serialize for Origin {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Origin {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Origin, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// A candidate design.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Individual {
    /// Unique id.
    pub id: IndividualId,
    /// Generation it was born in (0 = seed designs).
    pub generation: u32,
    /// Island it lives on (a child always lands on its first parent's island).
    pub island: usize,
    /// Parent ids (empty for seeds; one for a mutation or a migrant copy; several for a
    /// crossover).
    pub parents: Vec<IndividualId>,
    /// Why each parent was in the parent pool (elite, diverse, random), in `parents` order
    /// (empty for seeds and migrants).
    #[serde(default)]
    pub parent_roles: Vec<crate::sampling::Role>,
    /// What made it. Stored as the `operator` field of `individuals.jsonl` in its text form
    /// (`seed`, `migration`, or `<operator>:<edit>`, e.g. `builtin:scale_length`).
    #[serde(rename = "operator")]
    pub origin: Origin,
    /// Canonical XML (the genotype), or the raw text when it did not parse.
    pub xml: String,
    /// Hash of the canonical XML (dedupe and cache key); empty when it did not parse.
    pub xml_hash: String,
    /// Structure tree text (bodies, joints, limbs), as shown to an LLM.
    pub tree: String,
    /// What the operator changed, in words.
    pub change: Option<String>,
    /// The critique that guided the operator that made it (its parent's critique).
    pub guidance: Option<String>,
    /// The critic's assessment of this individual's own rollout (guides its children).
    pub critique: Option<crate::critic::Critique>,
    /// Stage-1 score: the parent's policy driving this design zero-shot.
    pub stage1: Option<f64>,
    /// Stage-2 score: after fine-tuning the parent's policy on this design.
    pub stage2: Option<f64>,
    /// Proxy fitness: stage 2 when reached, else stage 1; `None` when rejected.
    pub fitness: Option<f64>,
    /// Policy checkpoint (relative to the run directory) its children start from.
    pub policy: Option<PathBuf>,
    /// Why it was rejected (`None` when accepted).
    pub rejection_reason: Option<String>,
    /// Whether it arrived on its island by migration (migrants never migrate again).
    pub migrant: bool,
    /// Statistics of its scored rollout (for the critic and reports).
    pub stats: Option<RolloutStats>,
    /// Whether its fitness came from the fitness cache (an identical design seen before).
    pub cached: bool,
    /// Seconds by phase.
    pub timings: Timings,
    /// Total seconds spent on it.
    pub seconds: f64,
    /// Requests and tokens the LLM spent on it: the calls that made it (or were refused for
    /// it) and its critique (`None` when no LLM call was made for it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub llm: Option<llm::TokenTotals>,
}

impl Individual {
    /// A candidate with identity and lineage only: no design text, scores, critique or
    /// timings yet (the engine fills them in as the candidate is validated and evaluated).
    pub fn new(
        id: IndividualId,
        generation: u32,
        island: usize,
        parents: Vec<IndividualId>,
        origin: Origin,
    ) -> Individual {
        Individual {
            id,
            generation,
            island,
            parents,
            parent_roles: Vec::new(),
            origin,
            xml: String::new(),
            xml_hash: String::new(),
            tree: String::new(),
            change: None,
            guidance: None,
            critique: None,
            stage1: None,
            stage2: None,
            fitness: None,
            policy: None,
            rejection_reason: None,
            migrant: false,
            stats: None,
            cached: false,
            timings: Timings::default(),
            seconds: 0.0,
            llm: None,
        }
    }

    /// Whether it passed validation and has a fitness.
    pub fn accepted(&self) -> bool {
        self.fitness.is_some() && self.rejection_reason.is_none()
    }

    /// Whether it is a seed design (generation 0, no parents).
    pub fn is_seed(&self) -> bool {
        self.origin == Origin::Seed
    }

    /// Whether it is a migrant's copy on another island (not a new design).
    pub fn is_migrant_copy(&self) -> bool {
        self.origin == Origin::Migrant
    }

    /// Its fitness, or −∞ for a rejected individual (for sorting).
    pub fn fitness_or_min(&self) -> f64 {
        self.fitness.unwrap_or(f64::NEG_INFINITY)
    }
}

/// Orders individuals best first: by fitness (descending), ties by id (ascending), so every
/// ranking in a run is deterministic.
pub fn best_first(a: &Individual, b: &Individual) -> std::cmp::Ordering {
    b.fitness_or_min()
        .total_cmp(&a.fitness_or_min())
        .then(a.id.cmp(&b.id))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_reads_and_writes_the_operator_column_of_old_runs() {
        for (text, origin) in [
            ("seed", Origin::Seed),
            ("migration", Origin::Migrant),
            (
                "builtin:gear+critique",
                Origin::variation("builtin", Some("gear+critique".into())),
            ),
            (
                "llm:crossover",
                Origin::variation("llm", Some("crossover".into())),
            ),
            ("rgs", Origin::variation("rgs", None)),
        ] {
            let parsed: Origin = serde_json::from_str(&format!("\"{text}\"")).unwrap();
            assert_eq!(parsed, origin, "{text}");
            assert_eq!(
                serde_json::to_string(&origin).unwrap(),
                format!("\"{text}\"")
            );
        }
        for bad in ["", ":edit"] {
            let err = serde_json::from_str::<Origin>(&format!("\"{bad}\"")).unwrap_err();
            assert!(err.to_string().contains("is not an origin"), "{err}");
        }
    }

    #[test]
    fn an_individual_keeps_the_operator_field_name() {
        let ind = Individual::new(1, 2, 0, vec![0], Origin::variation("blind", None));
        let v = serde_json::to_value(&ind).unwrap();
        assert_eq!(v["operator"], "blind");
        let back: Individual = serde_json::from_value(v).unwrap();
        assert_eq!(back, ind);
    }
}
