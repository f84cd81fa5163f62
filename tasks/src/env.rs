//! The one [`Task`] implementation all four benchmarks share: a simulator plus the task's
//! world, placement, reset noise, reward, termination and observations. What differs per task is
//! data ([`crate::TaskDef`] and the resolved [`TaskParams`]).
//!
//! Construction happens in two parts so a vectorized pool can share the expensive, immutable
//! part: [`Setup`] (prepared model, robot layout, placement, bounds) once, then one
//! [`LocomotionTask`] per simulator.

use std::sync::Arc;

use mjcf::Model;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::id::TaskKind;
use crate::spec::{EnvSpec, Observation, StepInfo, Task, Transition};
use physics::{Backend, SimError, Simulator};

use crate::TaskError;
use crate::geometry::{geom_aabb, tilt};
use crate::observation::{self, ObsContext, ObsLayout, RootBlock, RootState};
use crate::options::{TaskOptions, TaskParams};
use crate::reset;
use crate::reward;
use crate::robot::{self, RobotLayout, RootDofs, RootKind};
use crate::termination::Health;
use crate::terrain::{Terrain, WorldKind, prepare_world};

/// Most lift steps tried before a robot is declared impossible to place (20 m at 0.05 m).
const MAX_LIFTS: usize = 400;

/// The immutable part of a task, shared by every environment of a pool.
#[derive(Debug)]
pub struct Setup {
    /// Resolved parameters.
    pub params: TaskParams,
    /// The model in the task's world.
    pub model: Arc<Model>,
    /// The robot.
    pub robot: RobotLayout,
    /// Observation layout.
    pub layout: ObsLayout,
    /// Observation and action sizes.
    pub spec: EnvSpec,
    /// The ground.
    pub terrain: Terrain,
    /// Ground reference height: terrain surface under the root at the reference pose (m);
    /// 0 for the swimmer.
    pub ground_ref: f64,
    /// Standing height `L`: root above the lowest collidable robot point at the reference pose
    /// (m), clamped at 0; 0 for the swimmer.
    pub standing_height: f64,
    /// Initial root height above the ground reference after placement (m).
    pub initial_height: f64,
    /// The placed reference configuration reset noise is added to.
    pub ref_qpos: Vec<f64>,
    /// Root orientation at the placed reference configuration.
    pub ref_quat: [f64; 4],
    /// Healthy ranges.
    pub health: Health,
    /// Seconds per control step.
    pub control_dt: f64,
}

impl Setup {
    /// Prepares `model` for task `kind`: builds the world, checks the robot, places it. Returns
    /// the setup and the simulator it used (ready to be the first environment's).
    pub fn new(
        kind: TaskKind,
        model: Arc<Model>,
        backend: Backend,
        options: &TaskOptions,
    ) -> Result<(Arc<Setup>, Box<dyn Simulator>), TaskError> {
        let params = TaskParams::resolve(kind, options).map_err(TaskError::BadOptions)?;
        let def = crate::definition(kind);
        let unsupported = |reason: String| TaskError::UnsupportedRobot { task: kind, reason };
        let prepared = Arc::new(prepare_world(
            &model,
            def.world,
            &params.gap_terrain,
            params.physics,
        ));
        let robot = robot::analyze(&prepared, def.root).map_err(unsupported)?;
        let layout = ObsLayout {
            root: match def.root {
                RootKind::PlanarXZ => RootBlock::PlanarXZ,
                RootKind::PlanarXY => RootBlock::PlanarXY,
                RootKind::Free => RootBlock::Free,
            },
            phase: params.phase_period.is_some(),
        };
        let mut sim = physics::build(backend, prepared.clone(), &params.sim)?;
        let terrain = Terrain::from_world(&prepared);
        let control_dt = prepared.option.timestep * params.frame_skip as f64;
        let mut ref_qpos = prepared.qpos0.clone();
        let zero_qvel = vec![0.0; prepared.nv];
        sim.set_state(&ref_qpos, &zero_qvel)?;

        let ground_task = def.world != WorldKind::Fluid;
        let (mut ground_ref, mut standing_height) = (0.0, 0.0);
        if ground_task {
            if robot.collidable_geoms.is_empty() {
                return Err(unsupported(
                    "no robot geom can collide (all have contype = conaffinity = 0), so it cannot stand on the ground".into(),
                ));
            }
            let root = sim.xpos()[robot.root_body];
            ground_ref = terrain.height_at(root[0], root[1]);
            if !ground_ref.is_finite() {
                return Err(unsupported(format!(
                    "there is no ground under the root's start position ({:.3}, {:.3})",
                    root[0], root[1]
                )));
            }
            let lowest = lowest_point(&*sim, &prepared, &robot);
            standing_height = (root[2] - lowest).max(0.0);
            if let Some(clearance) = params.reset_clearance {
                raise_root(&robot, &mut ref_qpos, ground_ref + clearance - lowest);
                sim.set_state(&ref_qpos, &zero_qvel)?;
            }
            if params.lift_until_clear {
                lift_until_clear(
                    &mut *sim,
                    &prepared,
                    &robot,
                    &terrain,
                    params.lift_step,
                    &mut ref_qpos,
                    &zero_qvel,
                )
                .map_err(|e| match e {
                    LiftError::Sim(s) => TaskError::Sim(s),
                    LiftError::Stuck => {
                        unsupported("the robot cannot be lifted clear of the ground".into())
                    }
                })?;
            }
        }
        let root_pos = sim.xpos()[robot.root_body];
        let ref_quat = sim.xquat()[robot.root_body];
        let initial_height = root_pos[2] - ground_ref;
        let health = Health {
            height: params
                .height_bounds
                .filter(|_| ground_task)
                .map(|b| b.resolve(standing_height, initial_height)),
            max_tilt: params.max_tilt_deg.map(f64::to_radians),
        };
        let mut graph = robot.graph.clone();
        graph.node_dim = layout.node_dim();
        let spec = EnvSpec {
            task: kind.into(),
            graph,
            flat_dim: layout.flat_dim(robot.flat_joints.len()),
            action_dim: prepared.nu,
            horizon: params.horizon,
            control_dt,
        };
        let setup = Setup {
            params,
            model: prepared,
            robot,
            layout,
            spec,
            terrain,
            ground_ref,
            standing_height,
            initial_height,
            ref_qpos,
            ref_quat,
            health,
            control_dt,
        };
        Ok((Arc::new(setup), sim))
    }

