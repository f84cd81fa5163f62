//! Validation of MJCF candidates before they cost simulation time: the text parses; the model
//! passes validation with the design rules (names unique, finite numbers, every non-root
//! hinge/slide driven by a motor); it lies within the design bounds; the task accepts the robot; and a
//! short stability rollout (zero controls, then seeded random ones) stays finite. The
//! canonical XML, its hash and the structure tree come back for the accepted ones.

use std::sync::Arc;

use rand::RngExt;
use tasks::TaskFactory;

use crate::bounds::DesignBounds;
use crate::codec;
use crate::edits::check_bounds;
use crate::rng::{Purpose, stream};
use crate::validate::{Validated, ValidationError, Validator};

/// The MJCF validator.
pub struct MjcfValidator {
    /// Builds the task for the stability rollout.
    pub tasks: Arc<dyn TaskFactory>,
    /// Design bounds.
    pub bounds: DesignBounds,
    /// Control steps of the stability rollout: half with zero controls, half with random ones
    /// (0 skips the rollout).
    pub stability_steps: usize,
}

impl Validator for MjcfValidator {
    fn validate(&self, xml: &str) -> Result<Validated, ValidationError> {
        let parsed = codec::parse(xml).map_err(ValidationError::Parse)?;
        mjcf::validate(&parsed, &mjcf::ValidateOptions::design())
            .map_err(|e| ValidationError::Invalid(e.to_string()))?;
        check_bounds(&parsed, &self.bounds).map_err(ValidationError::OutOfBounds)?;
        let canonical = codec::write(&parsed);
        let model = codec::parse(&canonical).map_err(ValidationError::Canonical)?;
        let hash = codec::hash(&model);
        if self.stability_steps > 0 {
            stability_rollout(
                self.tasks.as_ref(),
                Arc::new(model.clone()),
                self.stability_steps,
                &hash,
            )?;
        }
        Ok(Validated {
            xml: canonical,
            hash,
            tree: codec::structure_tree(&model),
        })
    }
}

/// Runs `steps` control steps (zero, then uniform random actions seeded by the design's hash)
/// and reports an unstable simulation, or a task that refuses the robot, as an error. An
/// episode that ends by termination (the robot fell) is restarted: falling is bad, not invalid.
pub fn stability_rollout(
    tasks: &dyn TaskFactory,
    model: Arc<mjcf::Model>,
    steps: usize,
    hash: &str,
) -> Result<(), ValidationError> {
    let mut task = tasks
        .make(Arc::clone(&model))
        .map_err(|e| ValidationError::TaskRefuses(e.to_string()))?;
    let seed = u64::from_str_radix(hash.get(..16).unwrap_or("0"), 16).unwrap_or(0);
    let mut rng = stream(seed, Purpose::Evaluation, &[0]);
    task.reset(seed)
        .map_err(|e| ValidationError::UnstableAtReset(e.to_string()))?;
    let nu = task.spec().action_dim;
    for k in 0..steps {
        let action: Vec<f32> = if k < steps / 2 {
            vec![0.0; nu]
        } else {
            (0..nu).map(|_| rng.random_range(-1.0f32..1.0)).collect()
        };
        let tr = task
            .step(&action)
            .map_err(|e| ValidationError::UnstableAtStep {
                step: k,
                reason: e.to_string(),
            })?;
        if tr.terminated || tr.truncated {
            task.reset(seed.wrapping_add(k as u64))
                .map_err(|e| ValidationError::UnstableAtReset(e.to_string()))?;
        }
    }
    Ok(())
}
