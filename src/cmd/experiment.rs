//! `morphogen experiment` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen experiment`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`experiment` is not implemented yet")
}
