//! `morphogen tree FILE`: prints the structure tree of an MJCF file (one body per line with its
//! limb, joints and motors), as used for `{structure_tree}` in the LLM prompts.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `morphogen tree`.
#[derive(clap::Args)]
pub struct Args {
    /// The MJCF file.
    pub file: PathBuf,
    /// Print the kinematic tree as JSON (bodies, depths, joints, motors, limbs) instead.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = mjcf::parse_file(&args.file)?;
    let text = if args.json {
        let mut s = serde_json::to_string_pretty(&mjcf::KinematicTree::new(&model))?;
        s.push('\n');
        s
    } else {
        mjcf::structure_tree(&model)
    };
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}
