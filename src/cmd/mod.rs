//! One module per subcommand; each exposes `Args` (clap) and `run`. `llm_args`,
//! `executor_args` and `evolution_args` hold the flags (and the engine wiring) `evolve` and
//! `experiment` share.

pub mod bench;
pub mod calibrate;
pub mod canon;
pub mod check;
pub mod crosscheck;
pub mod diversity;
pub mod eval;
pub mod evolution_args;
pub mod evolve;
pub mod executor_args;
pub mod experiment;
pub mod final_eval;
pub mod llm_args;
pub mod replay_mujoco;
pub mod report;
pub mod rollout;
pub mod ted;
pub mod train;
pub mod tree;
pub mod view;

use indicatif::{ProgressBar, ProgressStyle};

/// The one progress-bar look of every subcommand: `template` (indicatif syntax) over `len`
/// items, hidden with `quiet`.
pub fn progress_bar(quiet: bool, len: u64, template: &str) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len)
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// The template of a bar over candidate evaluations (`evolve`, `experiment`).
pub const EVALUATIONS_BAR: &str =
    "{spinner} [{elapsed_precise}] {msg} [{bar:30}] {pos}/{len} evaluations";
