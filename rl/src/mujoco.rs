//! A trained policy in real MuJoCo beside the same policy in our simulator.
//!
//! [`replay_mujoco`] evaluates the policy's mean actions for K episodes on our backend, then
//! for the same K episodes (the same reset seeds, so the same initial states) on a task whose
//! simulator is MuJoCo itself ([`tasks::TaskFactory::make_in_mujoco`]): our task code builds every
//! observation and decides termination from MuJoCo's state, and MuJoCo's driver sums the
//! reward and the distance from MuJoCo's own kinematics.

use std::path::Path;
use std::sync::Arc;

use physics::mujoco::MujocoEpisode;

use crate::error::{Result, RlError};
use crate::evaluate::{EpisodeResult, EvalStats, evaluate, mean_std};
use crate::policy::Policy;
use crate::robot::RobotSetup;

/// Mean return and distance of one simulator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Side {
    /// Mean episode return.
    pub return_mean: f64,
    /// Standard deviation of the return (population).
    pub return_std: f64,
    /// Mean final distance of the root from its start (m).
    pub distance_mean: f64,
    /// Standard deviation of the distance (m).
    pub distance_std: f64,
    /// Mean episode length (control steps).
    pub length_mean: f64,
}

impl Side {
    fn of(returns: &[f64], distances: &[f64], lengths: &[f64]) -> Side {
        let (return_mean, return_std) = mean_std(returns);
        let (distance_mean, distance_std) = mean_std(distances);
        Side {
            return_mean,
            return_std,
            distance_mean,
            distance_std,
            length_mean: mean_std(lengths).0,
        }
    }
}

/// The comparison [`replay_mujoco`] returns.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MujocoReplay {
    /// Episodes on each side.
    pub episodes: usize,
    /// Our simulator.
    pub ours: Side,
    /// MuJoCo (reward and distance summed by MuJoCo's driver).
    pub mujoco: Side,
    /// `mujoco.return_mean / ours.return_mean`.
    pub return_ratio: f64,
    /// Largest |return from our task code on MuJoCo's states − the driver's return| over the
    /// episodes: both compute the same reward from the same states, so this is rounding.
    pub reward_mismatch: f64,
    /// Our episodes, in order.
    pub ours_episodes: Vec<EpisodeResult>,
    /// MuJoCo's episodes, in order.
    pub mujoco_episodes: Vec<MujocoEpisode>,
}

/// Runs `policy` (bound to `robot`) for `episodes` episodes of seed `seed` on `robot.backend`
/// and in MuJoCo through `python` (an interpreter with `mujoco==4.0.1`).
pub fn replay_mujoco(
    policy: &Policy,
    robot: &RobotSetup,
    episodes: usize,
    seed: u64,
    python: &Path,
) -> Result<MujocoReplay> {
    if episodes == 0 {
        return Err(RlError::BadConfig("at least one episode is needed".into()));
    }
    let mut tasks = robot.tasks(episodes.min(8))?;
    let ours = evaluate(policy, &mut tasks, episodes, seed)?;

    let (task, driver) = robot
        .tasks
        .make_in_mujoco(Arc::clone(&robot.model), python)?;
    let mut mj_tasks = vec![task];
    let on_mujoco = evaluate(policy, &mut mj_tasks, episodes, seed)?;
    drop(mj_tasks);
    let mujoco_episodes = driver
        .lock()
        .map_err(|_| RlError::Incompatible("the MuJoCo driver lock is poisoned".into()))?
        .episodes()?;
    compare(ours, &on_mujoco, mujoco_episodes)
}

fn compare(
    ours: EvalStats,
    on_mujoco: &EvalStats,
    mujoco_episodes: Vec<MujocoEpisode>,
) -> Result<MujocoReplay> {
    let episodes = ours.episodes;
    if mujoco_episodes.len() != episodes {
        return Err(RlError::Incompatible(format!(
            "the MuJoCo driver ran {} episodes, expected {episodes}",
            mujoco_episodes.len()
        )));
    }
    let mut reward_mismatch = 0.0f64;
    for (k, (a, b)) in on_mujoco
        .per_episode
        .iter()
        .zip(&mujoco_episodes)
        .enumerate()
    {
        if a.unstable || a.length != b.steps {
            return Err(RlError::Unstable(format!(
                "episode {k} in MuJoCo: our task ran {} control steps{}, the driver {}",
                a.length,
                if a.unstable { " and then failed" } else { "" },
                b.steps
            )));
        }
        reward_mismatch = reward_mismatch.max((a.episode_return - b.episode_return).abs());
    }
    let col = |f: &dyn Fn(&EpisodeResult) -> f64| -> Vec<f64> {
        ours.per_episode.iter().map(f).collect()
    };
    let ours_side = Side::of(
        &col(&|e| e.episode_return),
        &col(&|e| e.distance),
        &col(&|e| e.length as f64),
    );
    let mj: Vec<[f64; 3]> = mujoco_episodes
        .iter()
        .map(|e| [e.episode_return, e.distance, e.steps as f64])
        .collect();
    let pick = |k: usize| mj.iter().map(|r| r[k]).collect::<Vec<f64>>();
    let mujoco = Side::of(&pick(0), &pick(1), &pick(2));
    Ok(MujocoReplay {
        episodes,
        return_ratio: mujoco.return_mean / ours_side.return_mean,
        ours: ours_side,
        mujoco,
        reward_mismatch,
        ours_episodes: ours.per_episode,
        mujoco_episodes,
    })
}

/// File of a run directory holding [`MujocoCheck`] (`morphogen evolve --verify-mujoco`).
pub const CHECK_FILE: &str = "mujoco_check.json";

/// The best design of an evolution run and its policy, run in MuJoCo beside our simulator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MujocoCheck {
    /// Id of the individual checked.
    pub individual: u64,
    /// Its proxy fitness in the run.
    pub fitness: Option<f64>,
    /// The comparison.
    pub replay: MujocoReplay,
}

impl MujocoCheck {
    /// Reads `dir`/[`CHECK_FILE`], if the run has one.
    pub fn read(dir: &Path) -> Result<Option<MujocoCheck>> {
        let path = dir.join(CHECK_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(RlError::Io { path, source }),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| RlError::Json { path, source })
    }
}
