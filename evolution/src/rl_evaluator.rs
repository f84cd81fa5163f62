//! The proxy fitness with PPO (§4.2, Appendix F), on the four benchmarks, in two kinds:
//!
//! * **reuse** (the paper's): π0 is a graph policy trained on all seed designs, interleaved
//!   ([`rl::multi::train_interleaved`]); stage 1 drives a candidate zero-shot with its start
//!   policy (π0, or the parent's with `start = parent`) → F1; a child below the threshold
//!   relative to its parent stops there; stage 2 fine-tunes a copy of the start policy on the
//!   candidate for N steps → F2, the fitness, and saves that policy.
//! * **scratch** (the baseline): a fresh MLP trained on the candidate for N steps → F2.
//!
//! Every score is the mean signed forward displacement over deterministic episodes
//! ([`rl::EvalStats::score`]). The final policy's rollout statistics go to the critic.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use rl::{Checkpoint, EvalStats, Flow, Policy, PolicyKind, PpoConfig, RobotSetup};
use tasks::TaskFactory;

use crate::codec;
use crate::config::ProxyKind;
use crate::evaluate::{
    EvalRequest, EvalResult, Evaluator, PretrainError, PretrainRequest, passes_stage1,
};
use crate::stats::{RolloutStats, collect};

/// The file in π0's checkpoint directory that logs its interleaved training.
pub const PRETRAIN_LOG: &str = "pretrain.json";

/// One chunk of π0's training, as logged in [`PRETRAIN_LOG`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PretrainChunk {
    /// Index of the seed design trained on (in the request's order).
    pub seed_design: usize,
    /// Environment steps π0 had been trained for at the chunk's end.
    pub policy_steps: u64,
    /// Learning rate of the chunk's last iteration.
    pub learning_rate: f64,
    /// Mean training return of recent episodes (none before the first finished episode).
    pub episode_return: Option<f64>,
}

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

/// A scored evaluation with no unstable episode, or why not.
fn stable(stats: rl::Result<EvalStats>, stage: &str) -> Result<EvalStats, String> {
    let s = stats.map_err(|e| format!("{stage}: {e}"))?;
    if s.unstable > 0 {
        return Err(format!(
            "{stage}: {} of {} episodes became unstable",
            s.unstable, s.episodes
        ));
    }
    Ok(s)
}

impl RlEvaluator {
    /// Stage 2 of either proxy: a trained policy (fine-tuned from `start`, or fresh), scored,
    /// saved to `req.policy_out`.
    fn stage2(
        &self,
        req: &EvalRequest,
        robot: &RobotSetup,
        start: Option<&Policy>,
    ) -> Result<(Policy, EvalStats), String> {
        let trained = match start {
            Some(p) => rl::fine_tune(
                p,
                robot,
                &self.ppo,
                req.finetune_steps,
                req.seed,
                &mut no_observer(),
            ),
            None => rl::train_new(
                robot,
                PolicyKind::Mlp,
                &self.ppo,
                req.finetune_steps,
                req.seed,
                &mut no_observer(),
            ),
        }
        .map(|(p, _)| p)
        .map_err(|e| format!("stage 2 training: {e}"))?;
        let s2 = stable(
            rl::evaluate_robot(&trained, robot, req.episodes, req.episodes, req.seed),
            "stage 2",
        )?;
        let mut ckpt = Checkpoint::new(trained, codec::hash(&robot.model), req.seed);
        ckpt.meta.eval = Some(s2.clone());
        ckpt.save_atomic(&req.policy_out)
            .map_err(|e| format!("saving the stage-2 policy: {e}"))?;
        Ok((ckpt.policy, s2))
    }

    fn evaluate_scratch(&self, req: &EvalRequest, robot: &RobotSetup) -> EvalResult {
        let t = Instant::now();
        match self.stage2(req, robot, None) {
            Ok((policy, s2)) => EvalResult {
                stage2: Some(s2.score_mean()),
                fitness: Some(s2.score_mean()),
                policy: Some(req.policy_out.clone()),
                stats: rollout_stats(&policy, robot, req.seed).ok(),
                stage2_seconds: t.elapsed().as_secs_f64(),
                ..Default::default()
            },
            Err(e) => EvalResult::failed(e),
        }
    }

