//! Recording a rollout: per control step the root pose, every body's pose, the action and the
//! reward terms, plus the static geometry needed to draw the robot and its world. The JSON form
//! of [`Trajectory`] is the input of pictures and the viewer; `docs/trajectory.md` is its schema.

use mjcf::Model;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::id::TaskId;
use crate::spec::{Observation, StepInfo, Task};
use physics::{Backend, SimError, Simulator};

/// Format tag of a trajectory file.
pub const FORMAT: &str = "morphogen-trajectory";
/// Schema version (see `docs/trajectory.md`).
pub const VERSION: u32 = 1;

/// Where a rollout's actions come from.
pub enum Controller<'a> {
    /// All actions 0.
    Zero,
    /// Independent uniform actions in each actuator's control range (`[−1, 1]` when the
    /// actuator is not control-limited), drawn from the rollout seed.
    Random,
    /// A policy: observation in, one action per actuator out (an error ends the rollout).
    Policy(&'a mut dyn FnMut(&Observation) -> Result<Vec<f32>, String>),
}

impl Controller<'_> {
    /// The name written into the trajectory.
    pub fn label(&self) -> &'static str {
        match self {
            Controller::Zero => "zero",
            Controller::Random => "random",
            Controller::Policy(_) => "policy",
        }
    }
}

/// A body of the robot (world excluded).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyInfo {
    /// Name as written (may be empty).
    pub name: String,
    /// Index of the parent in [`Trajectory::bodies`], `None` for the root.
    pub parent: Option<usize>,
}

/// A geom with its frame relative to its body (world geoms: relative to the world).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeomInfo {
    /// Name as written (may be empty).
    pub name: String,
    /// Index in [`Trajectory::bodies`], `None` for a world geom (floor, terrain).
    pub body: Option<usize>,
    /// `plane`, `hfield`, `sphere`, `capsule`, `ellipsoid`, `cylinder` or `box`.
    #[serde(rename = "type")]
    pub kind: String,
    /// MuJoCo size triple (capsule: radius, half-length along the geom's z).
    pub size: [f64; 3],
    /// Position in the body frame (m).
    pub pos: [f64; 3],
    /// Orientation in the body frame `[w, x, y, z]`.
    pub quat: [f64; 4],
    /// Colour.
    pub rgba: [f64; 4],
}

/// The state after one control step (or after the reset, for the first frame).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    /// Control steps since the episode's reset (0 = the reset state).
    pub step: usize,
    /// Simulation time (s).
    pub time: f64,
    /// Generalised positions (nq).
    pub qpos: Vec<f64>,
    /// Root body position, world frame (m).
    pub root_pos: [f64; 3],
    /// Root body orientation `[w, x, y, z]`.
    pub root_quat: [f64; 4],
    /// Position of every robot body, world frame, in [`Trajectory::bodies`] order (m).
    pub body_pos: Vec<[f64; 3]>,
    /// Orientation of every robot body `[w, x, y, z]`.
    pub body_quat: Vec<[f64; 4]>,
    /// The action that led to this state (`None` on the reset frame).
    pub action: Option<Vec<f32>>,
    /// Its reward (`None` on the reset frame).
    pub reward: Option<f64>,
    /// Its reward terms and progress (`None` on the reset frame).
    pub info: Option<StepInfo>,
}

/// One episode of a rollout.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeTrace {
    /// The reset seed.
    pub seed: u64,
    /// The reset frame, then one frame per control step.
    pub frames: Vec<Frame>,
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
    /// Ended because the simulation became unstable.
    pub unstable: bool,
}

/// A recorded rollout.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trajectory {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The task.
    pub task: TaskId,
    /// The simulator backend.
    pub backend: Backend,
    /// Where the robot came from (a path or a label).
    pub robot: String,
    /// `zero`, `random` or `policy`.
    pub controller: String,
    /// The rollout seed (reset seeds and random actions derive from it).
    pub seed: u64,
    /// Seconds per control step.
    pub control_dt: f64,
    /// Physics time step (s).
    pub timestep: f64,
    /// Physics steps per control step.
    pub frame_skip: usize,
    /// The robot's bodies (world excluded).
    pub bodies: Vec<BodyInfo>,
    /// Every geom of the task's world (terrain and floor included).
    pub geoms: Vec<GeomInfo>,
    /// The episodes, in order; only the last one may be cut short by the step budget.
    pub episodes: Vec<EpisodeTrace>,
}

