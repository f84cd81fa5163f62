//! Backend-neutral physics throughput: physics steps and env steps per second of one thread.
//!
//! The control pattern matches `benches/mujoco_speed.py` (which runs real MuJoCo on the same
//! XML in the same session): one uniform random control in each actuator's ctrlrange per env
//! step (`[-1, 1]` for unlimited actuators), held for `frame_skip` physics steps; the
//! simulation is reset every [`BenchOptions::episode`] env steps. A [`SimError`] (an unstable
//! state) resets the simulation too and is counted in [`RobotResult::resets_after_error`].
//!
//! Time is the calling thread's CPU time (`/proc/thread-self/stat`, 10 ms ticks, so a
//! measurement of ≥ 1 s is good to 1 %), falling back to wall-clock time elsewhere.

use std::sync::Arc;
use std::time::Instant;

use mjcf::Model;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::sim::{Backend, SimError, SimOptions};

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The robot's XML did not load.
    #[error("robot `{name}` does not load: {message}")]
    Mjcf {
        /// Robot name.
        name: String,
        /// The parser's message.
        message: String,
    },
    /// The backend cannot build the robot.
    #[error("robot `{name}` cannot be simulated")]
    Sim {
        /// Robot name.
        name: String,
        /// The simulator's error.
        source: SimError,
    },
}

/// Benchmark settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchOptions {
    /// CPU seconds to measure per robot (default: 2).
    pub seconds: f64,
    /// Physics steps per env step (default: 4, the tasks' frame skip).
    pub frame_skip: usize,
    /// Env steps per episode before a reset (default: 1000).
    pub episode: usize,
    /// Seed of the random controls (default: 0).
    pub seed: u64,
    /// Simulator options (default: [`SimOptions::default`]).
    pub sim: SimOptions,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            seconds: 2.0,
            frame_skip: 4,
            episode: 1000,
            seed: 0,
            sim: SimOptions::default(),
        }
    }
}

/// A robot to benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Name used in reports.
    pub name: String,
    /// MJCF text.
    pub xml: String,
}

/// The measurement of one robot.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotResult {
    /// Robot name.
    pub name: String,
    /// Bodies, world excluded.
    pub bodies: usize,
    /// Degrees of freedom (nv).
    pub dofs: usize,
    /// Physics steps per second of CPU time.
    pub physics_steps_per_s: f64,
    /// Env steps (`frame_skip` physics steps each) per second.
    pub env_steps_per_s: f64,
    /// Physics steps per env step.
    pub frame_skip: usize,
    /// Model time step (s).
    pub timestep: f64,
    /// Physics steps measured.
    pub physics_steps: u64,
    /// Seconds measured.
    pub seconds: f64,
    /// Whether `seconds` is thread CPU time (true) or wall-clock time.
    pub cpu_time: bool,
    /// Resets forced by a simulation error (instability) during the measurement.
    pub resets_after_error: u64,
}

/// A whole benchmark run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchReport {
    /// Backend name.
    pub backend: String,
    /// One entry per robot.
    pub robots: Vec<RobotResult>,
}

/// The built-in robots: gym-geometry hopper, ant and swimmer (from `assets/seeds/`) and
/// generated trees of 4, 9, 15 and 30 bodies ([`tree_xml`]).
pub fn builtin_robots() -> Vec<Robot> {
    let mut v = vec![
        Robot {
            name: "hopper".into(),
            xml: include_str!("../../assets/seeds/hopper/gym_hopper.xml").into(),
        },
        Robot {
            name: "ant".into(),
            xml: include_str!("../../assets/seeds/ant/gym_ant.xml").into(),
        },
        Robot {
            name: "swimmer".into(),
            xml: include_str!("../../assets/seeds/swimmer/swimmer3.xml").into(),
        },
    ];
    for n in TREE_SIZES {
        v.push(Robot {
            name: format!("tree{n}"),
            xml: tree_xml(n),
        });
    }
    v
}

