//! `morphogen train` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen train`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`train` is not implemented yet")
}
