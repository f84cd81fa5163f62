//! `morphogen replay-mujoco`: a policy trained by `morphogen train`, run in real MuJoCo beside
//! our simulator — returns and distances side by side (`rl::mujoco::replay_mujoco`). Needs
//! `MORPHOGEN_PYTHON`: a Python with `mujoco==4.0.1`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use physics::Backend;
use rl::RobotSetup;
use rl::mujoco::{MujocoReplay, replay_mujoco};

use super::eval::{Loaded, PolicyArgs, load};

/// Arguments of `morphogen replay-mujoco`.
#[derive(clap::Args)]
pub struct Args {
    /// The policy and the robot.
    #[command(flatten)]
    pub target: PolicyArgs,
    /// Episodes on each simulator.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Evaluation seed (episode k starts from the reset of seed `episode_seed(seed, k)`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Our physics backend to compare with: articulated or rapier.
    #[arg(long, default_value = "articulated")]
    pub backend: Backend,
    /// Control steps per episode (default: the task's, 1000).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The interpreter with MuJoCo, from `MORPHOGEN_PYTHON`.
pub fn mujoco_python() -> anyhow::Result<PathBuf> {
    std::env::var_os("MORPHOGEN_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "running in MuJoCo needs MORPHOGEN_PYTHON: the path of a Python interpreter \
                 with mujoco==4.0.1 (pip install mujoco==4.0.1 numpy)"
            )
        })
}

/// The `--json` object.
pub fn json(r: &MujocoReplay) -> serde_json::Value {
    let side = |s: &rl::mujoco::Side| {
        serde_json::json!({
            "return_mean": s.return_mean,
            "return_std": s.return_std,
            "distance_mean": s.distance_mean,
            "distance_std": s.distance_std,
            "length_mean": s.length_mean,
        })
    };
    serde_json::json!({
        "ours": side(&r.ours),
        "mujoco": side(&r.mujoco),
        "episodes": r.episodes,
        "return_ratio": r.return_ratio,
        "reward_mismatch": r.reward_mismatch,
    })
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    let python = mujoco_python()?;
    let Loaded {
        ckpt,
        task,
        model,
        hash,
        ..
    } = load(&args.target)?;
    let mut factory = tasks::BuiltinTask::new(task, args.backend);
    if let Some(h) = args.horizon {
        factory = factory.with_horizon(h);
    }
    let robot = RobotSetup::new(Arc::new(factory), Arc::new(model));
    let spec = robot.tasks(1)?.remove(0).spec().clone();
    let policy = ckpt.policy_for(&spec, &hash)?;
    let r = replay_mujoco(&policy, &robot, args.episodes, args.seed, &python)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json(&r))?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{task} · {} policy · {} episodes (seed {})",
        ckpt.meta.policy, r.episodes, args.seed
    );
    println!("{:<10} {:>18} {:>20}", "", "return", "distance (m)");
    for (name, s) in [
        (args.backend.to_string(), &r.ours),
        ("MuJoCo".into(), &r.mujoco),
    ] {
        println!(
            "{name:<10} {:>9.1} ± {:<6.1} {:>10.3} ± {:<7.3}",
            s.return_mean, s.return_std, s.distance_mean, s.distance_std
        );
    }
    println!(
        "MuJoCo / ours: return {:.1} %; our reward on MuJoCo's states differs from the driver's by at most {:.1e}",
        100.0 * r.return_ratio,
        r.reward_mismatch
    );
    Ok(ExitCode::SUCCESS)
}