    fn obs_context(&self) -> ObsContext<'_> {
        ObsContext {
            robot: &self.robot,
            layout: self.layout,
            ground_ref: self.ground_ref,
            clip: self.params.velocity_clip,
            phase_period: self.params.phase_period,
        }
    }

    /// Tilt of the current state that the health check uses: |pitch| for a planar x–z root,
    /// 0 for a planar x–y root, the tilt of the vertical from the reference for a free root.
    fn tilt(&self, root: &RootState) -> f64 {
        match (self.layout.root, self.robot.root) {
            (RootBlock::PlanarXZ, _) => root.angle.abs(),
            (RootBlock::PlanarXY, _) => 0.0,
            (RootBlock::Free, _) => tilt(root.quat, self.ref_quat),
        }
    }
}

/// Lowest z of the robot's collidable geoms in the simulator's current state.
fn lowest_point(sim: &dyn Simulator, model: &Model, robot: &RobotLayout) -> f64 {
    let (xpos, xquat) = (sim.xpos(), sim.xquat());
    robot
        .collidable_geoms
        .iter()
        .map(|&g| {
            let geom = &model.geoms[g];
            geom_aabb(geom, xpos[geom.body], xquat[geom.body]).0[2]
        })
        .fold(f64::INFINITY, f64::min)
}

/// Whether any collidable robot geom reaches below the ground under it.
fn penetrates(sim: &dyn Simulator, model: &Model, robot: &RobotLayout, terrain: &Terrain) -> bool {
    let (xpos, xquat) = (sim.xpos(), sim.xquat());
    robot.collidable_geoms.iter().any(|&g| {
        let geom = &model.geoms[g];
        let (lo, hi) = geom_aabb(geom, xpos[geom.body], xquat[geom.body]);
        lo[2] < terrain.max_height_over([lo[0], lo[1]], [hi[0], hi[1]])
    })
}

/// Moves the root up by `dz` (world z) in `qpos`.
fn raise_root(robot: &RobotLayout, qpos: &mut [f64], dz: f64) {
    match robot.root {
        RootDofs::Planar { b, .. } => qpos[b.qpos_adr] += b.sign * dz,
        RootDofs::Free { qpos_adr, .. } => qpos[qpos_adr + 2] += dz,
    }
}

enum LiftError {
    Sim(SimError),
    Stuck,
}

/// T2A's gap rule: while the robot touches the ground, raise the root by `step`.
fn lift_until_clear(
    sim: &mut dyn Simulator,
    model: &Model,
    robot: &RobotLayout,
    terrain: &Terrain,
    step: f64,
    qpos: &mut [f64],
    qvel: &[f64],
) -> Result<(), LiftError> {
    for _ in 0..MAX_LIFTS {
        if !penetrates(sim, model, robot, terrain) {
            return Ok(());
        }
        raise_root(robot, qpos, step);
        sim.set_state(qpos, qvel).map_err(LiftError::Sim)?;
    }
    Err(LiftError::Stuck)
}

/// One benchmark environment.
pub struct LocomotionTask {
    setup: Arc<Setup>,
    sim: Box<dyn Simulator>,
    obs: Observation,
    ctrl: Vec<f64>,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    start: [f64; 2],
    steps: usize,
    /// The episode ended (or the simulation failed): `step` refuses until `reset`.
    needs_reset: bool,
}

