//! Shared helpers of the articulated-backend tests: loading a MuJoCo reference rollout from
//! `tests/data/reference/`, building the articulated simulation from the XML inside it, and
//! replaying its controls.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use physics::articulated::{ArticulatedSim, LinearAlgebra};
use physics::{Backend, SimOptions, Simulator};
use serde_json::Value;

/// One reference file.
pub struct Reference {
    pub name: String,
    pub json: Value,
    pub xml: String,
    pub frame_skip: usize,
    pub dt: f64,
    pub ctrl: Vec<Vec<f64>>,
    pub qpos: Vec<Vec<f64>>,
    pub qvel: Vec<Vec<f64>>,
    pub energy: Vec<Vec<f64>>,
    pub com: Vec<Vec<f64>>,
    pub xpos: Vec<Vec<Vec<f64>>>,
    pub ncon: Vec<usize>,
    pub initial_qpos: Vec<f64>,
    pub initial_qvel: Vec<f64>,
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect()
}

fn vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// The repository's `tests/data/reference/` directory.
pub fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/data/reference")
}

/// Loads `tests/data/reference/<name>.json`.
pub fn load(name: &str) -> Reference {
    let path = reference_dir().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let json: Value = serde_json::from_str(&text).expect("reference JSON");
    let xpos = json["xpos"]
        .as_array()
        .expect("xpos")
        .iter()
        .map(rows)
        .collect();
    Reference {
        name: name.into(),
        xml: json["xml"].as_str().expect("xml").to_string(),
        frame_skip: json["frame_skip"].as_u64().expect("frame_skip") as usize,
        dt: json["opt"]["timestep"].as_f64().expect("timestep"),
        ctrl: rows(&json["ctrl"]),
        qpos: rows(&json["qpos"]),
        qvel: rows(&json["qvel"]),
        energy: rows(&json["energy"]),
        com: rows(&json["com"]),
        xpos,
        ncon: json["ncon"]
            .as_array()
            .expect("ncon")
            .iter()
            .map(|x| x.as_u64().expect("int") as usize)
            .collect(),
        initial_qpos: vec(&json["initial_qpos"]),
        initial_qvel: vec(&json["initial_qvel"]),
        json,
    }
}

impl Reference {
    /// The model compiled by our MJCF parser from the file's XML.
    pub fn model(&self) -> Arc<mjcf::Model> {
        Arc::new(
            mjcf::parse_str(&self.xml, reference_dir(), &self.name).expect("reference XML parses"),
        )
    }

    /// A fresh articulated simulation in the file's initial state, with the given linear
    /// algebra.
    pub fn sim_la(&self, la: LinearAlgebra) -> Box<dyn Simulator> {
        let mut sim = ArticulatedSim::new(self.model(), &SimOptions::default())
            .expect("articulated backend builds the reference model");
        sim.set_linear_algebra(la).expect("re-evaluates");
        sim.set_state(&self.initial_qpos, &self.initial_qvel)
            .expect("initial state");
        Box::new(sim)
    }

    /// A fresh articulated simulation in the file's initial state.
    pub fn sim(&self) -> Box<dyn Simulator> {
        let mut sim = physics::build(Backend::Articulated, self.model(), &SimOptions::default())
            .expect("articulated backend builds the reference model");
        sim.set_state(&self.initial_qpos, &self.initial_qvel)
            .expect("initial state");
        sim
    }

    /// Replays the stored controls; calls `visit(row, sim)` after every physics step (row 0 =
    /// initial state).
    pub fn replay(&self, sim: &mut dyn Simulator, mut visit: impl FnMut(usize, &dyn Simulator)) {
        visit(0, sim);
        let mut row = 0;
        for u in &self.ctrl {
            for _ in 0..self.frame_skip {
                sim.step(u)
                    .unwrap_or_else(|e| panic!("{}: step {row}: {e}", self.name));
                row += 1;
                visit(row, sim);
            }
        }
    }
}

/// Max |a − b| over two equal-length slices.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
