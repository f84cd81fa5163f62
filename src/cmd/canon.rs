//! `morphogen canon FILE`: prints the canonical XML of an MJCF file (deterministic, local
//! coordinates, no default classes; see `docs/mjcf.md`).

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `morphogen canon`.
#[derive(clap::Args)]
pub struct Args {
    /// The MJCF file.
    pub file: PathBuf,
    /// Write to this file instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = mjcf::parse_file(&args.file)?;
    let text = mjcf::write(&model);
    match &args.output {
        Some(path) => std::fs::write(path, text)?,
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes())?;
            out.flush()?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
