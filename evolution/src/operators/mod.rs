//! Variation operators: the traits every operator implements (built-in semantic, NGE blind,
//! RGS, and the LLM operators from the `llm` crate), and what they return.

use rand_chacha::ChaCha8Rng;

pub mod blind;
pub mod builtin;
pub mod rgs;

use crate::bounds::DesignBounds;
use crate::critic::Critique;
use crate::individual::Individual;

/// Everything an operator may read besides its parents.
#[derive(Debug, Clone, Copy)]
pub struct OperatorContext<'a> {
    /// The task.
    pub task: &'a tasks::TaskId,
    /// Bounds the child must stay inside.
    pub bounds: &'a DesignBounds,
    /// Generation the child is born in.
    pub generation: u32,
    /// Island the child lands on.
    pub island: usize,
    /// Id the child gets (whether it is accepted or rejected), so an operator's own records
    /// (an LLM call log) can name it.
    pub child: crate::individual::IndividualId,
    /// The island's current members, best first (the "evolution history" of an LLM prompt).
    pub history: &'a [Individual],
}

/// An operator's product.
#[derive(Debug, Clone, PartialEq)]
pub struct Offspring {
    /// The child's XML.
    pub xml: String,
    /// Which edit made it (`scale_length`, `graft`, `llm_mutation`, ...); recorded as
    /// `<operator>:<edit>`.
    pub edit: String,
    /// What was changed, in words (recorded as the child's `change`).
    pub description: String,
}

/// Why an operator could not produce a child (the candidate is recorded as rejected with
/// this reason).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct OperatorError(pub String);

/// Mutation: one parent (and the critique of it) → one child.
pub trait Mutate: Send + Sync {
    /// Short name recorded in `individuals.jsonl` (`builtin`, `blind`, `rgs`, `llm`).
    fn name(&self) -> &str;
    /// Produces a child of `parent`, guided by `critique` when given.
    fn mutate(
        &self,
        parent: &Individual,
        critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError>;
}

/// Crossover: several parents → one child.
pub trait Crossover: Send + Sync {
    /// Short name recorded in `individuals.jsonl`.
    fn name(&self) -> &str;
    /// Produces a child combining `parents` (at least two; the first is the "current" one
    /// whose policy the child inherits).
    fn crossover(
        &self,
        parents: &[&Individual],
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError>;
}

/// Parses a parent's XML for an operator (a parent that does not parse is an operator error).
pub fn parse_parent(parent: &Individual) -> Result<mjcf::Model, OperatorError> {
    crate::codec::parse(&parent.xml)
        .map_err(|e| OperatorError(format!("parent {} does not parse: {e}", parent.id)))
}
