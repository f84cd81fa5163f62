//! [`VecEnv`]: N environments of one task and robot, stepped in parallel with rayon, with
//! auto-reset, per-environment seeds and episode statistics.
//!
//! Determinism: environment `i` draws its episode seeds from its own ChaCha8 stream (`seed`,
//! stream `i`), and environments never share state, so results are identical for any number of
//! threads. Stepping runs on the current rayon pool; pick the thread count by calling
//! [`VecEnv::step`] inside `ThreadPool::install`.
//!
//! Buffers are allocated once: a step writes observations, rewards and flags in place.

use std::sync::Arc;

use mjcf::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::id::TaskKind;
use crate::spec::{EnvSpec, Observation, StepInfo, Task};
use physics::{Backend, SimError};

use crate::env::{LocomotionTask, Setup};
use crate::{TaskError, TaskOptions};

/// Options of a pool.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct VecEnvOptions {
    /// Number of environments (default: 8).
    pub n_envs: usize,
    /// Seed of the episode-seed streams (default: 0).
    pub seed: u64,
}

impl Default for VecEnvOptions {
    fn default() -> Self {
        VecEnvOptions { n_envs: 8, seed: 0 }
    }
}

/// One finished episode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeStats {
    /// Which environment.
    pub env: usize,
    /// The reset seed of the episode.
    pub seed: u64,
    /// Sum of rewards.
    pub episode_return: f64,
    /// Control steps.
    pub length: usize,
    /// Distance of the root from its start in the ground plane at the end (m).
    pub distance: f64,
    /// Displacement along +x at the end (m).
    pub forward_displacement: f64,
    /// Ended by a termination condition.
    pub terminated: bool,
    /// Ended by the horizon.
    pub truncated: bool,
    /// Ended because the simulation became unstable (T2A: the episode ends with reward 0).
    pub unstable: bool,
}

struct Slot {
    task: Box<dyn Task>,
    rng: ChaCha8Rng,
    seed: u64,
    episode_return: f64,
    last_info: StepInfo,
    reward: f64,
    terminated: bool,
    truncated: bool,
    info: StepInfo,
    final_obs: Observation,
    finished: Option<EpisodeStats>,
    error: Option<SimError>,
}

impl Slot {
    fn reset(&mut self) -> Result<(), SimError> {
        self.seed = self.rng.next_u64();
        self.episode_return = 0.0;
        self.last_info = StepInfo::default();
        self.task.reset(self.seed)
    }

    fn step(&mut self, env: usize, action: &[f32]) {
        self.finished = None;
        let (reward, terminated, truncated, unstable, info) = match self.task.step(action) {
            Ok(t) => (t.reward, t.terminated, t.truncated, false, t.info),
            Err(SimError::BadInput(msg)) => {
                self.error = Some(SimError::BadInput(msg));
                return;
            }
            Err(_) => (0.0, true, false, true, self.last_info),
        };
        self.reward = reward;
        self.terminated = terminated;
        self.truncated = truncated;
        self.info = info;
        self.episode_return += reward;
        self.last_info = info;
        if terminated || truncated {
            let obs = self.task.observation();
            self.final_obs.nodes.copy_from_slice(&obs.nodes);
            self.final_obs.flat.copy_from_slice(&obs.flat);
            self.finished = Some(EpisodeStats {
                env,
                seed: self.seed,
                episode_return: self.episode_return,
                length: if unstable { info.steps + 1 } else { info.steps },
                distance: info.distance,
                forward_displacement: info.forward_displacement,
                terminated,
                truncated,
                unstable,
            });
            if let Err(e) = self.reset() {
                self.error = Some(e);
            }
        }
    }
}

/// N environments of one task and robot.
pub struct VecEnv {
    spec: EnvSpec,
    slots: Vec<Slot>,
    nodes: Vec<f32>,
    flat: Vec<f32>,
    final_nodes: Vec<f32>,
    final_flat: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<StepInfo>,
    episodes: Vec<EpisodeStats>,
    unstable_episodes: usize,
}

impl VecEnv {
    /// `options.n_envs` environments of task `kind` on the robot in `model`, all reset.
    pub fn new(
        kind: TaskKind,
        model: Arc<Model>,
        backend: Backend,
        task_options: &TaskOptions,
        options: &VecEnvOptions,
    ) -> Result<VecEnv, TaskError> {
        if options.n_envs == 0 {
            return Err(TaskError::BadOptions(
                "a VecEnv needs at least one environment".into(),
            ));
        }
        let (setup, first) = Setup::new(kind, model, backend, task_options)?;
        let mut tasks: Vec<Box<dyn Task>> = Vec::with_capacity(options.n_envs);
        tasks.push(Box::new(LocomotionTask::new(Arc::clone(&setup), first)));
        for _ in 1..options.n_envs {
            let sim = physics::build(backend, Arc::clone(&setup.model), &setup.params.sim)?;
            tasks.push(Box::new(LocomotionTask::new(Arc::clone(&setup), sim)));
        }
        VecEnv::from_tasks(tasks, options.seed)
    }

