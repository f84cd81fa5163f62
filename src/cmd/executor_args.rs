//! The executor flags `evolve` and `experiment` share (flattened into both with clap).

use evolution::config::{EvaluationConfig, ExecutorKind};
use evolution::resume::Requested;

/// Where worker processes run.
#[derive(clap::Args)]
pub struct ExecutorArgs {
    /// Where worker processes run: local (child processes) or slurm (one `srun` each: a job,
    /// or a step of the allocation when the engine runs under sbatch/salloc). Accepted with
    /// --resume (recorded in config_history.jsonl).
    #[arg(long)]
    pub executor: Option<ExecutorKind>,
    /// Options for every `srun` of the slurm executor, e.g. "--partition=cpu -c 4 --time=30"
    /// (-c sets each worker's CPUs and threads). Accepted with --resume.
    #[arg(long, allow_hyphen_values = true)]
    pub executor_opts: Option<String>,
}

impl ExecutorArgs {
    /// Overrides the configured settings with the flags given.
    pub fn apply(&self, evaluation: &mut EvaluationConfig) {
        if let Some(e) = self.executor {
            evaluation.executor = e;
        }
        if let Some(o) = &self.executor_opts {
            evaluation.executor_opts = o.clone();
        }
    }

    /// The executor settings the flags ask for, when they name an executor.
    pub fn evaluation(&self) -> Option<EvaluationConfig> {
        let mut e = EvaluationConfig {
            executor: self.executor?,
            ..EvaluationConfig::default()
        };
        self.apply(&mut e);
        Some(e)
    }

    /// The settings `--resume` is asked for (recorded when they change the stored ones).
    pub fn requests(&self) -> Vec<Requested> {
        let mut r = Vec::new();
        if let Some(e) = self.executor {
            r.push(Requested::new("--executor", "evaluation.executor", e));
        }
        if let Some(o) = &self.executor_opts {
            r.push(Requested::new(
                "--executor-opts",
                "evaluation.executor_opts",
                o,
            ));
        }
        r
    }
}

/// Where the training jobs of a final evaluation writing into `out` run: in this process
/// (`None`), or as `morphogen train-worker` processes through the executor `evaluation`
/// names (its jobs logged in `out/jobs.jsonl`; jobs an earlier run into `out` left running
/// are cancelled first).
pub fn train_runner(
    evaluation: Option<&EvaluationConfig>,
    out: &std::path::Path,
) -> anyhow::Result<lab::Runner> {
    let Some(evaluation) = evaluation else {
        return Ok(lab::Runner::Threads);
    };
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("creating {}: {e}", out.display()))?;
    let executor = evolution::setup::executor(evaluation, out)?;
    let stale = executor
        .cancel_stale()
        .map_err(|e| anyhow::anyhow!("cancelling stale jobs of {}: {e}", out.display()))?;
    if !stale.is_empty() {
        eprintln!(
            "cancelled {} stale job(s): {}",
            stale.len(),
            stale.join(", ")
        );
    }
    let exe = std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("locating the morphogen binary for training workers: {e}"))?;
    Ok(lab::Runner::Workers(lab::TrainWorkers {
        executor,
        worker: evolution::evaluate::process::WorkerCommand::new(
            exe,
            vec!["train-worker".to_string()],
        ),
    }))
}
