//! `morphogen train`: PPO on one robot (the task's starting robot by default) into a run
//! directory — progress bar, `metrics.csv`, `curve.png`, `latest/` and `best/` checkpoints,
//! `summary.json`, and `robot.xml` (the canonical XML of the robot trained on). All the work is
//! in [`rl::train_run`].

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use indicatif::ProgressBar;
use physics::Backend;
use rl::{Checkpoint, IterationStats, PolicyKind, PpoConfig, RobotSetup, RunOptions, Start};
use tasks::{BuiltinTask, TaskKind};

/// Arguments of `morphogen train`.
#[derive(clap::Args)]
pub struct Args {
    /// Task: hopper, ant, swimmer or gap.
    pub task: TaskKind,
    /// Robot MJCF file (default: the task's starting robot, assets/robots/TASK.xml).
    #[arg(long)]
    pub xml: Option<PathBuf>,
    /// Policy architecture: graph (any morphology) or mlp (this robot only).
    #[arg(long, default_value = "graph")]
    pub policy: PolicyKind,
    /// Environment steps to train for (rounded up to whole PPO iterations).
    #[arg(long)]
    pub steps: u64,
    /// Seed of everything random in the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Start from this checkpoint (fine-tuning; a graph policy may come from another robot).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Physics backend: articulated or rapier.
    #[arg(long, default_value = "articulated")]
    pub backend: Backend,
    /// PPO configuration as JSON (any subset of rl::PpoConfig's fields; with --init the
    /// checkpoint's configuration is the base).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Evaluate and checkpoint every this many steps (default: a tenth of --steps; 0 = only at
    /// the end).
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Deterministic episodes per evaluation.
    #[arg(long, default_value_t = 5)]
    pub eval_episodes: usize,
    /// Control steps per episode (default: the task's, 1000).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the run summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The progress bar: steps, fps, mean return.
struct Bar(ProgressBar);

impl rl::RunProgress for Bar {
    fn iteration(&mut self, stats: &IterationStats, eval: Option<&rl::EvalStats>) {
        self.0.set_position(stats.steps);
        let ret = if stats.episode_return.is_finite() {
            format!("{:.1}", stats.episode_return)
        } else {
            "–".into()
        };
        let eval = eval.map_or(String::new(), |e| format!(" · eval {:.1}", e.return_mean));
        self.0
            .set_message(format!("{:.0} steps/s · return {ret}{eval}", stats.fps));
    }
}

/// Merges a JSON object of overrides into `base`.
fn apply_overrides(base: &PpoConfig, path: &PathBuf) -> anyhow::Result<PpoConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let overrides: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let serde_json::Value::Object(overrides) = overrides else {
        anyhow::bail!(
            "{}: expected a JSON object of PpoConfig fields",
            path.display()
        );
    };
    let mut merged = serde_json::to_value(base)?;
    if let serde_json::Value::Object(m) = &mut merged {
        for (k, v) in overrides {
            if !m.contains_key(&k) {
                anyhow::bail!("{}: `{k}` is not a PpoConfig field", path.display());
            }
            m.insert(k, v);
        }
    }
    serde_json::from_value(merged)
        .with_context(|| format!("{}: bad PpoConfig value", path.display()))
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = match &args.xml {
        Some(path) => {
            mjcf::parse_file(path).with_context(|| format!("loading {}", path.display()))?
        }
        None => tasks::starting::starting_robot(args.task)
            .with_context(|| format!("loading the {} starting robot", args.task))?,
    };
    let hash = mjcf::canonical_hash(&model);
    let canonical = mjcf::write(&model);
    let mut task = BuiltinTask::new(args.task, args.backend);
    if let Some(h) = args.horizon {
        task = task.with_horizon(h);
    }
    let robot = RobotSetup::new(Arc::new(task), Arc::new(model));

    let (start, base) = match &args.init {
        Some(dir) => {
            let ckpt = Checkpoint::load(dir)
                .with_context(|| format!("loading checkpoint {}", dir.display()))?;
            if ckpt.meta.task != args.task {
                anyhow::bail!(
                    "checkpoint {} was trained on the {} task, not {}",
                    dir.display(),
                    ckpt.meta.task,
                    args.task
                );
            }
            // The MLP rule (same robot only) is checked against the robot hash here; the
            // graph policy re-binds to the new tree inside the run.
            let spec = ckpt.meta.spec.clone();
            if ckpt.meta.policy == PolicyKind::Mlp {
                ckpt.policy_for(&spec, &hash)?;
            }
            let config = ckpt.meta.config.clone();
            (Start::From(Box::new(ckpt.policy)), config)
        }
        None => (Start::Fresh(args.policy), PpoConfig::default()),
    };
    let config = match &args.config {
        Some(path) => apply_overrides(&base, path)?,
        None => base,
    };
    let options = RunOptions {
        steps: args.steps,
        seed: args.seed,
        out: args.out.clone(),
        eval_every: args.eval_every.unwrap_or((args.steps / 10).max(1)),
        eval_episodes: args.eval_episodes,
        robot_hash: hash,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    std::fs::write(args.out.join("robot.xml"), canonical)
        .with_context(|| format!("writing {}", args.out.join("robot.xml").display()))?;

    let bar = super::progress_bar(
        args.quiet,
        args.steps,
        "[{elapsed_precise}] [{bar:30}] {pos}/{len} steps · {msg}",
    );
    let mut progress = Bar(bar);
    let summary = rl::train_run(&robot, start, &config, &options, &mut progress)?;
    progress.0.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let e = &summary.final_eval;
        println!(
            "trained {} {} policy for {} steps in {:.0} s",
            summary.task, summary.policy, summary.steps, summary.seconds
        );
        println!(
            "final: return {:.1} ± {:.1}, distance {:.2} ± {:.2} m, length {:.0} ({} episodes)",
            e.return_mean, e.return_std, e.distance_mean, e.distance_std, e.length_mean, e.episodes
        );
        println!(
            "best:  return {:.1} at {} steps → {}",
            summary.best_eval.return_mean,
            summary.best_step,
            args.out.join("best").display()
        );
        println!("env_steps_per_s {:.0}", summary.env_steps_per_s);
    }
    Ok(ExitCode::SUCCESS)
}