impl LocomotionTask {
    /// A task on `sim`, which must simulate `setup.model`. Call [`Task::reset`] before stepping.
    pub fn new(setup: Arc<Setup>, sim: Box<dyn Simulator>) -> LocomotionTask {
        let spec = &setup.spec;
        let obs = Observation {
            nodes: vec![0.0; spec.graph.n_nodes * spec.graph.node_dim],
            flat: vec![0.0; spec.flat_dim],
        };
        let (nq, nv, nu) = (setup.model.nq, setup.model.nv, setup.model.nu);
        LocomotionTask {
            setup,
            sim,
            obs,
            ctrl: vec![0.0; nu],
            qpos: vec![0.0; nq],
            qvel: vec![0.0; nv],
            start: [0.0; 2],
            steps: 0,
            needs_reset: true,
        }
    }

    /// The shared setup (parameters, layout, placement).
    pub fn setup(&self) -> &Arc<Setup> {
        &self.setup
    }

    fn refresh_obs(&mut self) -> RootState {
        let s = &*self.setup;
        let root = observation::root_state(&s.robot, &*self.sim, s.ground_ref);
        observation::write(&s.obs_context(), &*self.sim, &root, &mut self.obs);
        root
    }

    fn info(&self, root: &RootState, terms: reward::RewardTerms) -> StepInfo {
        let dx = root.pos[0] - self.start[0];
        let dy = root.pos[1] - self.start[1];
        let [fx, fy] = self.setup.spec.task.forward();
        StepInfo {
            forward_reward: terms.forward,
            alive_bonus: terms.alive,
            ctrl_cost: terms.ctrl_cost,
            distance: (dx * dx + dy * dy).sqrt(),
            forward_displacement: dx * fx + dy * fy,
            steps: self.steps,
        }
    }
}

impl Task for LocomotionTask {
    fn spec(&self) -> &EnvSpec {
        &self.setup.spec
    }

    fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        let s = Arc::clone(&self.setup);
        self.needs_reset = true;
        self.sim.reset();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.qpos.copy_from_slice(&s.ref_qpos);
        self.qvel.fill(0.0);
        reset::add_noise(
            &mut rng,
            s.params.reset_noise,
            &mut self.qpos,
            &mut self.qvel,
        );
        if let RootDofs::Free { qpos_adr, .. } = s.robot.root {
            reset::normalize_quat(&mut self.qpos, qpos_adr + 3);
            if s.params.reset_clearance.is_some() {
                // T2A sets the height exactly after the noise (z := 0.4).
                self.qpos[qpos_adr + 2] = s.ref_qpos[qpos_adr + 2];
            }
        }
        self.sim.set_state(&self.qpos, &self.qvel)?;
        if s.params.lift_until_clear {
            lift_until_clear(
                &mut *self.sim,
                &s.model,
                &s.robot,
                &s.terrain,
                s.params.lift_step,
                &mut self.qpos,
                &self.qvel,
            )
            .map_err(|e| match e {
                LiftError::Sim(e) => e,
                LiftError::Stuck => {
                    SimError::InvalidModel("the robot cannot be lifted clear of the ground".into())
                }
            })?;
        }
        self.steps = 0;
        let root = self.refresh_obs();
        self.start = [root.pos[0], root.pos[1]];
        self.needs_reset = false;
        Ok(())
    }

    fn observation(&self) -> &Observation {
        &self.obs
    }

    fn step(&mut self, action: &[f32]) -> Result<Transition, SimError> {
        if self.needs_reset {
            return Err(SimError::BadInput(
                "the episode has ended (or was never started): call reset before step".into(),
            ));
        }
        if action.len() != self.ctrl.len() {
            return Err(SimError::BadInput(format!(
                "action has {} entries, the robot has {} actuators",
                action.len(),
                self.ctrl.len()
            )));
        }
        if let Some(i) = action.iter().position(|u| !u.is_finite()) {
            return Err(SimError::BadInput(format!(
                "action[{i}] is not finite ({})",
                action[i]
            )));
        }
        for (c, &u) in self.ctrl.iter_mut().zip(action) {
            *c = f64::from(u);
        }
        let s = Arc::clone(&self.setup);
        let x_before = self.sim.xpos()[s.robot.root_body][0];
        for _ in 0..s.params.frame_skip {
            if let Err(e) = self.sim.step(&self.ctrl) {
                self.needs_reset = true;
                return Err(e);
            }
        }
        self.steps += 1;
        let root = self.refresh_obs();
        let terms = reward::terms(
            x_before,
            root.pos[0],
            s.control_dt,
            s.params.alive_bonus,
            s.params.ctrl_cost_weight,
            action,
        );
        let healthy = s.health.is_healthy(root.height, s.tilt(&root));
        let terminated = s.params.terminate_when_unhealthy && !healthy;
        let truncated = !terminated && self.steps >= s.params.horizon;
        self.needs_reset = terminated || truncated;
        Ok(Transition {
            reward: terms.total(),
            terminated,
            truncated,
            info: self.info(&root, terms),
        })
    }

    fn sim(&self) -> &dyn Simulator {
        &*self.sim
    }
}
