//! Shared helpers of the `rl` integration tests: real robots (the shipped hopper, and planar
//! trees of any size generated as MJCF text) on real tasks.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use physics::Backend;
use rl::{PpoConfig, RobotSetup};
use tasks::TaskKind;

/// The simulator backend the tests run on: the default one (`Backend::ALL[0]`), so learning,
/// transfer and determinism are tested on the physics every tool uses.
pub const BACKEND: Backend = Backend::Articulated;

/// Path of a file in the repository's `assets/robots/`.
pub fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("assets")
        .join("robots")
        .join(name)
}

/// The hopper task's starting robot.
pub fn hopper() -> RobotSetup {
    let model = mjcf::parse_file(asset("hopper.xml")).expect("assets/robots/hopper.xml loads");
    RobotSetup::builtin(TaskKind::Hopper, Arc::new(model), BACKEND)
}

/// A planar hopper-task robot with `n` bodies: a torso with a planar root and `legs` legs,
/// each a chain of hinged capsules (segments spread as evenly as possible), one motor per
/// hinge.
pub fn planar_tree_xml(n: usize, legs: usize) -> String {
    assert!(n >= 2 && legs >= 1 && legs < n);
    let segments = n - 1;
    let mut body = String::new();
    let mut counter = 0usize;
    let mut motors = String::new();
    for leg in 0..legs {
        let len = segments / legs + usize::from(leg < segments % legs);
        let dx = 0.08 * (leg as f64 - (legs as f64 - 1.0) / 2.0);
        let mut open = 0;
        for s in 0..len {
            counter += 1;
            let name = format!("b{counter}");
            let pos = if s == 0 {
                format!("{dx} 0 -0.2")
            } else {
                "0 0 -0.2".to_string()
            };
            body.push_str(&format!(
                "<body name=\"{name}\" pos=\"{pos}\"><joint name=\"{name}_j\" type=\"hinge\" \
                 axis=\"0 -1 0\" range=\"-1 1\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.2\" \
                 size=\"0.04\" friction=\"2 0.005 0.0001\"/>"
            ));
            motors.push_str(&format!("<motor joint=\"{name}_j\" gear=\"100\"/>"));
            open += 1;
        }
        for _ in 0..open {
            body.push_str("</body>");
        }
    }
    format!(
        r#"<mujoco model="tree{n}">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="1" condim="3" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1"/>
    <body name="torso" pos="0 0 1.5">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" ref="1.5" limited="false" armature="0" damping="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <geom type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05"/>
      {body}
    </body>
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>"#
    )
}

/// The hopper task on a generated planar tree.
pub fn planar_tree(n: usize, legs: usize) -> RobotSetup {
    let xml = planar_tree_xml(n, legs);
    let model = mjcf::parse_str(&xml, ".", &format!("<tree {n}>")).expect("generated robot loads");
    RobotSetup::builtin(TaskKind::Hopper, Arc::new(model), BACKEND)
}

/// A small, fast configuration for tests that only need a few iterations.
pub fn tiny_config() -> PpoConfig {
    PpoConfig {
        num_envs: 2,
        num_steps: 64,
        num_minibatches: 2,
        update_epochs: 2,
        hidden_size: 32,
        ..PpoConfig::default()
    }
}
