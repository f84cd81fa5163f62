//! `morphogen view` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen view`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`view` is not implemented yet")
}
