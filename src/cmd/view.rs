//! `morphogen view DIR|XML|traj.json`: writes a self-contained HTML page that draws designs in
//! 3-D, plays rollouts and shows a run's lineage (no network needed to open it). All the work
//! is in [`report::viewer`].

use std::path::PathBuf;
use std::process::ExitCode;

use report::viewer::{ViewerInput, ViewerOptions, write_viewer};

/// Arguments of `morphogen view`.
#[derive(clap::Args)]
pub struct Args {
    /// A run directory, an MJCF file, or a trajectory JSON (from `morphogen rollout`).
    pub input: PathBuf,
    /// Output HTML file (default: RUN-view.html beside a run directory, else INPUT with .html).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// For a run: its final evaluation, whose policy is rolled out (default: RUN-final when it
    /// exists).
    #[arg(long = "final", value_name = "DIR")]
    pub finals: Option<PathBuf>,
    /// For an MJCF file: roll it out on this task with --policy.
    #[arg(long, requires = "policy")]
    pub task: Option<tasks::TaskKind>,
    /// For an MJCF file: the checkpoint directory to roll it out with (needs --task).
    #[arg(long, requires = "task")]
    pub policy: Option<PathBuf>,
    /// Control steps of the recorded rollout (run directory or --policy; 0 = none).
    #[arg(long, default_value_t = ViewerOptions::default().rollout_steps)]
    pub rollout_steps: usize,
    /// Designs of a run to include, best first.
    #[arg(long, default_value_t = ViewerOptions::default().max_designs)]
    pub max_designs: usize,
    /// Don't start playing when the page opens.
    #[arg(long)]
    pub no_autoplay: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let input = ViewerInput::detect(&args.input)?;
    let out = match &input {
        ViewerInput::Run(dir) => {
            report::run_report::output_outside_run(dir, args.out.as_deref(), "view.html")?
        }
        ViewerInput::Xml(p) | ViewerInput::Trajectory(p) => {
            args.out.clone().unwrap_or_else(|| p.with_extension("html"))
        }
    };
    let opts = ViewerOptions {
        task: args.task,
        policy: args.policy.clone(),
        rollout_steps: args.rollout_steps,
        max_designs: args.max_designs,
        autoplay: !args.no_autoplay,
        finals: args.finals.clone(),
        ..ViewerOptions::default()
    };
    let page = write_viewer(&input, &opts, &out)?;
    for n in &page.notes {
        eprintln!("note: {n}");
    }
    println!(
        "wrote {} ({} scene{}{}{})",
        out.display(),
        page.scenes,
        if page.scenes == 1 { "" } else { "s" },
        if page.rollout { ", a rollout" } else { "" },
        if page.lineage_nodes > 0 {
            format!(", lineage of {} designs", page.lineage_nodes)
        } else {
            String::new()
        }
    );
    Ok(ExitCode::SUCCESS)
}
