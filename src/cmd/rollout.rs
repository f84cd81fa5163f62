//! `morphogen rollout` (not yet implemented).

use std::process::ExitCode;

/// Arguments of `morphogen rollout`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`rollout` is not implemented yet")
}
