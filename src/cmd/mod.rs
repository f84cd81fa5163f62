//! One module per subcommand; each exposes `Args` (clap) and `run`.

pub mod check;
pub mod canon;
pub mod tree;
pub mod crosscheck;
pub mod bench;
pub mod rollout;
pub mod train;
pub mod eval;
pub mod ted;
pub mod diversity;
pub mod evolve;
pub mod final_eval;
pub mod experiment;
pub mod report;
pub mod view;
