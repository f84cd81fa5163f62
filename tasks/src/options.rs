//! Task configuration: the user-facing [`TaskOptions`] (documented defaults, per-task overrides)
//! and the resolved [`TaskParams`] a task actually runs with.
//!
//! Every number a task uses comes from here. The per-task values (reset noise, alive bonus,
//! control cost, height and tilt bounds, time step) are Transform2Act's
//! (`shared/research/t2a.md` §1 and §8); where T2A's rule only makes sense for its own robot the
//! height bounds are relative to the robot (see [`HeightBounds`] and `docs/tasks.md`).

use crate::id::TaskKind;
use physics::SimOptions;

use crate::terrain::GapTerrain;

/// Healthy range of the root height above the ground reference (the terrain surface under the
/// root at the start of the episode).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum HeightBounds {
    /// Relative to the robot: healthy while `min_frac · L < h < max_frac · max(L, h0)`, where
    /// `L` is the root's height above the robot's lowest collidable point in the reference pose
    /// (its "standing height") and `h0` the root height above the ground after placement at the
    /// reference pose. Meaningful for any evolved robot.
    Relative {
        /// Lower bound as a fraction of `L`.
        min_frac: f64,
        /// Upper bound as a multiple of `max(L, h0)`.
        max_frac: f64,
    },
    /// T2A's literal rule: healthy while `min < h < max`, `h` in metres above the ground
    /// reference (T2A's hopper: 0.7 and 2.0 over a floor at z = 0).
    Absolute {
        /// Lower bound (m).
        min: f64,
        /// Upper bound (m).
        max: f64,
    },
}

impl HeightBounds {
    /// The bounds in metres above the ground reference for a robot with standing height `l`
    /// and initial height `h0`.
    pub fn resolve(&self, l: f64, h0: f64) -> (f64, f64) {
        match *self {
            HeightBounds::Relative { min_frac, max_frac } => (min_frac * l, max_frac * l.max(h0)),
            HeightBounds::Absolute { min, max } => (min, max),
        }
    }
}

/// Options for building a task. Fields set to `None` take the task's own value (see
/// [`TaskParams::resolve`] and `docs/tasks.md`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct TaskOptions {
    /// Physics steps per control step (default: 4, as in all four T2A environments).
    pub frame_skip: usize,
    /// Control steps per episode before truncation (default: 1000).
    pub horizon: usize,
    /// Observed velocities are clipped to ±this (default: 10, T2A's `clip_qvel`).
    pub velocity_clip: f64,
    /// Half-width of the uniform reset noise added to every qpos and qvel entry (default: None =
    /// 0.005 for hopper and gap, 0.1 for ant and swimmer).
    pub reset_noise: Option<f64>,
    /// Reward paid every control step (default: None = 1.0 hopper, 0.1 gap, 0 ant and swimmer).
    pub alive_bonus: Option<f64>,
    /// Weight of `mean(u²)` subtracted from the reward (default: None = 0 hopper and gap, 1e-4 ant
    /// and swimmer).
    pub ctrl_cost_weight: Option<f64>,
    /// Healthy root-height range (default: None = relative bounds per task: hopper (0.6, 1.6),
    /// gap (5/7, 2.0), ant (0, 5.0); swimmer has none).
    pub height_bounds: Option<HeightBounds>,
    /// Largest healthy tilt of the root from its reference orientation, in degrees (default: None
    /// = 20° pitch for hopper and gap, 60° tilt for ant, none for swimmer).
    pub max_tilt_deg: Option<f64>,
    /// End the episode when the robot becomes unhealthy (default: true). When false the
    /// episode only ends by the horizon (the alive bonus is still paid).
    pub terminate_when_unhealthy: bool,
    /// Use the task's world physics (time step, gravity, fluid density and viscosity) instead
    /// of the robot file's `<option>` values (default: true: hopper and gap 0.002 s, ant and
    /// swimmer 0.01 s, gravity −9.81, swimmer in a fluid of density 4000 and viscosity 0.1). The
    /// integrator and solver settings always come from the file.
    pub task_physics: bool,
    /// Platforms and gaps of the gap task (default: T2A's terrain, see [`GapTerrain`]).
    pub gap_terrain: GapTerrain,
    /// Simulator options (default: [`SimOptions::default`]).
    pub sim: SimOptions,
}

impl Default for TaskOptions {
    fn default() -> Self {
        TaskOptions {
            frame_skip: 4,
            horizon: 1000,
            velocity_clip: 10.0,
            reset_noise: None,
            alive_bonus: None,
            ctrl_cost_weight: None,
            height_bounds: None,
            max_tilt_deg: None,
            terminate_when_unhealthy: true,
            task_physics: true,
            gap_terrain: GapTerrain::default(),
            sim: SimOptions::default(),
        }
    }
}

