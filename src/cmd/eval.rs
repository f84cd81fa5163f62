//! `morphogen eval` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen eval`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`eval` is not implemented yet")
}
