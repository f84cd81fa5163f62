//! Rollout statistics: what one scored episode of a design looked like (how long it stayed
//! up, which joints sat at their limits, which motors saturated, how far it drifted sideways,
//! which bodies touched the ground). The built-in critic reads these; the LLM critic gets
//! them as text.

use mjcf::JointKind;
use physics::SimError;
use tasks::{Observation, Task};

/// Per-joint statistic.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointStat {
    /// Joint name.
    pub name: String,
    /// Body the joint moves.
    pub body: String,
    /// Fraction of control steps spent within 2 % of the range width of a limit.
    pub at_limit: f64,
}

/// Per-actuator statistic.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorStat {
    /// Actuator name (or its joint's name when unnamed).
    pub name: String,
    /// Joint it drives.
    pub joint: String,
    /// Fraction of control steps with the command at (≥ 98 % of) its control bound.
    pub saturated: f64,
}

/// Per-body ground contact.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactStat {
    /// Body name.
    pub body: String,
    /// Fraction of control steps in which the body touched a world geom (the ground).
    pub share: f64,
}

/// Statistics of one rollout.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RolloutStats {
    /// Control steps survived.
    pub steps: usize,
    /// Control steps allowed.
    pub horizon: usize,
    /// Whether the episode ended by termination (fell, flipped) before the horizon.
    pub terminated: bool,
    /// Episode return.
    pub episode_return: f64,
    /// Distance of the root from its start in the ground plane (m).
    pub distance: f64,
    /// Displacement along +x (m).
    pub forward: f64,
    /// Displacement along y (m), signed.
    pub lateral: f64,
    /// Per-joint limit statistics (hinge and slide joints with limits only).
    pub joints: Vec<JointStat>,
    /// Per-actuator saturation.
    pub actuators: Vec<ActuatorStat>,
    /// Per-body ground contact (bodies that never touched the ground included, share 0).
    pub contacts: Vec<ContactStat>,
}

impl RolloutStats {
    /// A compact multi-line text (for prompts and logs).
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "survived {}/{} steps{}; distance {:.3} m (forward {:.3} m, lateral {:.3} m); return {:.1}\n",
            self.steps,
            self.horizon,
            if self.terminated {
                " (terminated early)"
            } else {
                ""
            },
            self.distance,
            self.forward,
            self.lateral,
            self.episode_return
        );
        for j in &self.joints {
            s.push_str(&format!(
                "joint {} ({}): at limit {:.0}% of steps\n",
                j.name,
                j.body,
                100.0 * j.at_limit
            ));
        }
        for a in &self.actuators {
            s.push_str(&format!(
                "motor {} on {}: saturated {:.0}% of steps\n",
                a.name,
                a.joint,
                100.0 * a.saturated
            ));
        }
        for c in &self.contacts {
            s.push_str(&format!(
                "body {}: ground contact {:.0}% of steps\n",
                c.body,
                100.0 * c.share
            ));
        }
        s
    }
}

/// Runs one episode of `task` with the deterministic controller `act` (observation → action)
/// and records its statistics. The episode starts with `task.reset(seed)` and stops at
/// termination, truncation or `max_steps`.
pub fn collect(
    task: &mut dyn Task,
    act: &mut dyn FnMut(&Observation) -> Vec<f32>,
    seed: u64,
    max_steps: usize,
) -> Result<RolloutStats, SimError> {
    task.reset(seed)?;
    let model = task.sim().model().clone();
    let joints: Vec<usize> = (0..model.joints.len())
        .filter(|&j| {
            let jt = &model.joints[j];
            matches!(jt.kind, JointKind::Hinge | JointKind::Slide) && jt.limited
        })
        .collect();
    let mut at_limit = vec![0usize; joints.len()];
    let mut saturated = vec![0usize; model.actuators.len()];
    let mut contact = vec![0usize; model.nbody()];
    let start = task.sim().xpos().get(1).copied().unwrap_or([0.0; 3]);
    let mut out = RolloutStats {
        horizon: max_steps.min(task.spec().horizon),
        ..RolloutStats::default()
    };
    while out.steps < out.horizon {
        let action = act(task.observation());
        for (i, a) in model.actuators.iter().enumerate() {
            let u = f64::from(action.get(i).copied().unwrap_or(0.0));
            let bound = if a.ctrllimited {
                if u >= 0.0 {
                    a.ctrlrange[1]
                } else {
                    a.ctrlrange[0]
                }
            } else {
                f64::INFINITY
            };
            if bound.is_finite() && bound != 0.0 && u / bound >= 0.98 {
                saturated[i] += 1;
            }
        }
        let tr = task.step(&action)?;
        out.steps += 1;
        out.episode_return += tr.reward;
        let sim = task.sim();
        let qpos = sim.qpos();
        for (k, &j) in joints.iter().enumerate() {
            let jt = &model.joints[j];
            let q = qpos[jt.qpos_adr];
            let w = (jt.range[1] - jt.range[0]).abs() * 0.02;
            if q <= jt.range[0] + w || q >= jt.range[1] - w {
                at_limit[k] += 1;
            }
        }
        let mut touched = vec![false; model.nbody()];
        for c in sim.contacts() {
            let b1 = model.geoms.get(c.geom1).map_or(0, |g| g.body);
            let b2 = model.geoms.get(c.geom2).map_or(0, |g| g.body);
            if b1 == 0 && b2 != 0 {
                touched[b2] = true;
            } else if b2 == 0 && b1 != 0 {
                touched[b1] = true;
            }
        }
        for (b, t) in touched.iter().enumerate() {
            if *t {
                contact[b] += 1;
            }
        }
        let end = sim.xpos().get(1).copied().unwrap_or(start);
        out.forward = end[0] - start[0];
        out.lateral = end[1] - start[1];
        out.distance = tr.info.distance;
        if tr.terminated {
            out.terminated = true;
            break;
        }
        if tr.truncated {
            break;
        }
    }
    let n = out.steps.max(1) as f64;
    out.joints = joints
        .iter()
        .zip(&at_limit)
        .map(|(&j, &c)| JointStat {
            name: model.joints[j].name.clone(),
            body: model.bodies[model.joints[j].body].name.clone(),
            at_limit: c as f64 / n,
        })
        .collect();
    out.actuators = model
        .actuators
        .iter()
        .zip(&saturated)
        .map(|(a, &c)| {
            let joint = model
                .joints
                .get(a.joint)
                .map(|j| j.name.clone())
                .unwrap_or_default();
            ActuatorStat {
                name: if a.name.is_empty() {
                    joint.clone()
                } else {
                    a.name.clone()
                },
                joint,
                saturated: c as f64 / n,
            }
        })
        .collect();
    out.contacts = (1..model.nbody())
        .map(|b| ContactStat {
            body: model.bodies[b].name.clone(),
            share: contact[b] as f64 / n,
        })
        .collect();
    Ok(out)
}
