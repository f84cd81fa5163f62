//! `morphogen diversity` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen diversity`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`diversity` is not implemented yet")
}
