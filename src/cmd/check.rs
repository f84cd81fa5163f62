//! `morphogen check` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen check`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`check` is not implemented yet")
}
