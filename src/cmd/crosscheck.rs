//! `morphogen crosscheck` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen crosscheck`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`crosscheck` is not implemented yet")
}
