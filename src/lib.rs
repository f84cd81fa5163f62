//! MorphoGen-rs