/// The bodies (world excluded) and every geom of `model`, as a trajectory records them.
pub fn static_geometry(model: &Model) -> (Vec<BodyInfo>, Vec<GeomInfo>) {
    let bodies = model.bodies[1..]
        .iter()
        .map(|b| BodyInfo {
            name: b.name.clone(),
            parent: (b.parent != 0).then(|| b.parent - 1),
        })
        .collect();
    let geoms = model
        .geoms
        .iter()
        .map(|g| GeomInfo {
            name: g.name.clone(),
            body: (g.body != 0).then(|| g.body - 1),
            kind: g.kind.mjcf_name().to_string(),
            size: g.size,
            pos: g.pos,
            quat: g.quat,
            rgba: g.rgba,
        })
        .collect();
    (bodies, geoms)
}

fn frame(
    sim: &dyn Simulator,
    step: usize,
    action: Option<Vec<f32>>,
    reward: Option<f64>,
    info: Option<StepInfo>,
) -> Frame {
    let (xpos, xquat) = (sim.xpos(), sim.xquat());
    Frame {
        step,
        time: sim.time(),
        qpos: sim.qpos().to_vec(),
        root_pos: xpos[1],
        root_quat: xquat[1],
        body_pos: xpos[1..].to_vec(),
        body_quat: xquat[1..].to_vec(),
        action,
        reward,
        info,
    }
}

/// Why a rollout stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RolloutError {
    /// The simulator refused a reset.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The policy failed or gave the wrong number of actions.
    #[error("policy: {0}")]
    Policy(String),
}

/// Runs `steps` control steps of `task` with `controller`, resetting whenever an episode ends,
/// and records every state. Reset seeds and random actions come from `seed`. An unstable
/// simulation ends the rollout (the last episode is marked `unstable`).
pub fn record(
    task: &mut dyn Task,
    controller: &mut Controller<'_>,
    steps: usize,
    seed: u64,
    robot_label: &str,
) -> Result<Trajectory, RolloutError> {
    let spec = task.spec().clone();
    let model = task.sim().model().clone();
    let (bodies, geoms) = static_geometry(&model);
    let ranges: Vec<[f64; 2]> = model
        .actuators
        .iter()
        .map(|a| {
            if a.ctrllimited {
                a.ctrlrange
            } else {
                [-1.0, 1.0]
            }
        })
        .collect();
    let mut seeds = ChaCha8Rng::seed_from_u64(seed);
    let mut noise = ChaCha8Rng::seed_from_u64(seed);
    noise.set_stream(1);
    let label = controller.label().to_string();
    let mut episodes = Vec::new();
    let mut done = 0;
    'episodes: while done < steps {
        let ep_seed = seeds.next_u64();
        task.reset(ep_seed)?;
        let mut ep = EpisodeTrace {
            seed: ep_seed,
            frames: vec![frame(task.sim(), 0, None, None, None)],
            episode_return: 0.0,
            length: 0,
            distance: 0.0,
            forward_displacement: 0.0,
            terminated: false,
            truncated: false,
            unstable: false,
        };
        while done < steps {
            let action: Vec<f32> = match controller {
                Controller::Zero => vec![0.0; spec.action_dim],
                Controller::Random => ranges
                    .iter()
                    .map(|r| noise.random_range(r[0]..=r[1]) as f32)
                    .collect(),
                Controller::Policy(f) => f(task.observation()).map_err(RolloutError::Policy)?,
            };
            if action.len() != spec.action_dim {
                return Err(RolloutError::Policy(format!(
                    "gave {} actions, the robot has {} actuators",
                    action.len(),
                    spec.action_dim
                )));
            }
            done += 1;
            match task.step(&action) {
                Ok(t) => {
                    ep.episode_return += t.reward;
                    ep.length = t.info.steps;
                    ep.distance = t.info.distance;
                    ep.forward_displacement = t.info.forward_displacement;
                    ep.terminated = t.terminated;
                    ep.truncated = t.truncated;
                    ep.frames.push(frame(
                        task.sim(),
                        t.info.steps,
                        Some(action),
                        Some(t.reward),
                        Some(t.info),
                    ));
                    if t.terminated || t.truncated {
                        episodes.push(ep);
                        continue 'episodes;
                    }
                }
                Err(SimError::BadInput(msg)) => return Err(RolloutError::Policy(msg)),
                Err(_) => {
                    ep.unstable = true;
                    episodes.push(ep);
                    break 'episodes;
                }
            }
        }
        episodes.push(ep);
    }
    Ok(Trajectory {
        format: FORMAT.to_string(),
        version: VERSION,
        task: spec.task,
        backend: task.sim().backend(),
        robot: robot_label.to_string(),
        controller: label,
        seed,
        control_dt: spec.control_dt,
        timestep: model.option.timestep,
        frame_skip: (spec.control_dt / model.option.timestep).round() as usize,
        bodies,
        geoms,
        episodes,
    })
}