    fn evaluate_reuse(&self, req: &EvalRequest, robot: &RobotSetup) -> EvalResult {
        let Some(start) = &req.parent_policy else {
            return EvalResult::failed("no start policy (π0 or the parent's) to start from");
        };
        let policy = match Checkpoint::load(start) {
            Ok(c) => c.policy,
            Err(e) => {
                return EvalResult::failed(format!("start policy {}: {e}", start.display()));
            }
        };
        let t0 = Instant::now();
        let s1 = rl::evaluate_robot(
            &policy,
            robot,
            req.stage1_episodes,
            req.stage1_episodes,
            req.seed,
        );
        let f1 = match stable(s1, "stage 1") {
            Ok(s) => s.score_mean(),
            Err(e) => return EvalResult::failed(e),
        };
        let stage1_seconds = t0.elapsed().as_secs_f64();
        if !passes_stage1(f1, req.parent_fitness, req.stage1_threshold) {
            return EvalResult {
                stage1: Some(f1),
                fitness: Some(f1),
                policy: Some(start.clone()),
                stats: rollout_stats(&policy, robot, req.seed).ok(),
                stage1_seconds,
                ..Default::default()
            };
        }
        let t1 = Instant::now();
        match self.stage2(req, robot, Some(&policy)) {
            Ok((tuned, s2)) => EvalResult {
                stage1: Some(f1),
                stage2: Some(s2.score_mean()),
                fitness: Some(s2.score_mean()),
                policy: Some(req.policy_out.clone()),
                stats: rollout_stats(&tuned, robot, req.seed).ok(),
                error: None,
                stage1_seconds,
                stage2_seconds: t1.elapsed().as_secs_f64(),
            },
            Err(e) => EvalResult {
                stage1: Some(f1),
                ..EvalResult::failed(e)
            },
        }
    }
}

impl Evaluator for RlEvaluator {
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, PretrainError> {
        if req.seeds.is_empty() {
            return Err(PretrainError::NoSeeds);
        }
        let robots = req
            .seeds
            .iter()
            .enumerate()
            .map(|(k, xml)| {
                self.robot(&req.task, xml)
                    .map_err(|reason| PretrainError::Robot { index: k, reason })
            })
            .collect::<Result<Vec<_>, PretrainError>>()?;
        let (policy, chunks) = rl::multi::train_interleaved(
            &robots,
            PolicyKind::Graph,
            &self.ppo,
            req.steps,
            req.seed,
            rl::multi::DEFAULT_CHUNK_ITERATIONS,
        )
        .map_err(|e| PretrainError::Interleaved(e.to_string()))?;
        let hash = codec::hash(&robots[0].model);
        let save_err = |path: &std::path::Path, reason: String| PretrainError::Save {
            path: path.to_path_buf(),
            reason,
        };
        Checkpoint::new(policy, hash, req.seed)
            .save(&req.out)
            .map_err(|e| save_err(&req.out, e.to_string()))?;
        let log: Vec<PretrainChunk> = chunks
            .iter()
            .map(|c| PretrainChunk {
                seed_design: c.robot,
                policy_steps: c.last.policy_steps,
                learning_rate: c.last.learning_rate,
                episode_return: Some(c.last.episode_return).filter(|r| r.is_finite()),
            })
            .collect();
        let path = req.out.join(PRETRAIN_LOG);
        let text =
            serde_json::to_string_pretty(&log).map_err(|e| save_err(&path, e.to_string()))?;
        std::fs::write(&path, text).map_err(|e| save_err(&path, e.to_string()))?;
        Ok(req.out.clone())
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        let robot = match self.robot(&req.task, &req.xml) {
            Ok(r) => r,
            Err(e) => return EvalResult::failed(e),
        };
        match req.proxy {
            ProxyKind::Reuse => self.evaluate_reuse(req, &robot),
            ProxyKind::Scratch => self.evaluate_scratch(req, &robot),
        }
    }
}
