//! Renders MorphoGen run directories: the evidence of the paper's §5 and Appendices D–E as
//! plots, pictures, Markdown and an interactive page. This crate only reads: it never writes
//! into a run directory, never trains and never runs the evolution engine (that is the `lab`
//! crate, whose final evaluations it also renders).
//!
//! * [`run_report`]: plots ([`plots`]), morphology pictures ([`picture`]) and `report.md` for a
//!   run, written beside it (`RUN-report/` by default);
//! * [`viewer`]: a self-contained HTML page that draws designs in 3-D, plays rollouts and
//!   shows a run's lineage;
//! * [`finals`]: the format of final evaluations (`final.json`) and its Table 1;
//! * underneath: [`scene`] turns models and rollouts into drawable bodies and poses,
//!   [`rollout`] records a policy's rollout for the viewer, [`diversity`] wraps the `ted`
//!   crate's metrics, [`markdown`] writes tables. Runs are read through `evolution::RunDir`.

#![warn(missing_docs)]

pub mod diversity;
pub mod error;
pub mod finals;
pub mod font;
pub mod markdown;
pub mod picture;
pub mod plots;
pub mod rollout;
pub mod run_report;
pub mod scene;
pub mod viewer;

pub use error::{ReportError, Result};
pub use finals::{FinalConfig, FinalReport};
pub use run_report::{ReportOptions, write_report};
pub use viewer::{ViewerInput, write_viewer};
