//! The articulated backend (being implemented).

use std::sync::Arc;

use mjcf::Model;

use crate::sim::{Backend, SimError, SimOptions, Simulator};

/// Builds a simulation of `model` with this backend.
pub fn build(model: Arc<Model>, options: &SimOptions) -> Result<Box<dyn Simulator>, SimError> {
    let _ = (model, options);
    Err(SimError::Unsupported {
        backend: Backend::Articulated,
        what: "this backend is not implemented yet".into(),
    })
}