/// Body counts of the generated trees.
pub const TREE_SIZES: [usize; 4] = [4, 9, 15, 30];

/// An evolved-style robot of `n_bodies` bodies (at least 1) as MJCF: a free sphere torso with
/// four horizontal limbs (round-robin, so limb lengths differ by at most one segment); each
/// segment is a capsule (r 0.04 m, 0.2 m, density 1000) on a hinge whose axis alternates
/// between vertical (yaw) and horizontal-across-the-limb (pitch), range ±60°, armature 0.1,
/// damping 0.5, one motor of gear 20 per hinge. RK4 at 0.01 s, like the ant task.
pub fn tree_xml(n_bodies: usize) -> String {
    let segments = n_bodies.max(1) - 1;
    let limbs = 4usize;
    let mut counts = vec![0usize; limbs];
    for s in 0..segments {
        counts[s % limbs] += 1;
    }
    let mut body = String::new();
    let mut motors = String::new();
    for (l, &count) in counts.iter().enumerate() {
        if count == 0 {
            continue;
        }
        let a = std::f64::consts::FRAC_PI_4 + l as f64 * std::f64::consts::FRAC_PI_2;
        let (c, s) = (a.cos(), a.sin());
        let (dx, dy) = (0.2 * c, 0.2 * s);
        let mut close = String::new();
        for k in 0..count {
            let pos = if k == 0 {
                format!("{:.6} {:.6} 0", 0.12 * c, 0.12 * s)
            } else {
                format!("{dx:.6} {dy:.6} 0")
            };
            let axis = if k % 2 == 0 {
                "0 0 1".to_string()
            } else {
                format!("{:.6} {:.6} 0", -s, c)
            };
            let name = format!("l{l}s{k}");
            let indent = "  ".repeat(k + 3);
            body += &format!(
                "{indent}<body name=\"{name}\" pos=\"{pos}\">\n{indent}  <joint name=\"{name}_j\" axis=\"{axis}\"/>\n{indent}  <geom name=\"{name}_g\" fromto=\"0 0 0 {dx:.6} {dy:.6} 0\"/>\n"
            );
            close = format!("{indent}</body>\n") + &close;
            motors += &format!("    <motor name=\"{name}_m\" joint=\"{name}_j\"/>\n");
        }
        body += &close;
    }
    format!(
        r#"<mujoco model="tree{n_bodies}">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint type="hinge" limited="true" range="-60 60" armature="0.1" damping="0.5"/>
    <geom type="capsule" size="0.04" density="1000" friction="1 0.5 0.5" contype="1" conaffinity="0"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="20"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="40 40 0.1" conaffinity="1"/>
    <body name="torso" pos="0 0 0.25">
      <joint name="root" type="free" limited="false" armature="0" damping="0"/>
      <geom name="torso_geom" type="sphere" size="0.1"/>
{body}    </body>
  </worldbody>
  <actuator>
{motors}  </actuator>
</mujoco>
"#
    )
}

/// CPU time of the calling thread (s), if the platform exposes it.
fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // USER_HZ is 100 on every Linux configuration in practice.
    Some((utime + stime) / 100.0)
}

/// A clock that reports thread CPU time where available.
struct Clock {
    cpu0: Option<f64>,
    wall0: Instant,
}

impl Clock {
    fn start() -> Self {
        Clock {
            cpu0: thread_cpu_seconds(),
            wall0: Instant::now(),
        }
    }

    /// (elapsed seconds, is CPU time).
    fn elapsed(&self) -> (f64, bool) {
        match (self.cpu0, thread_cpu_seconds()) {
            (Some(a), Some(b)) => (b - a, true),
            _ => (self.wall0.elapsed().as_secs_f64(), false),
        }
    }
}

/// Parses a robot.
pub fn load(robot: &Robot) -> Result<Model, BenchError> {
    mjcf::parse_str(&robot.xml, ".", &robot.name).map_err(|e| BenchError::Mjcf {
        name: robot.name.clone(),
        message: e.to_string(),
    })
}

