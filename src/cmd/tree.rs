//! `morphogen tree` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen tree`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`tree` is not implemented yet")
}
