//! `morphogen final` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen final`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`final` is not implemented yet")
}
