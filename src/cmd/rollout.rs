//! `morphogen rollout`: runs a task with a policy, random or zero actions and writes the
//! trajectory (root pose, body poses, actions, rewards; schema in `docs/trajectory.md`) as JSON.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Context;
use physics::Backend;
use tasks::{Controller, Observation, TaskKind, TaskOptions};

/// Arguments of `morphogen rollout`.
#[derive(clap::Args)]
#[command(group = clap::ArgGroup::new("controller").args(["policy", "random", "zero"]))]
pub struct Args {
    /// Robot file (default: the task's starting robot, `assets/robots/<task>.xml`).
    pub xml: Option<PathBuf>,
    /// Task: hopper, ant, swimmer or gap.
    #[arg(long)]
    pub task: TaskKind,
    /// Act with the trained policy in this checkpoint directory (deterministic mean actions).
    #[arg(long, value_name = "DIR")]
    pub policy: Option<PathBuf>,
    /// Act with uniform random actions in each actuator's control range (the default).
    #[arg(long)]
    pub random: bool,
    /// Act with all-zero actions.
    #[arg(long)]
    pub zero: bool,
    /// Control steps to record (episodes are reset and continued until then).
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Output file (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Simulator backend: articulated or rapier.
    #[arg(long, default_value = "articulated")]
    pub backend: Backend,
    /// Seed of the reset noise and of random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (model, label) = match &args.xml {
        Some(path) => (
            mjcf::parse_file(path).with_context(|| format!("loading {}", path.display()))?,
            path.display().to_string(),
        ),
        None => (
            tasks::starting_robot(args.task).context("loading the starting robot")?,
            tasks::starting_robot_path(args.task).to_string(),
        ),
    };
    let hash = mjcf::canonical_hash(&model);
    let model = Arc::new(model);
    let mut task = tasks::make(args.task, model, args.backend, &TaskOptions::default())?;

    let trajectory = if let Some(dir) = &args.policy {
        let checkpoint = rl::Checkpoint::load(dir)
            .with_context(|| format!("loading the policy in {}", dir.display()))?;
        let policy = checkpoint.policy_for(task.spec(), &hash)?.inference();
        let mut act = |obs: &Observation| policy.act_mean(&[obs]).map_err(|e| e.to_string());
        let mut controller = Controller::Policy(&mut act);
        tasks::trajectory::record(&mut *task, &mut controller, args.steps, args.seed, &label)?
    } else {
        let mut controller = if args.zero {
            Controller::Zero
        } else {
            Controller::Random
        };
        tasks::trajectory::record(&mut *task, &mut controller, args.steps, args.seed, &label)?
    };

    let json = serde_json::to_string(&trajectory)?;
    if args.out.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        out.write_all(json.as_bytes())?;
        out.write_all(b"\n")?;
    } else {
        std::fs::write(&args.out, json)
            .with_context(|| format!("writing {}", args.out.display()))?;
        let episodes = &trajectory.episodes;
        let last = episodes.last();
        eprintln!(
            "wrote {}: {} episode(s), {} steps, last episode return {:.2}, distance {:.3} m",
            args.out.display(),
            episodes.len(),
            episodes.iter().map(|e| e.length).sum::<usize>(),
            last.map_or(0.0, |e| e.episode_return),
            last.map_or(0.0, |e| e.distance),
        );
    }
    Ok(ExitCode::SUCCESS)
}
