//! The LLM operators behind the engine's traits (`--operator llm`, paper §4.1–4.2): the coding
//! LLM's mutation and crossover and the critic LLM, from the `llm` crate. Every answer goes
//! through the run's [`Validator`] inside the `llm` crate's bounded repair conversation (the
//! validator's reason is sent back to the model), so an accepted child is always a valid,
//! canonical design; a candidate that stays invalid is rejected with every reason. Calls are
//! logged to `llm_calls.jsonl` in the run directory. The coding prompts state the run's design
//! bounds (the same [`crate::bounds::DesignBounds`] the validator enforces), and
//! [`LlmHandle::preflight`] checks the server, key, model and context against the run's
//! largest prompt before any training.

use std::path::Path;
use std::sync::Arc;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::config::EvolutionConfig;
use crate::critic::{Critic, Critique, CritiqueInput};
use crate::engine::{Components, OperatorService};
use crate::error::{EvolutionError, Result};
use crate::individual::Individual;
use crate::individual::IndividualId;
use crate::operators::{Crossover, Mutate, Offspring, OperatorContext, OperatorError};
use crate::validate::Validator;

/// Mutation and crossover by the coding LLM.
pub struct LlmVariation {
    /// The `llm` crate's operator.
    pub op: Arc<llm::LlmOperator>,
    /// Checks every answer (its reason goes back to the model in a repair turn).
    pub validator: Arc<dyn Validator>,
}

fn info(ind: &Individual) -> llm::MorphologyInfo {
    llm::MorphologyInfo {
        xml: ind.xml.clone(),
        fitness: ind.fitness,
        structure_tree: ind.tree.clone(),
        critic_output: ind
            .critique
            .as_ref()
            .map(|c| c.text.clone())
            .unwrap_or_default(),
    }
}

fn history(ctx: &OperatorContext<'_>) -> String {
    let entries: Vec<llm::HistoryEntry> = ctx
        .history
        .iter()
        .map(|i| llm::HistoryEntry {
            generation: i.generation,
            id: i.id.to_string(),
            operator: i.origin.to_string(),
            parents: i.parents.iter().map(|p| p.to_string()).collect(),
            fitness: i.fitness,
            rejection_reason: i.rejection_reason.clone(),
        })
        .collect();
    llm::format_history(&entries)
}

fn tag(ctx: &OperatorContext<'_>, rng: &mut ChaCha8Rng) -> llm::CallTag {
    llm::CallTag {
        label: Some(format!(
            "generation {} island {}",
            ctx.generation, ctx.island
        )),
        individual: Some(ctx.child),
        seed: Some(rng.random()),
    }
}

impl LlmVariation {
    fn finish(
        &self,
        result: std::result::Result<llm::Accepted<crate::validate::Validated>, llm::Rejected>,
        edit: &str,
    ) -> Result<Offspring, OperatorError> {
        match result {
            Ok(a) => Ok(Offspring {
                xml: a.value.xml,
                edit: edit.into(),
                description: format!("LLM {edit} accepted after {} turn(s)", a.turns),
            }),
            Err(r) => Err(OperatorError(format!(
                "LLM {edit} rejected: {}",
                r.reasons.join("; ")
            ))),
        }
    }
}

impl Mutate for LlmVariation {
    fn name(&self) -> &str {
        "llm"
    }

    fn mutate(
        &self,
        parent: &Individual,
        critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let mut current = info(parent);
        if let Some(c) = critique {
            current.critic_output = c.text.clone();
        }
        let r = self
            .op
            .mutate(&current, &history(ctx), &tag(ctx, rng), |xml| {
                self.validator.validate(xml)
            });
        self.finish(r, "mutation")
    }
}

impl Crossover for LlmVariation {
    fn name(&self) -> &str {
        "llm"
    }

    fn crossover(
        &self,
        parents: &[&Individual],
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let infos: Vec<llm::MorphologyInfo> = parents.iter().map(|p| info(p)).collect();
        let r = self
            .op
            .crossover(&infos, &history(ctx), &tag(ctx, rng), |xml| {
                self.validator.validate(xml)
            });
        self.finish(r, "crossover")
    }
}

/// The critic LLM; it sees the design and the rollout statistics the heuristic critic uses.
pub struct LlmCritic {
    /// The `llm` crate's operator.
    pub op: Arc<llm::LlmOperator>,
}

impl Critic for LlmCritic {
    fn name(&self) -> &str {
        "llm"
    }

    fn critique(&self, input: &CritiqueInput<'_>) -> Option<Critique> {
        let ind = input.individual;
        let critic_input = llm::CriticInput {
            morphology: info(ind),
            rollout_statistics: ind.stats.as_ref().map(|s| s.to_text()).unwrap_or_default(),
        };
        let tag = llm::CallTag {
            label: Some(format!("critique of {}", ind.id)),
            individual: Some(ind.id),
            seed: Some(ind.id),
        };
        // A failed critique is no critique: the child is still made, without guidance. The
        // failure is in the call log, and a setup failure counts towards the client's
        // consecutive-failure stop (`LlmHandle::halted`).
        self.op
            .critique(&critic_input, &tag)
            .ok()
            .map(|text| Critique { text, focus: None })
    }
}