/// The world physics a task imposes (see [`TaskOptions::task_physics`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorldPhysics {
    /// Simulation time step (s).
    pub timestep: f64,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Fluid density (kg/m³).
    pub density: f64,
    /// Fluid viscosity (Pa·s).
    pub viscosity: f64,
}

/// Everything a task runs with, resolved from [`TaskOptions`] and the task's own values.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskParams {
    /// The task.
    pub kind: TaskKind,
    /// Physics steps per control step.
    pub frame_skip: usize,
    /// Control steps per episode.
    pub horizon: usize,
    /// Velocity clip for observations.
    pub velocity_clip: f64,
    /// Uniform reset-noise half-width on qpos and qvel.
    pub reset_noise: f64,
    /// Alive bonus per control step.
    pub alive_bonus: f64,
    /// Weight of `mean(u²)`.
    pub ctrl_cost_weight: f64,
    /// Healthy root-height range, if the task has one.
    pub height_bounds: Option<HeightBounds>,
    /// Largest healthy tilt (degrees), if the task has one.
    pub max_tilt_deg: Option<f64>,
    /// Whether unhealthy states end the episode.
    pub terminate_when_unhealthy: bool,
    /// After the reset noise, raise the root in steps of [`TaskParams::lift_step`] until no
    /// collidable geom penetrates the terrain (T2A's gap rule, applied to every ground task so
    /// that a robot written for a flat floor can start on a platform).
    pub lift_until_clear: bool,
    /// Lift step (m) (T2A: 0.05).
    pub lift_step: f64,
    /// Ant: at reset the free root is placed this high (m) above the height at which the robot's
    /// lowest point touches the ground (T2A sets z := 0.4 for its ant, whose lowest point is
    /// 0.25 m below the root: clearance 0.15).
    pub reset_clearance: Option<f64>,
    /// Period of the gap phase observation `x / period − floor(x / period)` (gap only: 3.2 m).
    pub phase_period: Option<f64>,
    /// World physics imposed on the model, if [`TaskOptions::task_physics`].
    pub physics: Option<WorldPhysics>,
    /// Gap terrain (used by the gap task only).
    pub gap_terrain: GapTerrain,
    /// Simulator options.
    pub sim: SimOptions,
}

impl TaskParams {
    /// Resolves `options` for `kind`. Errors on a value no task can run with.
    pub fn resolve(kind: TaskKind, options: &TaskOptions) -> Result<TaskParams, String> {
        let def = crate::definition(kind);
        let p = TaskParams {
            kind,
            frame_skip: options.frame_skip,
            horizon: options.horizon,
            velocity_clip: options.velocity_clip,
            reset_noise: options.reset_noise.unwrap_or(def.reset_noise),
            alive_bonus: options.alive_bonus.unwrap_or(def.alive_bonus),
            ctrl_cost_weight: options.ctrl_cost_weight.unwrap_or(def.ctrl_cost_weight),
            height_bounds: options.height_bounds.or(def.height_bounds),
            max_tilt_deg: options.max_tilt_deg.or(def.max_tilt_deg),
            terminate_when_unhealthy: options.terminate_when_unhealthy,
            lift_until_clear: def.lift_until_clear,
            lift_step: 0.05,
            reset_clearance: def.reset_clearance,
            phase_period: def.phase_period,
            physics: options.task_physics.then_some(def.physics),
            gap_terrain: options.gap_terrain.clone(),
            sim: options.sim.clone(),
        };
        p.validate()?;
        Ok(p)
    }

    fn validate(&self) -> Result<(), String> {
        if self.frame_skip == 0 {
            return Err("frame_skip must be at least 1".into());
        }
        if self.horizon == 0 {
            return Err("horizon must be at least 1".into());
        }
        let finite_nonneg = [
            ("velocity_clip", self.velocity_clip),
            ("reset_noise", self.reset_noise),
            ("ctrl_cost_weight", self.ctrl_cost_weight),
        ];
        for (name, v) in finite_nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be finite and ≥ 0, got {v}"));
            }
        }
        if !self.alive_bonus.is_finite() {
            return Err(format!(
                "alive_bonus must be finite, got {}",
                self.alive_bonus
            ));
        }
        if let Some(t) = self.max_tilt_deg
            && !(t.is_finite() && t > 0.0)
        {
            return Err(format!("max_tilt_deg must be finite and > 0, got {t}"));
        }
        if let Some(b) = self.height_bounds {
            let (lo, hi) = match b {
                HeightBounds::Relative { min_frac, max_frac } => (min_frac, max_frac),
                HeightBounds::Absolute { min, max } => (min, max),
            };
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!("height bounds need finite min < max, got {b:?}"));
            }
        }
        self.gap_terrain.validate()
    }

    /// Seconds of simulated time per control step for a model with this time step.
    pub fn control_dt(&self, model_timestep: f64) -> f64 {
        let ts = self.physics.map_or(model_timestep, |p| p.timestep);
        ts * self.frame_skip as f64
    }
}
