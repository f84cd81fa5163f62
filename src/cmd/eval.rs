//! `morphogen eval`: deterministic (mean-action) evaluation of a trained policy on a robot —
//! by default the robot it was trained on (`robot.xml` next to the checkpoint) — printing mean
//! ± std of return and distance, or a JSON object with `--json`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use physics::Backend;
use rl::evaluate::{EpisodeResult, EvalStats};
use rl::{Checkpoint, RobotSetup};
use tasks::{BuiltinTask, TaskKind};

/// The trained policy and the robot to run it on (`eval`, `replay-mujoco`).
#[derive(clap::Args)]
pub struct PolicyArgs {
    /// Robot MJCF file (default: the robot the policy was trained on).
    pub xml: Option<PathBuf>,
    /// Task (default: the policy's).
    #[arg(long)]
    pub task: Option<TaskKind>,
    /// Checkpoint directory, or a `train` output directory (its best/ checkpoint is used).
    #[arg(long)]
    pub policy: PathBuf,
}

/// Arguments of `morphogen eval`.
#[derive(clap::Args)]
pub struct Args {
    /// The policy and the robot.
    #[command(flatten)]
    pub target: PolicyArgs,
    /// Episodes per seed.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Evaluation seeds (comma separated); episodes of all seeds are pooled.
    #[arg(long, value_delimiter = ',', default_value = "0")]
    pub seeds: Vec<u64>,
    /// Physics backend: articulated or rapier.
    #[arg(long, default_value = "articulated")]
    pub backend: Backend,
    /// Control steps per episode (default: the task's, 1000).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The checkpoint directory `dir` names: itself, or `dir/best`, or `dir/latest`.
fn checkpoint_dir(dir: &Path) -> anyhow::Result<PathBuf> {
    for candidate in [dir.to_path_buf(), dir.join("best"), dir.join("latest")] {
        if candidate.join(rl::checkpoint::META_FILE).is_file() {
            return Ok(candidate);
        }
    }
    anyhow::bail!(
        "{} is not a checkpoint (no {} in it, nor in best/ or latest/)",
        dir.display(),
        rl::checkpoint::META_FILE
    )
}

/// A checkpoint with its task and robot, as `eval` and `replay-mujoco` find them.
pub struct Loaded {
    /// The checkpoint directory.
    pub dir: PathBuf,
    /// The checkpoint.
    pub ckpt: Checkpoint,
    /// The task (the policy's).
    pub task: TaskKind,
    /// The robot file.
    pub xml: PathBuf,
    /// The robot.
    pub model: mjcf::Model,
    /// Its canonical hash.
    pub hash: String,
}

/// Loads the checkpoint `args.policy` names (a checkpoint or a `train` output directory),
/// checks `args.task` against it and loads the robot (`args.xml`, else the `robot.xml` it was
/// trained on).
pub fn load(args: &PolicyArgs) -> anyhow::Result<Loaded> {
    let xml = args.xml.as_deref();
    let dir = checkpoint_dir(&args.policy)?;
    let ckpt =
        Checkpoint::load(&dir).with_context(|| format!("loading checkpoint {}", dir.display()))?;
    let Some(trained_on) = ckpt.meta.task.kind() else {
        anyhow::bail!(
            "the policy in {} was trained on the custom task `{}`; this command runs the built-in tasks",
            dir.display(),
            ckpt.meta.task
        );
    };
    let task = args.task.unwrap_or(trained_on);
    if task != trained_on {
        anyhow::bail!(
            "the policy in {} was trained on the {trained_on} task, not {task}",
            dir.display()
        );
    }
    let xml = match xml {
        Some(p) => p.to_path_buf(),
        None => [dir.join("robot.xml"), dir.join("../robot.xml")]
            .into_iter()
            .find(|p| p.is_file())
            .with_context(|| {
                format!(
                    "no robot given and no robot.xml next to {}; pass the robot's XML file",
                    dir.display()
                )
            })?,
    };
    let model = mjcf::parse_file(&xml).with_context(|| format!("loading {}", xml.display()))?;
    let hash = mjcf::canonical_hash(&model);
    Ok(Loaded {
        dir,
        ckpt,
        task,
        xml,
        model,
        hash,
    })
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    let loaded = load(&args.target)?;
    let (dir, ckpt, task, xml, hash) = (
        loaded.dir,
        loaded.ckpt,
        loaded.task,
        loaded.xml,
        loaded.hash,
    );
    let model = loaded.model;
    let mut factory = BuiltinTask::new(task, args.backend);
    if let Some(h) = args.horizon {
        factory = factory.with_horizon(h);
    }
    let robot = RobotSetup::new(Arc::new(factory), Arc::new(model));
    let mut tasks = robot.tasks(args.episodes.min(8))?;
    let policy = ckpt.policy_for(tasks[0].spec(), &hash)?;
    let mut episodes: Vec<EpisodeResult> = Vec::new();
    for &seed in &args.seeds {
        let stats = rl::evaluate(&policy, &mut tasks, args.episodes, seed)?;
        episodes.extend(stats.per_episode);
    }
    let stats = EvalStats::from_episodes(episodes);
    if args.json {
        let out = serde_json::json!({
            "return_mean": stats.return_mean,
            "return_std": stats.return_std,
            "distance_mean": stats.distance_mean,
            "distance_std": stats.distance_std,
            "length_mean": stats.length_mean,
            "episodes": stats.episodes,
            "unstable": stats.unstable,
            "task": task.name(),
            "policy": ckpt.meta.policy.name(),
            "checkpoint": dir.display().to_string(),
            "robot": xml.display().to_string(),
            "seeds": args.seeds,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{task} · {} policy · {} episodes (seeds {:?})",
            ckpt.meta.policy, stats.episodes, args.seeds
        );
        println!(
            "return   {:.1} ± {:.1}",
            stats.return_mean, stats.return_std
        );
        println!(
            "distance {:.3} ± {:.3} m",
            stats.distance_mean, stats.distance_std
        );
        println!("length   {:.1}", stats.length_mean);
        if stats.unstable > 0 {
            println!("unstable {} episodes", stats.unstable);
        }
    }
    Ok(ExitCode::SUCCESS)
}
