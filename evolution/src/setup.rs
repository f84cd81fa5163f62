//! Assembling a run from its configuration: the seed designs of a task, and the
//! [`Components`] the CLI uses (MJCF validator, the configured operator, the heuristic critic,
//! PPO evaluation in worker processes, TED distance). Programs embedding the engine can use
//! these as they are or replace any part.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use crate::bounds::DesignBounds;
use crate::config::{EvolutionConfig, OperatorKind};
use crate::critic::HeuristicCritic;
use crate::engine::{Components, SeedDesign};
use crate::error::{EvolutionError, Result};
use crate::evaluate::Evaluator;
use crate::evaluate::subprocess::SubprocessEvaluator;
use crate::mjcf_validator::MjcfValidator;
use crate::operators::blind::BlindOperator;
use crate::operators::builtin::BuiltinOperator;
use crate::operators::rgs::RgsOperator;
use crate::operators::{Crossover, Mutate};
use crate::rl_evaluator::RlEvaluator;
use crate::tasks::{BuiltinTask, TaskFactory};
use crate::ted_distance::{ParsedModels, TedDistance};

/// Reads every `*.xml` in `dir`, sorted by file name.
pub fn load_seeds(dir: &Path) -> Result<Vec<SeedDesign>> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| EvolutionError::Seeds(format!("{}: {e}", dir.display())))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(EvolutionError::Seeds(format!(
            "no *.xml seed designs in {}",
            dir.display()
        )));
    }
    files
        .iter()
        .map(|f| {
            let xml = std::fs::read_to_string(f).map_err(|e| EvolutionError::io(f, e))?;
            Ok(SeedDesign {
                name: f
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                xml,
            })
        })
        .collect()
}

/// The seed directory of a run: `config.seeds_dir`, else `assets/seeds/<task>` under the
/// current directory, else under `fallback_root` (the source checkout).
pub fn seeds_dir(config: &EvolutionConfig, fallback_root: Option<&Path>) -> PathBuf {
    if let Some(d) = &config.seeds_dir {
        return d.clone();
    }
    let rel = Path::new("assets").join("seeds").join(&config.task);
    if rel.is_dir() {
        return rel;
    }
    match fallback_root {
        Some(root) if root.join(&rel).is_dir() => root.join(rel),
        _ => rel,
    }
}

/// The evaluator the configuration asks for: PPO in worker processes (`worker` is the
/// command that serves [`crate::evaluate::worker`] requests), or in this process.
pub fn evaluator(
    config: &EvolutionConfig,
    worker: Option<(PathBuf, Vec<String>)>,
) -> Arc<dyn Evaluator> {
    match worker {
        Some((program, args)) if config.evaluation.subprocess => {
            Arc::new(SubprocessEvaluator::local(
                program,
                args,
                Duration::from_secs_f64(config.evaluation.timeout_seconds),
            ))
        }
        _ => Arc::new(rl_evaluator(config)),
    }
}

/// The in-process PPO evaluator of a configuration (what a worker process runs).
pub fn rl_evaluator(config: &EvolutionConfig) -> RlEvaluator {
    RlEvaluator::new(config.fitness.ppo.clone())
}

/// A mutation operator and, when it has one, a crossover operator.
pub type Variation = (Arc<dyn Mutate>, Option<Arc<dyn Crossover>>);

/// The variation operators of an operator kind. For `Llm` these are the built-in ones: call
/// [`crate::llm_operators::install`] to put the LLM in their place.
pub fn operators(kind: OperatorKind) -> Result<Variation> {
    Ok(match kind {
        OperatorKind::Builtin => {
            let op = Arc::new(BuiltinOperator::default());
            (op.clone(), Some(op))
        }
        OperatorKind::Blind => (Arc::new(BlindOperator::default()), None),
        OperatorKind::Rgs => (Arc::new(RgsOperator::default()), None),
        OperatorKind::Llm => {
            // placeholders until `llm_operators::install` swaps in the LLM (it needs the run
            // directory for its call log): the built-in operator
            let op = Arc::new(BuiltinOperator::default());
            (op.clone(), Some(op))
        }
    })
}

/// The bounds in force for a configuration.
pub fn bounds(config: &EvolutionConfig) -> DesignBounds {
    config
        .validation
        .bounds
        .clone()
        .unwrap_or_else(|| DesignBounds::for_task(&config.task))
}

/// The components of a run on a built-in task with a built-in operator.
pub fn components(config: &EvolutionConfig, evaluator: Arc<dyn Evaluator>) -> Result<Components> {
    let tasks: Arc<dyn TaskFactory> =
        Arc::new(BuiltinTask::new(&config.task, config.backend).map_err(EvolutionError::Config)?);
    let (mutate, crossover) = operators(config.operator)?;
    Ok(Components {
        validator: Arc::new(MjcfValidator {
            tasks,
            bounds: bounds(config),
            stability_steps: config.validation.stability_steps,
        }),
        mutate,
        crossover,
        critic: Some(Arc::new(HeuristicCritic)),
        evaluator,
        distance: Arc::new(TedDistance::new()),
        models: Some(Arc::new(ParsedModels::default())),
    })
}