/// Random controls in each actuator's range, one row per env step.
pub fn random_controls(model: &Model, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            model
                .actuators
                .iter()
                .map(|a| {
                    let (lo, hi) = if a.ctrllimited && a.ctrlrange[0] < a.ctrlrange[1] {
                        (a.ctrlrange[0], a.ctrlrange[1])
                    } else {
                        (-1.0, 1.0)
                    };
                    lo + (hi - lo) * rng.random::<f64>()
                })
                .collect()
        })
        .collect()
}

/// Measures one robot on one backend.
pub fn run_robot(
    backend: Backend,
    robot: &Robot,
    options: &BenchOptions,
) -> Result<RobotResult, BenchError> {
    let model = Arc::new(load(robot)?);
    let sim_err = |source| BenchError::Sim {
        name: robot.name.clone(),
        source,
    };
    let mut sim = crate::sim::build(backend, model.clone(), &options.sim).map_err(sim_err)?;
    let fs = options.frame_skip.max(1);
    let episode = options.episode.max(1);
    // A pool of controls reused cyclically keeps the RNG out of the timed loop.
    let ctrl = random_controls(&model, episode, options.seed);
    let mut physics_steps: u64 = 0;
    let mut resets: u64 = 0;
    let mut k = 0usize;
    let clock = Clock::start();
    let (mut elapsed, mut cpu) = (0.0, false);
    while elapsed < options.seconds || physics_steps == 0 {
        // Check the clock once per 50 env steps (reading it costs a syscall).
        for _ in 0..50 {
            if k == episode {
                sim.reset();
                k = 0;
            }
            let row = &ctrl[k];
            for _ in 0..fs {
                if sim.step(row).is_err() {
                    sim.reset();
                    resets += 1;
                    k = 0;
                    break;
                }
                physics_steps += 1;
            }
            k += 1;
        }
        (elapsed, cpu) = clock.elapsed();
    }
    let seconds = elapsed.max(1e-9);
    Ok(RobotResult {
        name: robot.name.clone(),
        bodies: model.bodies.len().saturating_sub(1),
        dofs: model.nv,
        physics_steps_per_s: physics_steps as f64 / seconds,
        env_steps_per_s: physics_steps as f64 / fs as f64 / seconds,
        frame_skip: fs,
        timestep: model.option.timestep,
        physics_steps,
        seconds,
        cpu_time: cpu,
        resets_after_error: resets,
    })
}

/// Measures every robot on one backend.
pub fn run(
    backend: Backend,
    robots: &[Robot],
    options: &BenchOptions,
) -> Result<BenchReport, BenchError> {
    let robots = robots
        .iter()
        .map(|r| run_robot(backend, r, options))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(BenchReport {
        backend: backend.name().to_string(),
        robots,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_trees_have_the_requested_body_counts() {
        for n in [1, 2, 4, 9, 15, 30] {
            let m = match mjcf::parse_str(&tree_xml(n), ".", "tree") {
                Ok(m) => m,
                Err(e) => panic!("tree{n}: {e}"),
            };
            assert_eq!(m.bodies.len() - 1, n);
            assert_eq!(m.nv, 6 + (n - 1));
            assert_eq!(m.nu, n - 1);
        }
    }

    #[test]
    fn builtin_robots_load() {
        for r in builtin_robots() {
            assert!(load(&r).is_ok(), "{}", r.name);
        }
    }

    #[test]
    fn controls_are_seeded_and_in_range() {
        let m = load(&builtin_robots()[0]).unwrap();
        let a = random_controls(&m, 10, 3);
        assert_eq!(a, random_controls(&m, 10, 3));
        assert_ne!(a, random_controls(&m, 10, 4));
        assert!(a.iter().flatten().all(|c| (-1.0..=1.0).contains(c)));
    }

    #[test]
    fn thread_cpu_time_advances() {
        let c = Clock::start();
        let mut x = 0u64;
        while c.elapsed().0 < 0.02 {
            x = x.wrapping_add(1);
        }
        assert!(x > 0);
    }
}
