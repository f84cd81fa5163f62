//! MJCF (MuJoCo XML) for MorphoGen: parse a robot file into a typed, defaults-resolved
//! [`Model`], view it as a kinematic tree, and write it back canonically.
//!
//! This crate parses and writes; it never simulates (see the `physics` crate).

#![warn(missing_docs)]

pub mod model;

pub use model::*;
