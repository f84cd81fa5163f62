//! Real MuJoCo behind the [`Simulator`] trait, for running our task code and trained policies
//! in MuJoCo itself (`morphogen replay-mujoco`).
//!
//! [`MujocoDriver`] is a Python process (`MORPHOGEN_PYTHON` with pip `mujoco==4.0.1`) running
//! the driver script embedded here (`physics/src/mujoco_driver.py`; its protocol is in its
//! docstring): JSON lines on its stdin and stdout. [`MujocoSim`] forwards `reset`, `set_state`
//! and `step` to it and keeps a *mirror* of our own backend set to MuJoCo's state after every
//! step, so the derived quantities our tasks read (`xpos`, `xquat`, `com`, `energy`,
//! `contacts`) are computed by our kinematics from MuJoCo's `qpos`/`qvel`. A task built on a
//! `MujocoSim` therefore builds its observations, reward and termination with our task code
//! from MuJoCo's trajectory; the driver also sums the reward itself from MuJoCo's own
//! kinematics ([`MujocoDriver::episodes`]).
//!
//! The driver process is ended when the last handle to it is dropped.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex, MutexGuard};

use mjcf::Model;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::sim::{Backend, Contact, Energy, SimError, Simulator};

/// The driver script, run with `python -c`.
pub const DRIVER_SCRIPT: &str = include_str!("mujoco_driver.py");

/// What the driver needs to sum a task's reward itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriverTask {
    /// Index of the root body (MuJoCo numbers bodies as we do): its x velocity is the
    /// forward reward, its horizontal displacement the distance.
    pub root_body: usize,
    /// Physics steps per control step.
    pub frame_skip: usize,
    /// Seconds per control step.
    pub control_dt: f64,
    /// Alive bonus per control step.
    pub alive_bonus: f64,
    /// Weight of the mean squared action.
    pub ctrl_cost_weight: f64,
}

/// One episode as the driver measured it in MuJoCo.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct MujocoEpisode {
    /// Sum of the rewards, from MuJoCo's kinematics.
    #[serde(rename = "return")]
    pub episode_return: f64,
    /// Final horizontal distance of the root body from its start (m).
    pub distance: f64,
    /// Control steps.
    pub steps: usize,
}

/// A running driver process.
pub struct MujocoDriver {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    line: String,
    nq: usize,
    nv: usize,
}

fn external(what: impl std::fmt::Display) -> SimError {
    SimError::External(format!("MuJoCo driver: {what}"))
}

impl MujocoDriver {
    /// Starts `python` on the driver script and loads `model` (written as canonical MJCF) into
    /// MuJoCo; `task` says how the driver sums rewards.
    pub fn spawn(python: &Path, model: &Model, task: &DriverTask) -> Result<Self, SimError> {
        let mut child = Command::new(python)
            .arg("-c")
            .arg(DRIVER_SCRIPT)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| external(format!("cannot start {}: {e}", python.display())))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(external("no pipes to the driver process"));
        };
        let mut driver = MujocoDriver {
            child,
            stdin,
            stdout: BufReader::new(stdout),
            line: String::new(),
            nq: model.nq,
            nv: model.nv,
        };
        let mut load = serde_json::to_value(task).map_err(external)?;
        load["cmd"] = json!("load");
        load["xml"] = json!(mjcf::write(model));
        let reply = driver.request(&load)?;
        let dims = [&reply["nq"], &reply["nv"], &reply["nu"]].map(Value::as_u64);
        let ours = [model.nq, model.nv, model.nu].map(|n| Some(n as u64));
        if dims != ours {
            return Err(external(format!(
                "MuJoCo compiled the model with (nq, nv, nu) = {dims:?}, ours is {ours:?}"
            )));
        }
        Ok(driver)
    }

    /// Sends one request and reads its reply; an `{"error": ..}` reply is an error.
    fn request(&mut self, msg: &Value) -> Result<Value, SimError> {
        let text = serde_json::to_string(msg).map_err(external)?;
        writeln!(self.stdin, "{text}")
            .and_then(|_| self.stdin.flush())
            .map_err(|e| external(format!("the process is gone ({e})")))?;
        self.line.clear();
        let n = self
            .stdout
            .read_line(&mut self.line)
            .map_err(|e| external(format!("reading its reply: {e}")))?;
        if n == 0 {
            return Err(external("the process exited (see its error output above)"));
        }
        let reply: Value = serde_json::from_str(&self.line)
            .map_err(|e| external(format!("unreadable reply {:?}: {e}", self.line.trim())))?;
        match reply.get("error").and_then(Value::as_str) {
            Some(e) => Err(external(e)),
            None => Ok(reply),
        }
    }

    /// Every episode the driver has run, in order.
    pub fn episodes(&mut self) -> Result<Vec<MujocoEpisode>, SimError> {
        let reply = self.request(&json!({"cmd": "episodes"}))?;
        serde_json::from_value(reply["episodes"].clone()).map_err(external)
    }

    fn state(&self, reply: &Value) -> Result<(Vec<f64>, Vec<f64>, f64), SimError> {
        let vec = |key: &str, n: usize| -> Result<Vec<f64>, SimError> {
            let v: Vec<f64> = serde_json::from_value(reply[key].clone()).map_err(external)?;
            if v.len() != n {
                return Err(external(format!(
                    "{key} has {} entries, expected {n}",
                    v.len()
                )));
            }
            Ok(v)
        };
        let time = reply["time"].as_f64().ok_or_else(|| external("no time"))?;
        Ok((vec("qpos", self.nq)?, vec("qvel", self.nv)?, time))
    }
}

