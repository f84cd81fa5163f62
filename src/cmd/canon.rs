//! `morphogen canon` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen canon`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`canon` is not implemented yet")
}
