//! `morphogen bench` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen bench`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`bench` is not implemented yet")
}
