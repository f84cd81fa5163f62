//! MorphoGen-rs: the library crates under one roof, for users who embed the whole pipeline.
//!
//! XML → [`mjcf`] model → [`physics`] simulator → [`tasks`] task → [`rl`] trainer → [`evolution`].

pub use evolution;
pub use lab;
pub use llm;
pub use mjcf;
pub use physics;
pub use report;
pub use rl;
pub use tasks;

pub mod assets;
pub use ted;
