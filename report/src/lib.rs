//! Results for MorphoGen runs: the evidence of the paper's §5 and Appendices D–E, made from
//! run directories.
//!
//! * [`final_eval`]: retrain a run's top designs and its seed designs from scratch over
//!   several seeds (FC / FTC budgets) → `final.json`, `final.md` (Table 1);
//! * [`experiment`]: run several operators under one evaluation budget and seed, then the
//!   final evaluation of each → `results.md` (Table 1 by operator, improvement over the seed
//!   designs, Table 3 similarity, Table 4 diversity);
//! * [`report`]: plots ([`plots`]), morphology pictures ([`picture`]) and `report.md` for a run;
//! * [`viewer`]: a self-contained HTML page that draws designs in 3-D, plays rollouts and
//!   shows a run's lineage;
//! * underneath: [`rundata`] reads run directories, [`scene`] turns models and rollouts into
//!   drawable bodies and poses, [`diversity`] wraps the `ted` crate's metrics.

#![warn(missing_docs)]

pub mod calibrate;
pub mod diversity;
pub mod error;
pub mod experiment;
pub mod final_eval;
pub mod font;
pub mod jobs;
pub mod markdown;
pub mod picture;
pub mod plots;
pub mod rank;
pub mod report;
pub mod rollout;
pub mod rundata;
pub mod scene;
pub mod viewer;

pub use calibrate::{CalibrateConfig, Calibration, run_calibration};
pub use error::{ReportError, Result};
pub use experiment::{ExperimentConfig, run_experiment};
pub use final_eval::{FinalConfig, FinalReport, run_final};
pub use report::{ReportOptions, write_report};
pub use rundata::RunData;
pub use viewer::{ViewerInput, write_viewer};
