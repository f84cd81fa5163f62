//! What pictures and the viewer draw: a robot's bodies, geoms and joints, and one or more
//! poses of its bodies in the world. A [`Scene`] comes from a compiled model (the reference
//! pose, by forward kinematics over the body tree) or from a recorded rollout
//! ([`tasks::Trajectory`], one pose per control step).
//!
//! Body indices exclude the world body (model body `i` is scene body `i − 1`), as in the
//! trajectory format; world geoms (floor, terrain) have `body: None`.

use mjcf::{Model, math};
use tasks::Trajectory;
use tasks::trajectory::{BodyInfo, GeomInfo};

/// A 3-vector.
pub type V3 = [f64; 3];
/// A unit quaternion `[w, x, y, z]`.
pub type Q4 = [f64; 4];

/// A body of the robot.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneBody {
    /// Name (may be empty).
    pub name: String,
    /// Parent scene body, `None` for a body attached to the world.
    pub parent: Option<usize>,
}

/// A geom with its frame relative to its body (world geoms: relative to the world).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneGeom {
    /// Scene body, `None` for a world geom.
    pub body: Option<usize>,
    /// `plane`, `hfield`, `sphere`, `capsule`, `ellipsoid`, `cylinder` or `box`.
    #[serde(rename = "type")]
    pub kind: String,
    /// MuJoCo size triple.
    pub size: V3,
    /// Position in the body frame.
    pub pos: V3,
    /// Orientation in the body frame.
    pub quat: Q4,
    /// Colour.
    pub rgba: [f64; 4],
}

/// A joint (drawn as its anchor and axis).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneJoint {
    /// Name (may be empty).
    pub name: String,
    /// Scene body it moves.
    pub body: usize,
    /// `hinge`, `slide`, `ball` or `free`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Anchor in the body frame.
    pub pos: V3,
    /// Axis in the body frame.
    pub axis: V3,
    /// Whether a motor drives it.
    pub actuated: bool,
}

/// The world pose of every body at one instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Time (s).
    pub t: f64,
    /// Episode index (rollouts reset between episodes).
    pub episode: usize,
    /// Body positions.
    pub pos: Vec<V3>,
    /// Body orientations.
    pub quat: Vec<Q4>,
}

/// A drawable robot with its poses.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scene {
    /// Bodies (world excluded).
    pub bodies: Vec<SceneBody>,
    /// Geoms of the robot and of its world.
    pub geoms: Vec<SceneGeom>,
    /// Joints (empty for rollouts, whose format does not record them).
    pub joints: Vec<SceneJoint>,
    /// Poses: one for a design, one per recorded state for a rollout.
    pub poses: Vec<Pose>,
}

/// World poses of the model's bodies in the reference configuration (`qpos0`), world body
/// included at index 0: each body's frame composed with its parent's.
pub fn reference_pose(model: &Model) -> (Vec<V3>, Vec<Q4>) {
    let n = model.bodies.len();
    let mut pos = vec![[0.0; 3]; n];
    let mut quat = vec![[1.0, 0.0, 0.0, 0.0]; n];
    for i in 1..n {
        let b = &model.bodies[i];
        // the loader orders bodies parent-first; guard anyway against a bad index
        let p = if b.parent < i { b.parent } else { 0 };
        let off = math::rotate(&quat[p], &b.pos);
        pos[i] = [pos[p][0] + off[0], pos[p][1] + off[1], pos[p][2] + off[2]];
        quat[i] = math::mul_quat(&quat[p], &b.quat);
    }
    (pos, quat)
}

/// Colour of robot body `i` (a fixed palette, so limbs are told apart in every picture).
pub fn body_color(i: usize) -> [f64; 3] {
    const PALETTE: [[f64; 3]; 8] = [
        [0.85, 0.37, 0.01],
        [0.11, 0.47, 0.71],
        [0.17, 0.63, 0.17],
        [0.84, 0.15, 0.16],
        [0.58, 0.40, 0.74],
        [0.55, 0.34, 0.29],
        [0.89, 0.47, 0.76],
        [0.09, 0.75, 0.81],
    ];
    PALETTE[i % PALETTE.len()]
}

/// The scene's bodies and geoms of a trajectory's (or a model's) static geometry.
fn scene_geometry(bodies: &[BodyInfo], geoms: &[GeomInfo]) -> (Vec<SceneBody>, Vec<SceneGeom>) {
    let bodies = bodies
        .iter()
        .map(|b| SceneBody {
            name: b.name.clone(),
            parent: b.parent,
        })
        .collect();
    let geoms = geoms
        .iter()
        .map(|g| SceneGeom {
            body: g.body,
            kind: g.kind.clone(),
            size: g.size,
            pos: g.pos,
            quat: g.quat,
            rgba: g.rgba,
        })
        .collect();
    (bodies, geoms)
}

