//! The paper's two-stage proxy fitness with PPO (§4.2, Appendix F), on any task:
//! π0 is a graph policy trained on the seed designs (one after another); stage 1 drives a
//! child zero-shot with its parent's policy (re-bound to the child's tree) → F1; a child below
//! the threshold relative to its parent stops there; stage 2 fine-tunes a copy of the parent's
//! policy on the child for N steps → F2, the fitness, and saves that policy for the child's
//! children. Fitness is the mean distance travelled (the paper's score). The final policy's
//! rollout statistics go to the critic.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use rl::{Checkpoint, Flow, Policy, PolicyKind, PpoConfig, RobotSetup};
use tasks::TaskFactory;

use crate::codec;
use crate::evaluate::{
    EvalRequest, EvalResult, Evaluator, PretrainError, PretrainRequest, passes_stage1,
};
use crate::stats::{RolloutStats, collect};

/// PPO-based evaluator on the tasks one [`TaskFactory`] builds (a built-in benchmark or a
/// program's own task).
#[derive(Clone)]
pub struct RlEvaluator {
    /// PPO settings for pretraining and fine-tuning.
    pub ppo: PpoConfig,
    /// Builds the task every design is trained and scored on.
    pub tasks: Arc<dyn TaskFactory>,
}

impl std::fmt::Debug for RlEvaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RlEvaluator")
            .field("ppo", &self.ppo)
            .field("task", &self.tasks.id())
            .finish()
    }
}

impl RlEvaluator {
    /// An evaluator with these PPO settings on the tasks `tasks` builds.
    pub fn new(ppo: PpoConfig, tasks: Arc<dyn TaskFactory>) -> Self {
        RlEvaluator { ppo, tasks }
    }

    /// The robot of a request's design, on this evaluator's task; a request for another task
    /// is an error.
    fn robot(&self, task: &tasks::TaskId, xml: &str) -> Result<RobotSetup, String> {
        let own = self.tasks.id();
        if *task != own {
            return Err(format!(
                "the request is for the {task} task but this evaluator runs {own}"
            ));
        }
        let model = codec::parse(xml).map_err(|e| format!("does not parse: {e}"))?;
        Ok(RobotSetup::new(Arc::clone(&self.tasks), Arc::new(model)))
    }
}

fn no_observer() -> impl FnMut(&rl::IterationStats, &Policy) -> rl::Result<Flow> {
    |_, _| Ok(Flow::Continue)
}

/// The statistics of one deterministic episode of `policy` on `robot`.
pub fn rollout_stats(
    policy: &Policy,
    robot: &RobotSetup,
    seed: u64,
) -> Result<RolloutStats, String> {
    let mut tasks = robot.tasks(1).map_err(|e| e.to_string())?;
    let task = tasks.first_mut().ok_or("no task")?;
    let bound = policy.rebind(task.spec()).map_err(|e| e.to_string())?;
    let inference = bound.inference();
    let nu = task.spec().action_dim;
    let horizon = task.spec().horizon;
    let mut act =
        |obs: &tasks::Observation| inference.act_mean(&[obs]).unwrap_or_else(|_| vec![0.0; nu]);
    collect(task.as_mut(), &mut act, seed, horizon).map_err(|e| e.to_string())
}

impl Evaluator for RlEvaluator {
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, PretrainError> {
        if req.seeds.is_empty() {
            return Err(PretrainError::NoSeeds);
        }
        let per = (req.steps / req.seeds.len() as u64).max(1);
        let mut policy: Option<Policy> = None;
        let mut hash = String::new();
        for (k, xml) in req.seeds.iter().enumerate() {
            let robot = self
                .robot(&req.task, xml)
                .map_err(|reason| PretrainError::Robot { index: k, reason })?;
            hash = codec::hash(&robot.model);
            let seed = req.seed.wrapping_add(k as u64);
            let (p, _) = match &policy {
                None => rl::train_new(
                    &robot,
                    PolicyKind::Graph,
                    &self.ppo,
                    per,
                    seed,
                    &mut no_observer(),
                ),
                Some(p) => rl::fine_tune(p, &robot, &self.ppo, per, seed, &mut no_observer()),
            }
            .map_err(|e| PretrainError::Training {
                index: k,
                reason: e.to_string(),
            })?;
            policy = Some(p);
        }
        let policy = policy.ok_or(PretrainError::NoSeeds)?;
        Checkpoint::new(policy, hash, req.seed)
            .save(&req.out)
            .map_err(|e| PretrainError::Save {
                path: req.out.clone(),
                reason: e.to_string(),
            })?;
        Ok(req.out.clone())
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        let robot = match self.robot(&req.task, &req.xml) {
            Ok(r) => r,
            Err(e) => return EvalResult::failed(e),
        };
        let Some(parent) = &req.parent_policy else {
            return EvalResult::failed("no parent policy to start from");
        };
        let policy = match Checkpoint::load(parent) {
            Ok(c) => c.policy,
            Err(e) => {
                return EvalResult::failed(format!("parent policy {}: {e}", parent.display()));
            }
        };
        let t0 = Instant::now();
        let s1 = match rl::evaluate_robot(&policy, &robot, req.episodes, req.episodes, req.seed) {
            Ok(s) => s,
            Err(e) => return EvalResult::failed(format!("stage 1: {e}")),
        };
        if s1.unstable > 0 {
            return EvalResult {
                stage1: Some(s1.distance_mean),
                stage1_seconds: t0.elapsed().as_secs_f64(),
                ..EvalResult::failed(format!(
                    "stage 1: {} of {} episodes became unstable",
                    s1.unstable, s1.episodes
                ))
            };
        }
        let f1 = s1.distance_mean;
        let stage1_seconds = t0.elapsed().as_secs_f64();
        if !passes_stage1(f1, req.parent_fitness, req.stage1_threshold) {
            return EvalResult {
                stage1: Some(f1),
                fitness: Some(f1),
                policy: Some(parent.clone()),
                stats: rollout_stats(&policy, &robot, req.seed).ok(),
                stage1_seconds,
                ..Default::default()
            };
        }
        let t1 = Instant::now();
        let tuned = match rl::fine_tune(
            &policy,
            &robot,
            &self.ppo,
            req.finetune_steps,
            req.seed,
            &mut no_observer(),
        ) {
            Ok((p, _)) => p,
            Err(e) => return EvalResult::failed(format!("stage 2 fine-tuning: {e}")),
        };
        let s2 = match rl::evaluate_robot(&tuned, &robot, req.episodes, req.episodes, req.seed) {
            Ok(s) => s,
            Err(e) => return EvalResult::failed(format!("stage 2: {e}")),
        };
        if s2.unstable > 0 {
            return EvalResult::failed(format!(
                "stage 2: {} of {} episodes became unstable",
                s2.unstable, s2.episodes
            ));
        }
        let mut ckpt = Checkpoint::new(tuned, codec::hash(&robot.model), req.seed);
        ckpt.meta.eval = Some(s2.clone());
        if let Err(e) = ckpt.save_atomic(&req.policy_out) {
            return EvalResult::failed(format!("saving the fine-tuned policy: {e}"));
        }
        EvalResult {
            stage1: Some(f1),
            stage2: Some(s2.distance_mean),
            fitness: Some(s2.distance_mean),
            policy: Some(req.policy_out.clone()),
            stats: rollout_stats(&ckpt.policy, &robot, req.seed).ok(),
            error: None,
            stage1_seconds,
            stage2_seconds: t1.elapsed().as_secs_f64(),
        }
    }
}
