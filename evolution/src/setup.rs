//! Assembling a run from its configuration: the seed designs of a task, the task factory, and
//! the [`Components`] the CLI uses (MJCF validator, the configured operator, the heuristic
//! critic, PPO evaluation in worker processes, TED distance). Programs embedding the engine can
//! use these as they are or replace any part; a program with its own task passes its
//! [`TaskFactory`] to [`components_with`] and [`RlEvaluator::new`].

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use tasks::{BuiltinTask, TaskFactory};

use crate::bounds::DesignBounds;
use crate::config::{EvaluationConfig, EvolutionConfig, ExecutorKind, OperatorKind};
use crate::critic::HeuristicCritic;
use crate::engine::{Components, SeedDesign};
use crate::error::{EvolutionError, Result};
use crate::evaluate::Evaluator;
use crate::evaluate::executor::{Executor, LocalExecutor};
use crate::evaluate::process::{self, Cancel};
use crate::evaluate::slurm::{SlurmExecutor, split_options};
use crate::evaluate::subprocess::SubprocessEvaluator;
use crate::mjcf_validator::MjcfValidator;
use crate::operators::blind::BlindOperator;
use crate::operators::builtin::BuiltinOperator;
use crate::operators::rgs::RgsOperator;
use crate::operators::{Crossover, Mutate};
use crate::rl_evaluator::RlEvaluator;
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

/// The task factory of a configuration with a built-in task: the benchmark on the configured
/// backend, with episodes of `fitness.horizon` steps. A custom task is an error (its program
/// supplies the factory).
pub fn task_factory(config: &EvolutionConfig) -> Result<Arc<dyn TaskFactory>> {
    let Some(kind) = config.task.kind() else {
        return Err(EvolutionError::Config(format!(
            "task `{}` is not a built-in task (hopper, ant, swimmer, gap); a custom task needs \
             the program that defines it to supply its TaskFactory",
            config.task
        )));
    };
    Ok(Arc::new(
        BuiltinTask::new(kind, config.backend).with_horizon(config.fitness.horizon),
    ))
}

/// The evaluator the configuration asks for: PPO in local worker processes (`worker` is the
/// command that serves [`crate::evaluate::worker`] requests), or in this process. A
/// configuration with the Slurm executor needs its run directory: use [`evaluator_with`] and
/// [`executor`].
pub fn evaluator(
    config: &EvolutionConfig,
    worker: Option<(PathBuf, Vec<String>)>,
) -> Result<Arc<dyn Evaluator>> {
    if config.evaluation.executor != ExecutorKind::Local && worker.is_some() {
        return Err(EvolutionError::Config(format!(
            "evaluation.executor {} needs the run directory: build the evaluator with \
             setup::evaluator_with and setup::executor",
            config.evaluation.executor
        )));
    }
    evaluator_with(config, worker, Arc::new(LocalExecutor))
}

/// The evaluator of a configuration with its workers run by `executor` (PPO in this process
/// when there is no `worker` command or `evaluation.subprocess` is off).
pub fn evaluator_with(
    config: &EvolutionConfig,
    worker: Option<(PathBuf, Vec<String>)>,
    executor: Arc<dyn Executor>,
) -> Result<Arc<dyn Evaluator>> {
    Ok(match worker {
        Some((program, args)) if config.evaluation.subprocess => Arc::new(SubprocessEvaluator {
            executor,
            ..SubprocessEvaluator::local(
                program,
                args,
                Duration::from_secs_f64(config.evaluation.timeout_seconds),
            )
        }),
        _ => Arc::new(rl_evaluator(config)?),
    })
}

/// Where the worker jobs of the run in `run_dir` run (`evaluation.executor`): local child
/// processes, or Slurm jobs with `evaluation.executor_opts` (checked to answer `sinfo`, and
/// cancelled by [`process::interrupt`] for as long as the executor lives). Call
/// [`Executor::cancel_stale`] once the run directory is known to be this run's.
pub fn executor(evaluation: &EvaluationConfig, run_dir: &Path) -> Result<Arc<dyn Executor>> {
    let executor: Arc<dyn Executor> = match evaluation.executor {
        ExecutorKind::Local => Arc::new(LocalExecutor),
        ExecutorKind::Slurm => {
            let slurm = SlurmExecutor::new(run_dir, split_options(&evaluation.executor_opts))
                .and_then(|s| s.check().map(|()| s))
                .map_err(|e| EvolutionError::Config(format!("evaluation.executor slurm: {e}")))?;
            let slurm = Arc::new(slurm);
            let hook: Arc<dyn Cancel> = slurm.clone();
            process::on_interrupt(&hook);
            slurm
        }
    };
    Ok(executor)
}

/// The in-process PPO evaluator of a configuration with a built-in task (what a worker
/// process runs).
pub fn rl_evaluator(config: &EvolutionConfig) -> Result<RlEvaluator> {
    Ok(RlEvaluator::new(
        config.fitness.ppo.clone(),
        task_factory(config)?,
    ))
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
    components_with(config, task_factory(config)?, evaluator)
}

/// The components of a run with a built-in operator on the tasks `tasks` builds (validated by
/// a stability rollout on them). `tasks.id()` must be the configured task.
pub fn components_with(
    config: &EvolutionConfig,
    tasks: Arc<dyn TaskFactory>,
    evaluator: Arc<dyn Evaluator>,
) -> Result<Components> {
    if tasks.id() != config.task {
        return Err(EvolutionError::Config(format!(
            "the task factory builds the {} task but the run is for {}",
            tasks.id(),
            config.task
        )));
    }
    let (mutate, crossover) = operators(config.operator)?;
    Ok(Components {
        validator: Arc::new(MjcfValidator {
            tasks,
            bounds: bounds(config),
            stability_steps: config.validation.stability_steps,
        }),
        mutate,
        crossover,
        critic: if config.critic {
            Some(Arc::new(HeuristicCritic))
        } else {
            None
        },
        evaluator,
        distance: Arc::new(TedDistance::new()),
        models: Some(Arc::new(ParsedModels::default())),
        service: None,
    })
}
