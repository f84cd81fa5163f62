//! `morphogen report RUN`: plots (fitness, diversity, training curves), morphology pictures of
//! the top designs, the viewer page and `report.md` for a run, in the report's own directory
//! (`RUN-report/` by default). All the work is in [`report::write_report`].

use std::path::PathBuf;
use std::process::ExitCode;

use report::ReportOptions;

/// Arguments of `morphogen report`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directory (made by `morphogen evolve`).
    pub dir: PathBuf,
    /// Output directory (default: RUN-report, beside the run directory; never inside it).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// The run's final evaluation (`morphogen final --out`; default: RUN-final when it exists).
    #[arg(long = "final", value_name = "DIR")]
    pub finals: Option<PathBuf>,
    /// Top designs to draw.
    #[arg(long, default_value_t = 3)]
    pub top: usize,
    /// Don't write the viewer page.
    #[arg(long)]
    pub no_viewer: bool,
    /// Control steps of the viewer's rollout of the best design (0: none).
    #[arg(long, default_value_t = 400)]
    pub rollout_steps: usize,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut opts = ReportOptions {
        out: args.out,
        finals: args.finals,
        top: args.top,
        viewer: !args.no_viewer,
        ..ReportOptions::default()
    };
    opts.viewer_options.rollout_steps = args.rollout_steps;
    let summary = report::write_report(&args.dir, &opts)?;
    for f in &summary.files {
        println!("{}", f.display());
    }
    println!("report: {}", summary.markdown.display());
    Ok(ExitCode::SUCCESS)
}
