//! Simulation of MJCF robots behind one backend-neutral interface.
//!
//! Data flows one way: an immutable [`mjcf::Model`] goes in, a [`Simulator`] (the mutable
//! state) comes out. Two backends: [`articulated`] (ours, the default) and `rapier` (rapier3d
//! multibodies, behind the default-on cargo feature `rapier`). [`crosscheck`] replays MuJoCo
//! reference rollouts through either; [`bench`](mod@bench) measures throughput. The locomotion tasks built
//! on top live in the `tasks` crate.
//!
//! A ball of radius 0.1 m dropped from 1 m onto the floor, simulated for one second:
//!
//! ```
//! use std::sync::Arc;
//! use physics::{Backend, Simulator};
//!
//! let xml = r#"<mujoco><worldbody>
//!   <geom type="plane" size="5 5 0.1"/>
//!   <body name="ball" pos="0 0 1"><freejoint/><geom type="sphere" size="0.1"/></body>
//! </worldbody></mujoco>"#;
//! let model = Arc::new(mjcf::parse_str(xml, ".", "ball.xml")?);
//! let mut sim = physics::build(Backend::Articulated, model, &Default::default())?;
//! while sim.time() < 1.0 {
//!     sim.step(&[])?; // no actuators: an empty control vector
//! }
//! let z = sim.xpos()[1][2]; // body 1 is the ball (0 is the world)
//! assert!((z - 0.1).abs() < 0.005, "the ball rests on the floor: z = {z}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod articulated;
pub mod bench;
pub mod crosscheck;
pub mod mujoco;
#[cfg(feature = "rapier")]
pub mod rapier;
pub mod sim;

pub use sim::{Backend, Contact, Energy, SimError, SimOptions, Simulator, build};
