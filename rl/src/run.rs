//! A complete training run into a directory (what `morphogen train` does): PPO with periodic
//! deterministic evaluation, `metrics.csv`, `curve.png`, `summary.json` and two checkpoints,
//! `latest/` and `best/` (highest evaluation return).
//!
//! ```text
//! OUT/metrics.csv   one row per iteration (columns: metrics::CSV_HEADER)
//! OUT/curve.png     training and evaluation return against steps
//! OUT/latest/       checkpoint after the last iteration (a `Checkpoint` directory)
//! OUT/best/         checkpoint with the best evaluation return
//! OUT/summary.json  RunSummary
//! ```
//!
//! [`TrainDir`] names these files and reads them back; the final evaluations of the `lab`
//! crate keep one such directory per design and seed, and the policies an evolution run
//! stores are the same checkpoint directories.

use std::path::{Path, PathBuf};

use crate::checkpoint::Checkpoint;
use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::evaluate::{EvalStats, evaluate};
use crate::metrics::{MetricsLog, plot_curve};
use crate::policy::Policy;
use crate::robot::RobotSetup;
use crate::trainer::{Flow, IterationStats, Trainer};

/// A training run's directory: the names of its files and a typed reader.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrainDir {
    root: PathBuf,
}

impl TrainDir {
    /// The training run in directory `root` (nothing is read or created).
    pub fn new(root: impl Into<PathBuf>) -> TrainDir {
        TrainDir { root: root.into() }
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `metrics.csv`: one row per iteration.
    pub fn metrics(&self) -> PathBuf {
        self.root.join("metrics.csv")
    }

    /// `curve.png`.
    pub fn curve(&self) -> PathBuf {
        self.root.join("curve.png")
    }

    /// `latest/`: the checkpoint after the last iteration.
    pub fn latest(&self) -> PathBuf {
        self.root.join("latest")
    }

    /// `best/`: the checkpoint with the best evaluation return.
    pub fn best(&self) -> PathBuf {
        self.root.join("best")
    }

    /// `summary.json`.
    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.json")
    }

    /// Reads `summary.json`.
    pub fn read_summary(&self) -> Result<RunSummary> {
        let path = self.summary();
        let text = std::fs::read_to_string(&path).map_err(|source| RlError::Io {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| RlError::Json { path, source })
    }

    /// Writes `summary.json`.
    pub fn write_summary(&self, summary: &RunSummary) -> Result<()> {
        let path = self.summary();
        let text = serde_json::to_string_pretty(summary).map_err(|source| RlError::Json {
            path: path.clone(),
            source,
        })?;
        std::fs::write(&path, text).map_err(|source| RlError::Io { path, source })
    }
}

/// Where a run starts from.
#[derive(Debug, Clone)]
pub enum Start {
    /// A fresh policy of this architecture.
    Fresh(PolicyKind),
    /// An existing policy (e.g. a loaded checkpoint); it is re-bound to the run's robot.
    From(Box<Policy>),
}

/// Settings of a run besides PPO's.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunOptions {
    /// Environment steps to train for (whole iterations; at least this many).
    pub steps: u64,
    /// Seed of everything random in the run.
    pub seed: u64,
    /// Output directory (created).
    pub out: PathBuf,
    /// Evaluate and checkpoint every this many steps (0: only at the end).
    pub eval_every: u64,
    /// Deterministic episodes per evaluation.
    pub eval_episodes: usize,
    /// Canonical hash of the robot, stored in the checkpoints.
    pub robot_hash: String,
}

/// What a run did; also written to `OUT/summary.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSummary {
    /// The task.
    pub task: tasks::TaskId,
    /// Architecture.
    pub policy: PolicyKind,
    /// Environment steps taken in this run.
    pub steps: u64,
    /// Total steps the policy has been trained for (including a loaded start).
    pub policy_steps: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Mean environment steps per second (training, excluding evaluations).
    pub train_fps: f64,
    /// Evaluation of the final policy.
    pub final_eval: EvalStats,
    /// The best evaluation (the `best/` checkpoint).
    pub best_eval: EvalStats,
    /// Steps at which the best evaluation was taken.
    pub best_step: u64,
    /// Episodes that ended in an unstable simulation during training.
    pub unstable_episodes: usize,
    /// PPO configuration used.
    pub config: PpoConfig,
    /// Run settings.
    pub options: RunOptions,
}

/// Receives progress while a run goes on.
pub trait RunProgress {
    /// After every iteration, with the evaluation when one ran.
    fn iteration(&mut self, stats: &IterationStats, eval: Option<&EvalStats>);
}

