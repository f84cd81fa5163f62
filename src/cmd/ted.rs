//! `morphogen ted` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen ted`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`ted` is not implemented yet")
}