    /// A pool of ready-made tasks (all with the same [`EnvSpec`]), all reset.
    pub fn from_tasks(tasks: Vec<Box<dyn Task>>, seed: u64) -> Result<VecEnv, TaskError> {
        let Some(first) = tasks.first() else {
            return Err(TaskError::BadOptions(
                "a VecEnv needs at least one environment".into(),
            ));
        };
        let spec = first.spec().clone();
        if let Some(i) = tasks.iter().position(|t| *t.spec() != spec) {
            return Err(TaskError::BadOptions(format!(
                "environment {i} has a different EnvSpec from environment 0"
            )));
        }
        let n = tasks.len();
        let (nd, fd) = (spec.graph.n_nodes * spec.graph.node_dim, spec.flat_dim);
        let slots = tasks
            .into_iter()
            .enumerate()
            .map(|(i, task)| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i as u64);
                Slot {
                    task,
                    rng,
                    seed: 0,
                    episode_return: 0.0,
                    last_info: StepInfo::default(),
                    reward: 0.0,
                    terminated: false,
                    truncated: false,
                    info: StepInfo::default(),
                    final_obs: Observation {
                        nodes: vec![0.0; nd],
                        flat: vec![0.0; fd],
                    },
                    finished: None,
                    error: None,
                }
            })
            .collect();
        let mut env = VecEnv {
            spec,
            slots,
            nodes: vec![0.0; n * nd],
            flat: vec![0.0; n * fd],
            final_nodes: vec![0.0; n * nd],
            final_flat: vec![0.0; n * fd],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![StepInfo::default(); n],
            episodes: Vec::new(),
            unstable_episodes: 0,
        };
        env.reset_all()?;
        Ok(env)
    }

    /// Starts a new episode in every environment (the seed streams continue).
    pub fn reset_all(&mut self) -> Result<(), SimError> {
        self.slots.par_iter_mut().try_for_each(Slot::reset)?;
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.rewards.fill(0.0);
        self.gather();
        Ok(())
    }

    /// One control step of every environment. `actions` is `n_envs × action_dim`, row-major.
    /// An environment whose episode ends is reset at once: [`VecEnv::obs_nodes`] then holds the
    /// new episode's first observation and [`VecEnv::final_obs_nodes`] the last one of the
    /// episode that ended. An unstable simulation ends its episode with reward 0 (T2A's rule)
    /// and is counted in [`VecEnv::unstable_episodes`]. Errors only on a malformed action or if
    /// a reset fails.
    pub fn step(&mut self, actions: &[f32]) -> Result<(), SimError> {
        let ad = self.spec.action_dim;
        let n = self.slots.len();
        if actions.len() != n * ad {
            return Err(SimError::BadInput(format!(
                "actions has {} entries, expected {n} envs × {ad} actions",
                actions.len()
            )));
        }
        self.slots
            .par_iter_mut()
            .zip(actions.par_chunks(ad.max(1)))
            .enumerate()
            .for_each(|(i, (slot, a))| slot.step(i, a));
        if let Some(e) = self.slots.iter_mut().find_map(|s| s.error.take()) {
            return Err(e);
        }
        self.gather();
        Ok(())
    }

    /// Copies per-environment results into the contiguous buffers, in environment order.
    fn gather(&mut self) {
        let nd = self.spec.graph.n_nodes * self.spec.graph.node_dim;
        let fd = self.spec.flat_dim;
        for (i, slot) in self.slots.iter_mut().enumerate() {
            let obs = slot.task.observation();
            self.nodes[i * nd..(i + 1) * nd].copy_from_slice(&obs.nodes);
            self.flat[i * fd..(i + 1) * fd].copy_from_slice(&obs.flat);
            self.rewards[i] = slot.reward;
            self.terminated[i] = slot.terminated;
            self.truncated[i] = slot.truncated;
            self.infos[i] = slot.info;
            if let Some(ep) = slot.finished.take() {
                self.final_nodes[i * nd..(i + 1) * nd].copy_from_slice(&slot.final_obs.nodes);
                self.final_flat[i * fd..(i + 1) * fd].copy_from_slice(&slot.final_obs.flat);
                self.unstable_episodes += usize::from(ep.unstable);
                self.episodes.push(ep);
            }
            slot.reward = 0.0;
            slot.terminated = false;
            slot.truncated = false;
        }
    }

    /// Observation and action sizes (the same for every environment).
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Number of environments.
    pub fn n_envs(&self) -> usize {
        self.slots.len()
    }

    /// Graph observations, `n_envs × n_nodes × node_dim`, row-major.
    pub fn obs_nodes(&self) -> &[f32] {
        &self.nodes
    }

    /// Flat observations, `n_envs × flat_dim`.
    pub fn obs_flat(&self) -> &[f32] {
        &self.flat
    }

    /// For environments whose episode ended in the last step: the episode's last graph
    /// observation (stale elsewhere). Needed to bootstrap the value of truncated episodes.
    pub fn final_obs_nodes(&self) -> &[f32] {
        &self.final_nodes
    }

    /// The flat counterpart of [`VecEnv::final_obs_nodes`].
    pub fn final_obs_flat(&self) -> &[f32] {
        &self.final_flat
    }

    /// Rewards of the last step.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Which environments' episodes ended by termination in the last step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Which environments' episodes ended by the horizon in the last step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    /// Step infos of the last step.
    pub fn infos(&self) -> &[StepInfo] {
        &self.infos
    }

    /// Episodes finished since the last call, in the order they finished (by step, then by
    /// environment).
    pub fn drain_episodes(&mut self) -> std::vec::Drain<'_, EpisodeStats> {
        self.episodes.drain(..)
    }

    /// Episodes ended by an unstable simulation since the pool was made.
    pub fn unstable_episodes(&self) -> usize {
        self.unstable_episodes
    }

    /// Environment `i` (read-only).
    pub fn task(&self, i: usize) -> Option<&dyn Task> {
        self.slots.get(i).map(|s| &*s.task)
    }
}