/// No-op progress.
impl RunProgress for () {
    fn iteration(&mut self, _stats: &IterationStats, _eval: Option<&EvalStats>) {}
}

/// Seed of evaluation episodes of a run (fixed for the run, so evaluations compare).
fn eval_seed(seed: u64) -> u64 {
    seed ^ 0x5eed_e7a1_0000_0001
}

/// Trains on `robot` from `start` with `config`, writing everything into `options.out`.
pub fn train_run(
    robot: &RobotSetup,
    start: Start,
    config: &PpoConfig,
    options: &RunOptions,
    progress: &mut dyn RunProgress,
) -> Result<RunSummary> {
    config.validate()?;
    if options.eval_episodes == 0 {
        return Err(RlError::BadConfig(
            "eval_episodes must be at least 1".into(),
        ));
    }
    let out = &options.out;
    let dir = TrainDir::new(out);
    std::fs::create_dir_all(out).map_err(|source| RlError::Io {
        path: out.clone(),
        source,
    })?;
    let env = robot.pool(config.num_envs, crate::robot::pool_seed(options.seed))?;
    let policy = match start {
        Start::Fresh(kind) => Policy::new(kind, env.spec(), config, options.seed)?,
        Start::From(policy) => policy.rebind(env.spec())?,
    };
    let kind = policy.kind();
    let mut eval_tasks = robot.tasks(options.eval_episodes.min(8))?;
    let mut log = MetricsLog::create(dir.metrics())?;
    let mut trainer = Trainer::new(policy, env, config.clone(), options.seed)?;

    let mut best: Option<(EvalStats, u64)> = None;
    let mut last_eval: Option<(EvalStats, u64)> = None;
    let mut next_eval = if options.eval_every == 0 {
        u64::MAX
    } else {
        options.eval_every
    };
    let mut train_secs = 0.0;
    let start_time = std::time::Instant::now();
    let mut failure: Option<RlError> = None;
    // Evaluates `policy` after `steps` steps, saves it as `latest/` and, when it beats the
    // best so far, as `best/`.
    let evaluate_and_save = |policy: &Policy,
                             tasks: &mut [Box<dyn tasks::Task>],
                             best: &mut Option<(EvalStats, u64)>,
                             steps: u64|
     -> Result<EvalStats> {
        let e = evaluate(
            policy,
            tasks,
            options.eval_episodes,
            eval_seed(options.seed),
        )?;
        let save = |dir: &Path| -> Result<()> {
            let mut ckpt =
                Checkpoint::new(policy.clone(), options.robot_hash.clone(), options.seed);
            ckpt.meta.eval = Some(e.clone());
            ckpt.save(dir)
        };
        save(&dir.latest())?;
        if best
            .as_ref()
            .is_none_or(|(b, _)| e.return_mean > b.return_mean)
        {
            save(&dir.best())?;
            *best = Some((e.clone(), steps));
        }
        Ok(e)
    };
    let report = trainer.train(options.steps, &mut |stats, policy| {
        train_secs += stats.rollout_secs + stats.update_secs;
        let mut eval = None;
        if stats.steps >= next_eval {
            while next_eval <= stats.steps {
                next_eval = next_eval.saturating_add(options.eval_every);
            }
            let e = evaluate_and_save(policy, &mut eval_tasks, &mut best, stats.steps)?;
            last_eval = Some((e.clone(), stats.steps));
            eval = Some(e);
        }
        if let Err(e) = log.push(stats, eval.as_ref()) {
            failure = Some(e);
            return Ok(Flow::Stop);
        }
        progress.iteration(stats, eval.as_ref());
        Ok(Flow::Continue)
    })?;
    if let Some(e) = failure {
        return Err(e);
    }
    let policy = trainer.policy();
    let final_eval = match last_eval {
        Some((e, at)) if at == trainer.steps() => e,
        _ => evaluate_and_save(policy, &mut eval_tasks, &mut best, trainer.steps())?,
    };
    let (best_eval, best_step) = best.unwrap_or((final_eval.clone(), trainer.steps()));
    plot_curve(
        log.rows(),
        &format!("{} · {} policy · seed {}", robot.task(), kind, options.seed),
        dir.curve(),
    )?;
    let summary = RunSummary {
        task: robot.task(),
        policy: kind,
        steps: report.steps,
        policy_steps: policy.steps_trained(),
        seconds: start_time.elapsed().as_secs_f64(),
        train_fps: report.steps as f64 / train_secs.max(1e-9),
        final_eval,
        best_eval,
        best_step,
        unstable_episodes: trainer.env().unstable_episodes(),
        config: config.clone(),
        options: options.clone(),
    };
    dir.write_summary(&summary)?;
    Ok(summary)
}