impl Scene {
    /// The model in its reference pose.
    pub fn from_model(model: &Model) -> Scene {
        let (pos, quat) = reference_pose(model);
        let (bodies, geoms) = tasks::trajectory::static_geometry(model);
        let (bodies, geoms) = scene_geometry(&bodies, &geoms);
        let joints = model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.body != 0)
            .map(|(k, j)| SceneJoint {
                name: j.name.clone(),
                body: j.body - 1,
                kind: j.kind.mjcf_name().to_string(),
                pos: j.pos,
                axis: j.axis,
                actuated: model.actuators.iter().any(|a| a.joint == k),
            })
            .collect();
        Scene {
            bodies,
            geoms,
            joints,
            poses: vec![Pose {
                t: 0.0,
                episode: 0,
                pos: pos[1..].to_vec(),
                quat: quat[1..].to_vec(),
            }],
        }
    }

    /// A recorded rollout: every state of every episode, at most `max_poses` of them (evenly
    /// thinned when there are more; the first and last state of each episode are kept).
    pub fn from_trajectory(traj: &Trajectory, max_poses: usize) -> Scene {
        let (bodies, geoms) = scene_geometry(&traj.bodies, &traj.geoms);
        let total: usize = traj.episodes.iter().map(|e| e.frames.len()).sum();
        let stride = total.div_ceil(max_poses.max(1)).max(1);
        let mut poses = Vec::new();
        for (e, ep) in traj.episodes.iter().enumerate() {
            let last = ep.frames.len().saturating_sub(1);
            for (k, f) in ep.frames.iter().enumerate() {
                if k % stride == 0 || k == last {
                    poses.push(Pose {
                        t: f.time,
                        episode: e,
                        pos: f.body_pos.clone(),
                        quat: f.body_quat.clone(),
                    });
                }
            }
        }
        Scene {
            bodies,
            geoms,
            joints: Vec::new(),
            poses,
        }
    }

    /// The world frame (position, orientation) of geom `g` in pose `p`.
    pub fn geom_frame(&self, g: &SceneGeom, p: &Pose) -> (V3, Q4) {
        match g.body.and_then(|b| Some((p.pos.get(b)?, p.quat.get(b)?))) {
            Some((bp, bq)) => {
                let off = math::rotate(bq, &g.pos);
                (
                    [bp[0] + off[0], bp[1] + off[1], bp[2] + off[2]],
                    math::mul_quat(bq, &g.quat),
                )
            }
            None => (g.pos, g.quat),
        }
    }

    /// The world anchor and axis of joint `j` in pose `p`.
    pub fn joint_frame(&self, j: &SceneJoint, p: &Pose) -> Option<(V3, V3)> {
        let bp = p.pos.get(j.body)?;
        let bq = p.quat.get(j.body)?;
        let off = math::rotate(bq, &j.pos);
        Some((
            [bp[0] + off[0], bp[1] + off[1], bp[2] + off[2]],
            math::rotate(bq, &j.axis),
        ))
    }

    /// Points on the surface of robot geom `g` in pose `p` (world frame), dense enough that
    /// the convex hull of their projection is the geom's silhouette to within a few percent.
    /// Planes and height fields give none.
    pub fn surface_points(&self, g: &SceneGeom, p: &Pose) -> Vec<V3> {
        let (c, q) = self.geom_frame(g, p);
        let local = local_surface(&g.kind, &g.size);
        local
            .iter()
            .map(|v| {
                let w = math::rotate(&q, v);
                [c[0] + w[0], c[1] + w[1], c[2] + w[2]]
            })
            .collect()
    }
}

/// Points per sphere: enough that silhouettes look round at picture sizes.
const SPHERE_SAMPLES: usize = 320;

/// Unit directions spread over the sphere (a Fibonacci lattice).
fn sphere_dirs(n: usize) -> Vec<V3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}

fn local_surface(kind: &str, size: &V3) -> Vec<V3> {
    match kind {
        "sphere" => sphere_dirs(SPHERE_SAMPLES)
            .into_iter()
            .map(|d| [d[0] * size[0], d[1] * size[0], d[2] * size[0]])
            .collect(),
        "ellipsoid" => sphere_dirs(SPHERE_SAMPLES)
            .into_iter()
            .map(|d| [d[0] * size[0], d[1] * size[1], d[2] * size[2]])
            .collect(),
        "capsule" => {
            let (r, h) = (size[0], size[1]);
            sphere_dirs(SPHERE_SAMPLES)
                .into_iter()
                .flat_map(|d| {
                    [
                        [d[0] * r, d[1] * r, d[2] * r + h],
                        [d[0] * r, d[1] * r, d[2] * r - h],
                    ]
                })
                .collect()
        }
        "cylinder" => {
            let (r, h) = (size[0], size[1]);
            (0..48)
                .flat_map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / 48.0;
                    [
                        [r * a.cos(), r * a.sin(), h],
                        [r * a.cos(), r * a.sin(), -h],
                    ]
                })
                .collect()
        }
        "box" => {
            let mut v = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        v.push([sx * size[0], sy * size[1], sz * size[2]]);
                    }
                }
            }
            v
        }
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHAIN: &str = r#"<mujoco><worldbody>
      <body name="a" pos="1 0 0"><joint name="j1" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.1"/>
        <body name="b" pos="1 0 0" euler="0 0 90"><joint name="j2" type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 1 0 0" size="0.1"/></body></body>
      </worldbody><actuator><motor joint="j1"/></actuator></mujoco>"#;

    #[test]
    fn reference_pose_composes_frames() {
        let m = mjcf::parse_str(CHAIN, ".", "chain").unwrap();
        let s = Scene::from_model(&m);
        assert_eq!(s.bodies.len(), 2);
        assert_eq!(s.bodies[1].parent, Some(0));
        let p = &s.poses[0];
        assert!((p.pos[1][0] - 2.0).abs() < 1e-12, "{:?}", p.pos);
        // b is turned 90° about z: its capsule along local x points along world y
        let pts = s.surface_points(&s.geoms[1], p);
        let ymax = pts.iter().map(|v| v[1]).fold(f64::MIN, f64::max);
        assert!((ymax - 1.1).abs() < 3e-3, "ymax {ymax}");
        let (anchor, axis) = s.joint_frame(&s.joints[1], p).unwrap();
        assert!((anchor[0] - 2.0).abs() < 1e-12);
        assert!((axis[0] + 1.0).abs() < 1e-9, "axis {axis:?}");
        assert!(s.joints[0].actuated && !s.joints[1].actuated);
    }
}
