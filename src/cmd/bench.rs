//! `morphogen bench <target>`: throughput measurements. Targets: `physics`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use physics::Backend;
use physics::bench::{self, BenchOptions, Robot, builtin_robots};

/// Arguments of `morphogen bench`.
#[derive(clap::Args)]
pub struct Args {
    /// What to measure.
    #[command(subcommand)]
    pub target: Target,
}

/// Benchmark targets.
#[derive(clap::Subcommand)]
pub enum Target {
    /// Physics steps/s and env steps/s of a simulator backend, single thread, random controls.
    Physics(PhysicsArgs),
}

/// Arguments of `morphogen bench physics`.
#[derive(clap::Args)]
pub struct PhysicsArgs {
    /// Simulator backend (`articulated` or `rapier`).
    #[arg(long, default_value_t = Backend::ALL[0])]
    pub backend: Backend,
    /// Robot files to measure (default: the built-in hopper, ant, swimmer and 4/9/15/30-body
    /// trees).
    #[arg(long, num_args = 1.., value_name = "FILE")]
    pub xml: Vec<PathBuf>,
    /// CPU seconds per robot.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Physics steps per env step.
    #[arg(long, default_value_t = 4)]
    pub frame_skip: usize,
    /// Seed of the random controls.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print JSON `{"backend", "robots": [...]}`.
    #[arg(long)]
    pub json: bool,
    /// Write the built-in robots' XML files into this directory and exit (for side-by-side
    /// runs of other simulators on the same files).
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    match args.target {
        Target::Physics(a) => physics_bench(a),
    }
}

fn physics_bench(args: PhysicsArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &args.export {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for r in builtin_robots() {
            let path = dir.join(format!("{}.xml", r.name));
            std::fs::write(&path, &r.xml).with_context(|| format!("writing {}", path.display()))?;
            println!("{}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        anyhow::bail!("--seconds must be positive, got {}", args.seconds);
    }
    if args.frame_skip == 0 {
        anyhow::bail!("--frame-skip must be at least 1");
    }
    let robots: Vec<Robot> = if args.xml.is_empty() {
        builtin_robots()
    } else {
        args.xml
            .iter()
            .map(|p| {
                let xml = std::fs::read_to_string(p)
                    .with_context(|| format!("reading {}", p.display()))?;
                let name = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| p.display().to_string());
                Ok(Robot { name, xml })
            })
            .collect::<anyhow::Result<_>>()?
    };
    let options = BenchOptions {
        seconds: args.seconds,
        frame_skip: args.frame_skip,
        seed: args.seed,
        ..BenchOptions::default()
    };
    let report = bench::run(args.backend, &robots, &options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "backend {} (frame skip {}, {} s per robot, single thread)",
            report.backend, options.frame_skip, options.seconds
        );
        println!(
            "{:<12} {:>6} {:>5} {:>12} {:>12} {:>7}",
            "robot", "bodies", "dofs", "phys steps/s", "env steps/s", "resets"
        );
        for r in &report.robots {
            println!(
                "{:<12} {:>6} {:>5} {:>12.0} {:>12.0} {:>7}",
                r.name,
                r.bodies,
                r.dofs,
                r.physics_steps_per_s,
                r.env_steps_per_s,
                r.resets_after_error
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