/// The LLM side of a run, for the caller: the client (pre-flight, halt state, call log) and
/// the operator (prompts).
#[derive(Clone, Debug)]
pub struct LlmHandle {
    /// The client every operator and the critic share.
    pub client: Arc<llm::LlmClient>,
    /// Mutation, crossover and critique prompts.
    pub op: Arc<llm::LlmOperator>,
}

impl LlmHandle {
    /// Check server, key, model and context before any training, with the largest prompt the
    /// run will send: a crossover of `parents` copies of the largest seed (or the critique of
    /// it, if that is longer).
    pub fn preflight(
        &self,
        seeds: &[String],
        parents: usize,
    ) -> std::result::Result<llm::Preflight, llm::PreflightError> {
        self.client.preflight(&self.largest_prompt(seeds, parents))
    }

    /// The largest prompt of a run whose designs are like `seeds`.
    pub fn largest_prompt(&self, seeds: &[String], parents: usize) -> Vec<llm::Message> {
        let largest = seeds
            .iter()
            .max_by_key(|s| s.len())
            .cloned()
            .unwrap_or_default();
        let morph = llm::MorphologyInfo {
            xml: largest,
            fitness: Some(0.0),
            structure_tree: String::new(),
            critic_output: String::new(),
        };
        let crossover = self
            .op
            .crossover_messages(&vec![morph.clone(); parents.max(2)], "none yet")
            .unwrap_or_default();
        let critic = self
            .op
            .critic_messages(&llm::CriticInput {
                morphology: morph,
                rollout_statistics: String::new(),
            })
            .unwrap_or_default();
        let size = |m: &[llm::Message]| m.iter().map(|x| x.content.len()).sum::<usize>();
        if size(&critic) > size(&crossover) {
            critic
        } else {
            crossover
        }
    }

    /// `Some(error)` once the client stopped calling after too many consecutive setup
    /// failures: the run should stop at its last checkpoint.
    pub fn halted(&self) -> Option<llm::LlmError> {
        self.client.halted()
    }
}

/// The engine's view of the LLM: stop once the client halted, each individual's tokens, the
/// call log's length for the checkpoint.
impl OperatorService for LlmHandle {
    fn stop_reason(&self) -> Option<String> {
        self.halted().map(|e| e.to_string())
    }

    fn take_usage(&self, id: IndividualId) -> Option<llm::TokenTotals> {
        self.client.call_log()?.take_totals_for(id)
    }

    fn log_bytes(&self) -> Option<u64> {
        self.client.call_log().map(|l| l.byte_len())
    }
}

/// How much of `run_dir/llm_calls.jsonl` belongs to the run's checkpoint: its recorded length
/// when `run_dir` holds a checkpoint, nothing when it holds none (a new run, or one stopped
/// before its seed generation was checkpointed), the whole file for a checkpoint from before
/// the length was recorded.
fn checkpointed_log_bytes(run_dir: &Path) -> Result<Option<u64>> {
    if !crate::rundir::is_run_dir(run_dir) {
        return Ok(Some(0));
    }
    let state = crate::rundir::RunDir::existing(run_dir)?.load_state()?;
    Ok(match state {
        None => Some(0),
        Some(s) => s.llm_calls_bytes,
    })
}

/// Swaps the LLM operators and critic into `parts` (which must already hold the run's
/// validator), logging calls to `run_dir/llm_calls.jsonl` (cut back to the run's checkpoint
/// when `run_dir` holds one, like the run's other logs); the coding prompts state the
/// config's design bounds. The handle is also `parts.service`: the engine stops at its last
/// checkpoint once the client halts, and records each individual's tokens.
pub fn install(
    config: &EvolutionConfig,
    run_dir: &Path,
    parts: &mut Components,
) -> Result<LlmHandle> {
    let err = |e: &dyn std::fmt::Display| EvolutionError::Config(format!("LLM operator: {e}"));
    std::fs::create_dir_all(run_dir).map_err(|e| EvolutionError::io(run_dir, e))?;
    let path = crate::rundir::llm_calls_path(run_dir);
    let log = match checkpointed_log_bytes(run_dir)? {
        Some(bytes) => llm::CallLog::open_truncated(path, bytes),
        None => llm::CallLog::open(path),
    };
    let log = Arc::new(log.map_err(|e| err(&e))?);
    let client = Arc::new(
        llm::LlmClient::new(config.llm.client.clone())
            .map_err(|e| err(&e))?
            .with_call_log(log),
    );
    let prompts = match &config.llm.prompts {
        Some(dir) => llm::PromptSet::load_dir(dir),
        None => llm::PromptSet::builtin(),
    }
    .map_err(|e| err(&e))?;
    let op = Arc::new(
        llm::LlmOperator::new(
            Arc::clone(&client),
            Arc::new(prompts),
            config.task.to_string(),
        )
        .with_design_bounds(crate::setup::bounds(config).describe()),
    );
    let variation = Arc::new(LlmVariation {
        op: Arc::clone(&op),
        validator: Arc::clone(&parts.validator),
    });
    parts.mutate = variation.clone();
    parts.crossover = Some(variation);
    if config.critic {
        parts.critic = Some(Arc::new(LlmCritic {
            op: Arc::clone(&op),
        }));
    }
    let handle = LlmHandle { client, op };
    parts.service = Some(Arc::new(handle.clone()));
    Ok(handle)
}
