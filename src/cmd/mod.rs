//! One module per subcommand; each exposes `Args` (clap) and `run`. `llm_args` and
//! `executor_args` hold the LLM and executor flags `evolve` and `experiment` share.

pub mod bench;
pub mod calibrate;
pub mod canon;
pub mod check;
pub mod crosscheck;
pub mod diversity;
pub mod eval;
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
