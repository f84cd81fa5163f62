//! `morphogen evolve` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen evolve`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`evolve` is not implemented yet")
}
