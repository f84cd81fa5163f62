//! Orchestration over the evolution engine: the experiments that produce the paper's evidence
//! (§5 and Appendices D–E). Everything here writes into its own output directory, never into a
//! run directory it reads; the `report` crate renders the results.
//!
//! * [`final_eval`]: retrain a run's top designs and its seed designs from scratch over
//!   several seeds (FC / FTC budgets) → `final.json`, `final.md` (Table 1) in `RUN-final/`;
//! * [`experiment`]: run several operators under one evaluation budget and seed, then the
//!   final evaluation of each → `results.md` (Table 1 by operator, improvement over the seed
//!   designs, Table 3 similarity, Table 4 diversity);
//! * [`calibrate`]: how well a proxy fitness ranks designs the way full training from scratch
//!   does (Spearman ρ, Kendall τ, noise ceiling) → `calibration.json`, `results.md`.

#![warn(missing_docs)]

pub mod calibrate;
pub mod error;
pub mod experiment;
pub mod final_eval;
pub mod jobs;
pub mod rank;

pub use calibrate::{CalibrateConfig, Calibration, run_calibration};
pub use error::{LabError, Result};
pub use experiment::{ExperimentConfig, run_experiment};
pub use final_eval::{
    FinalProgress, Runner, TrainWorkers, Training, evaluate_designs, evaluate_designs_on,
    run_final, run_final_on,
};
pub use report::finals::{FinalConfig, FinalReport};
