//! The paper's two-stage proxy fitness with PPO (§4.2, Appendix F), on the four benchmarks:
//! π0 is a graph policy trained on the seed designs (one after another); stage 1 drives a
//! child zero-shot with its parent's policy (re-bound to the child's tree) → F1; a child below
//! the threshold relative to its parent stops there; stage 2 fine-tunes a copy of the parent's
//! policy on the child for N steps → F2, the fitness, and saves that policy for the child's
//! children. Fitness is the mean distance travelled (the paper's score). The final policy's
//! rollout statistics go to the critic.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use physics::Backend;
use rl::{Checkpoint, Flow, Policy, PolicyKind, PpoConfig, RobotSetup};
use tasks::{TaskKind, TaskOptions};

use crate::codec;
use crate::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest, passes_stage1};
use crate::stats::{RolloutStats, collect};

/// PPO-based evaluator for the built-in tasks.
#[derive(Debug, Clone)]
pub struct RlEvaluator {
    /// PPO settings for pretraining and fine-tuning.
    pub ppo: PpoConfig,
    /// Task options (the horizon is taken from each request).
    pub options: TaskOptions,
}

impl RlEvaluator {
    /// An evaluator with these PPO settings and default task options.
    pub fn new(ppo: PpoConfig) -> Self {
        RlEvaluator {
            ppo,
            options: TaskOptions::default(),
        }
    }

    fn robot(
        &self,
        task: &str,
        backend: Backend,
        xml: &str,
        horizon: usize,
    ) -> Result<RobotSetup, String> {
        let kind: TaskKind = task.parse()?;
        let model = codec::parse(xml).map_err(|e| format!("does not parse: {e}"))?;
        let mut options = self.options.clone();
        options.horizon = horizon;
        Ok(RobotSetup {
            task: kind,
            model: Arc::new(model),
            backend,
            options,
        })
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
    let mut act =
        |obs: &tasks::Observation| inference.act_mean(&[obs]).unwrap_or_else(|_| vec![0.0; nu]);
    collect(task.as_mut(), &mut act, seed, robot.options.horizon).map_err(|e| e.to_string())
}

/// Saves a checkpoint directory so that it appears complete or not at all: written beside
/// its destination, then renamed into place (a worker killed half way leaves no half policy).
fn save_atomic(ckpt: &Checkpoint, out: &std::path::Path) -> Result<(), String> {
    let tmp = out.with_extension(format!("tmp{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    ckpt.save(&tmp).map_err(|e| e.to_string())?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))
}

impl Evaluator for RlEvaluator {
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, String> {
        if req.seeds.is_empty() {
            return Err("no seed designs to train on".into());
        }
        let per = (req.steps / req.seeds.len() as u64).max(1);
        let mut policy: Option<Policy> = None;
        let mut hash = String::new();
        for (k, xml) in req.seeds.iter().enumerate() {
            let robot = self.robot(&req.task, req.backend, xml, self.options.horizon)?;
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
            .map_err(|e| format!("training on seed design {k}: {e}"))?;
            policy = Some(p);
        }
        let policy = policy.ok_or("no policy")?;
        Checkpoint::new(policy, hash, req.seed)
            .save(&req.out)
            .map_err(|e| e.to_string())?;
        Ok(req.out.clone())
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        let robot = match self.robot(&req.task, req.backend, &req.xml, req.horizon) {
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
        if let Err(e) = save_atomic(&ckpt, &req.policy_out) {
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