impl Drop for MujocoDriver {
    fn drop(&mut self) {
        let _ = writeln!(self.stdin, "{}", json!({"cmd": "quit"}));
        let _ = self.stdin.flush();
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            // it exits on `quit`; give it a moment, then make sure
            std::thread::sleep(std::time::Duration::from_millis(50));
            if !matches!(self.child.try_wait(), Ok(Some(_))) {
                let _ = self.child.kill();
            }
        }
        let _ = self.child.wait();
    }
}

/// A shared handle to one driver (the simulator steps it; the caller reads its episodes).
pub type SharedDriver = Arc<Mutex<MujocoDriver>>;

/// MuJoCo as a [`Simulator`]: the dynamics are MuJoCo's (through the driver); the derived
/// quantities come from `mirror` (our backend on the same model) set to MuJoCo's state.
/// `actuator_force` is not reported (zeros).
pub struct MujocoSim {
    driver: SharedDriver,
    mirror: Box<dyn Simulator>,
    time: f64,
    zeros: Vec<f64>,
    /// A driver failure in `reset` (which cannot return it), reported by the next call.
    pending: Option<SimError>,
}

impl MujocoSim {
    /// MuJoCo through `driver` (just loaded, so at `qpos0`), with `mirror` (a simulator of the
    /// same model) for the derived quantities.
    pub fn new(driver: SharedDriver, mut mirror: Box<dyn Simulator>) -> Self {
        mirror.reset();
        let nu = mirror.model().nu;
        MujocoSim {
            driver,
            mirror,
            time: 0.0,
            zeros: vec![0.0; nu],
            pending: None,
        }
    }

    fn lock(&self) -> Result<MutexGuard<'_, MujocoDriver>, SimError> {
        self.driver
            .lock()
            .map_err(|_| external("a thread panicked while using the driver"))
    }
}

impl Simulator for MujocoSim {
    fn model(&self) -> &Arc<Model> {
        self.mirror.model()
    }

    /// The mirror's backend (the one computing the derived quantities).
    fn backend(&self) -> Backend {
        self.mirror.backend()
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn qpos(&self) -> &[f64] {
        self.mirror.qpos()
    }

    fn qvel(&self) -> &[f64] {
        self.mirror.qvel()
    }

    fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SimError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        self.mirror.set_state(qpos, qvel)?;
        self.lock()?
            .request(&json!({"cmd": "set_state", "qpos": qpos, "qvel": qvel}))?;
        Ok(())
    }

    fn reset(&mut self) {
        self.mirror.reset();
        self.time = 0.0;
        let result = self
            .lock()
            .and_then(|mut d| d.request(&json!({"cmd": "reset"})));
        if let Err(e) = result {
            self.pending = Some(e);
        }
    }

    fn step(&mut self, ctrl: &[f64]) -> Result<(), SimError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        if ctrl.len() != self.zeros.len() {
            return Err(SimError::BadInput(format!(
                "ctrl has {} entries, the model has {} actuators",
                ctrl.len(),
                self.zeros.len()
            )));
        }
        let (qpos, qvel, time) = {
            let mut d = self.lock()?;
            let reply = d.request(&json!({"cmd": "step", "ctrl": ctrl}))?;
            d.state(&reply)?
        };
        self.time = time;
        self.mirror.set_state(&qpos, &qvel)
    }

    fn xpos(&self) -> &[[f64; 3]] {
        self.mirror.xpos()
    }

    fn xquat(&self) -> &[[f64; 4]] {
        self.mirror.xquat()
    }

    fn com(&self) -> [f64; 3] {
        self.mirror.com()
    }

    fn energy(&self) -> Energy {
        self.mirror.energy()
    }

    /// Our collider's contacts at MuJoCo's state.
    fn contacts(&self) -> &[Contact] {
        self.mirror.contacts()
    }

    fn actuator_force(&self) -> &[f64] {
        &self.zeros
    }
}
