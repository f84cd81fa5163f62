//! Recording a rollout of a trained policy on a design (for the viewer): the design, the task,
//! a checkpoint directory → a [`Trajectory`] with deterministic (mean) actions.

use std::path::Path;
use std::sync::Arc;

use physics::Backend;
use tasks::{Controller, Observation, TaskKind, TaskOptions, Trajectory};

use crate::error::{ReportError, Result};

/// Rolls out the policy in checkpoint directory `policy` on `model` for `steps` control
/// steps (episodes reset and continue until then). `label` names the robot in the trajectory
/// and in errors.
pub fn record_policy_rollout(
    task: TaskKind,
    model: Arc<mjcf::Model>,
    backend: Backend,
    policy: &Path,
    steps: usize,
    seed: u64,
    label: &str,
) -> Result<Trajectory> {
    let design_err = |message: String| ReportError::Design {
        design: label.to_string(),
        message,
    };
    let hash = mjcf::canonical_hash(&model);
    let mut env = tasks::make(task, model, backend, &TaskOptions::default())
        .map_err(|e| design_err(e.to_string()))?;
    let ckpt = rl::Checkpoint::load(policy)
        .map_err(|e| design_err(format!("policy {}: {e}", policy.display())))?;
    if ckpt.meta.task != task {
        return Err(design_err(format!(
            "policy {} was trained on the {} task, not {task}",
            policy.display(),
            ckpt.meta.task
        )));
    }
    let inference = ckpt
        .policy_for(env.spec(), &hash)
        .map_err(|e| design_err(format!("policy {}: {e}", policy.display())))?
        .inference();
    let mut act = |obs: &Observation| inference.act_mean(&[obs]).map_err(|e| e.to_string());
    let mut controller = Controller::Policy(&mut act);
    tasks::trajectory::record(&mut *env, &mut controller, steps, seed, label)
        .map_err(|e| design_err(format!("rollout: {e}")))
}
