//! Deterministic evaluation: run a policy's mean actions for K episodes and report mean ± std
//! of return, distance and length. Episodes run in lock-step over a set of tasks (one batched
//! forward per step, tasks stepped in parallel); episode `j` always uses the reset seed
//! [`episode_seed`]`(seed, j)` and runs alone in its task, so results do not depend on the
//! number of tasks or threads.

use physics::SimError;
use rayon::prelude::*;
use tasks::Task;

use crate::error::{Result, RlError};
use crate::policy::{Inference, Policy};

/// One evaluated episode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeResult {
    /// Sum of rewards.
    pub episode_return: f64,
    /// Final distance of the root from its start in the ground plane (m).
    pub distance: f64,
    /// Final signed displacement of the root along the task's forward direction (m): the
    /// score (see [`tasks::StepInfo::forward_displacement`]).
    pub forward_displacement: f64,
    /// Control steps.
    pub length: usize,
    /// Ended because the simulation became unstable.
    pub unstable: bool,
}

/// Summary of an evaluation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalStats {
    /// Episodes run.
    pub episodes: usize,
    /// Mean return.
    pub return_mean: f64,
    /// Standard deviation of the return (population).
    pub return_std: f64,
    /// Mean final ground distance from the start in any direction (m); the score is
    /// [`EvalStats::score`] (signed forward displacement), not this.
    pub distance_mean: f64,
    /// Standard deviation of the distance (m).
    pub distance_std: f64,
    /// Mean episode length (control steps).
    pub length_mean: f64,
    /// Episodes ended by an unstable simulation.
    pub unstable: usize,
    /// Every episode, in episode order.
    pub per_episode: Vec<EpisodeResult>,
}

/// Mean and population standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

impl EvalStats {
    /// The score: mean and standard deviation over episodes of the signed forward
    /// displacement (m) — what the proxy fitness, the final evaluation and the reports rank
    /// by. Falling, diving or walking backwards does not score.
    pub fn score(&self) -> (f64, f64) {
        let v: Vec<f64> = self
            .per_episode
            .iter()
            .map(|e| e.forward_displacement)
            .collect();
        mean_std(&v)
    }

    /// Mean of [`EvalStats::score`].
    pub fn score_mean(&self) -> f64 {
        self.score().0
    }

    /// Summarises episodes.
    pub fn from_episodes(per_episode: Vec<EpisodeResult>) -> Self {
        let col = |f: fn(&EpisodeResult) -> f64| per_episode.iter().map(f).collect::<Vec<_>>();
        let (return_mean, return_std) = mean_std(&col(|e| e.episode_return));
        let (distance_mean, distance_std) = mean_std(&col(|e| e.distance));
        let (length_mean, _) = mean_std(&col(|e| e.length as f64));
        EvalStats {
            episodes: per_episode.len(),
            return_mean,
            return_std,
            distance_mean,
            distance_std,
            length_mean,
            unstable: per_episode.iter().filter(|e| e.unstable).count(),
            per_episode,
        }
    }
}

/// The reset seed of evaluation episode `episode` (a SplitMix64 mix of both).
pub fn episode_seed(seed: u64, episode: usize) -> u64 {
    let mut z = seed ^ (episode as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

struct Running {
    episode: usize,
    ret: f64,
    distance: f64,
    forward: f64,
    length: usize,
}

impl Running {
    /// Resets `task` for evaluation episode `episode` and starts counting.
    fn start(task: &mut dyn Task, seed: u64, episode: usize) -> Result<Running> {
        task.reset(episode_seed(seed, episode))?;
        Ok(Running {
            episode,
            ret: 0.0,
            distance: 0.0,
            forward: 0.0,
            length: 0,
        })
    }
}

/// Runs `episodes` episodes of `policy`'s mean actions on `tasks` (all of the robot the
/// policy is bound to; use [`Policy::rebind`] first for another robot).
pub fn evaluate(
    policy: &Policy,
    tasks: &mut [Box<dyn Task>],
    episodes: usize,
    seed: u64,
) -> Result<EvalStats> {
    if tasks.is_empty() {
        return Err(RlError::BadConfig(
            "evaluation needs at least one task".into(),
        ));
    }
    for task in tasks.iter() {
        if task.spec() != policy.spec() {
            policy.check_fits(task.spec())?;
            return Err(RlError::Incompatible(
                "the policy is bound to a different robot than the evaluation tasks; call \
                 Policy::rebind first"
                    .into(),
            ));
        }
    }
    let inference = policy.inference();
    evaluate_with(&inference, tasks, episodes, seed)
}

/// [`evaluate`] with a ready inference snapshot.
pub fn evaluate_with(
    inference: &Inference,
    tasks: &mut [Box<dyn Task>],
    episodes: usize,
    seed: u64,
) -> Result<EvalStats> {
    let nu = inference.spec().action_dim;
    let mut results: Vec<Option<EpisodeResult>> = vec![None; episodes];
    let mut slots: Vec<Option<Running>> = Vec::with_capacity(tasks.len());
    let mut next = 0usize;
    for task in tasks.iter_mut() {
        if next < episodes {
            slots.push(Some(Running::start(task.as_mut(), seed, next)?));
            next += 1;
        } else {
            slots.push(None);
        }
    }
    let mut samples = Vec::new();
    while slots.iter().any(Option::is_some) {
        let active: Vec<usize> = (0..slots.len()).filter(|&i| slots[i].is_some()).collect();
        samples.clear();
        for &i in &active {
            inference.push_features(tasks[i].observation(), &mut samples)?;
        }
        let out = inference.forward(&samples, active.len())?;
        if out.mean.iter().any(|v| !v.is_finite()) {
            return Err(RlError::NonFinite(
                "policy actions during evaluation".into(),
            ));
        }
        let mut work: Vec<(usize, &mut Box<dyn Task>, &[f32])> = Vec::with_capacity(active.len());
        let mut it = active.iter().enumerate().peekable();
        for (i, task) in tasks.iter_mut().enumerate() {
            if let Some(&(k, &a)) = it.peek()
                && a == i
            {
                work.push((i, task, &out.mean[k * nu..(k + 1) * nu]));
                it.next();
            }
        }
        let stepped: Vec<(usize, std::result::Result<tasks::Transition, SimError>)> = work
            .into_par_iter()
            .map(|(i, task, a)| (i, task.step(a)))
            .collect();
        for (i, res) in stepped {
            let Some(run) = slots[i].as_mut() else {
                continue;
            };
            let (done, unstable) = match res {
                Ok(t) => {
                    run.ret += t.reward;
                    run.distance = t.info.distance;
                    run.forward = t.info.forward_displacement;
                    run.length = t.info.steps;
                    (t.terminated || t.truncated, false)
                }
                Err(SimError::BadInput(msg)) => return Err(SimError::BadInput(msg).into()),
                Err(_) => (true, true),
            };
            if done {
                results[run.episode] = Some(EpisodeResult {
                    episode_return: run.ret,
                    distance: run.distance,
                    forward_displacement: run.forward,
                    length: run.length,
                    unstable,
                });
                if next < episodes {
                    *run = Running::start(tasks[i].as_mut(), seed, next)?;
                    next += 1;
                } else {
                    slots[i] = None;
                }
            }
        }
    }
    Ok(EvalStats::from_episodes(
        results.into_iter().flatten().collect(),
    ))
}
