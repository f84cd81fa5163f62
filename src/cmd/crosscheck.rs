//! `morphogen crosscheck`: replay MuJoCo reference rollouts on one of our backends and compare.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use physics::crosscheck::{self, Reference, Report};
use physics::{Backend, SimOptions};

/// Arguments of `morphogen crosscheck`.
#[derive(clap::Args)]
pub struct Args {
    /// Reference rollout files (JSON in the format of `tests/data/reference/README.md`).
    #[arg(required = true, value_name = "REF.json")]
    pub references: Vec<PathBuf>,
    /// Simulator backend (`articulated` or `rapier`).
    #[arg(long, default_value_t = Backend::ALL[0])]
    pub backend: Backend,
    /// Print the reports as JSON (one object, or an array for several files).
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand: exit code 0 when every check passes, 1 when a tolerance is exceeded.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut reports: Vec<Report> = Vec::new();
    for path in &args.references {
        let reference = Reference::load(path)?;
        let report = crosscheck::run(&reference, args.backend, &SimOptions::default())
            .with_context(|| format!("cross-check of {}", path.display()))?;
        if !args.json {
            println!("{}", report.to_text());
        }
        reports.push(report);
    }
    if args.json {
        let text = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])?
        } else {
            serde_json::to_string_pretty(&reports)?
        };
        println!("{text}");
    }
    let failed: Vec<&str> = reports
        .iter()
        .filter(|r| !r.pass)
        .map(|r| r.scenario.as_str())
        .collect();
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("tolerance exceeded in: {}", failed.join(", "));
        Ok(ExitCode::from(1))
    }
}
