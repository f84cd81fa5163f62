//! `morphogen report` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen report`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`report` is not implemented yet")
}
