//! Cross-check of a simulator backend against a MuJoCo reference rollout.
//!
//! A reference file (format: `tests/data/reference/README.md`, written by
//! `tools/mujoco_ref.py`) holds the MJCF text, the initial state, the controls per env step and
//! MuJoCo's state after every physics step. [`run`] builds our simulation from the XML inside
//! the file (via [`mjcf::parse_str`]), sets the stored initial state, replays the stored
//! controls with the stored frame skip and compares. The comparison never names a backend
//! type: any [`Simulator`] can be checked, and the pass/fail limits come from
//! [`TOLERANCES`], a table keyed by scenario kind and backend.

use std::path::Path;
use std::sync::Arc;

use mjcf::Model;
use serde::{Deserialize, Serialize};

use crate::sim::{Backend, Contact, SimError, SimOptions, Simulator};

/// Why a cross-check could not run (as opposed to running and failing a tolerance).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CrosscheckError {
    /// The reference file could not be read.
    #[error("cannot read reference file {path}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The reference file is not valid JSON in the expected layout.
    #[error("reference file {path} is not in the reference format")]
    Json {
        /// The path (or a label).
        path: String,
        /// The cause.
        source: serde_json::Error,
    },
    /// The reference's arrays do not fit together.
    #[error("reference `{scenario}` is inconsistent: {what}")]
    Format {
        /// Scenario name.
        scenario: String,
        /// What does not fit.
        what: String,
    },
    /// The XML inside the reference did not parse.
    #[error("the MJCF in reference `{scenario}` does not load: {message}")]
    Mjcf {
        /// Scenario name.
        scenario: String,
        /// The parser's message.
        message: String,
    },
    /// The simulation could not be built or became unstable.
    #[error("simulation of `{scenario}` failed")]
    Sim {
        /// Scenario name.
        scenario: String,
        /// The simulator's error.
        source: SimError,
    },
}

/// The compiled model quantities stored in a reference file (the subset we compare).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct ReferenceModel {
    /// Number of position coordinates.
    pub nq: usize,
    /// Number of DoFs.
    pub nv: usize,
    /// Number of actuators.
    pub nu: usize,
    /// Number of bodies (world included).
    pub nbody: usize,
    /// Body names (world first).
    pub body_names: Vec<String>,
    /// Body masses (kg).
    pub body_mass: Vec<f64>,
    /// Principal inertias (kg·m²).
    pub body_inertia_principal: Vec<[f64; 3]>,
    /// Sum of the body masses (kg).
    pub total_mass: f64,
}

/// Compiled `mjOption` values stored in the reference (the subset we report).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct ReferenceOption {
    /// Time step (s).
    pub timestep: f64,
    /// MuJoCo integrator name, e.g. `mjINT_RK4`.
    pub integrator: String,
    /// Fluid density (kg/m³).
    pub density: f64,
    /// Fluid viscosity (Pa·s).
    pub viscosity: f64,
}

/// One reference rollout.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct Reference {
    /// Scenario name, e.g. `c_hopper_zero`.
    pub scenario: String,
    /// What the scenario does.
    pub description: String,
    /// MuJoCo version that produced it.
    pub mujoco_version: String,
    /// The MJCF text.
    pub xml: String,
    /// Compiled options.
    pub opt: ReferenceOption,
    /// Compiled model quantities.
    pub model: ReferenceModel,
    /// Physics steps per env step (controls are held this long).
    pub frame_skip: usize,
    /// Initial qpos.
    pub initial_qpos: Vec<f64>,
    /// Initial qvel.
    pub initial_qvel: Vec<f64>,
    /// Controls, one row per env step.
    pub ctrl: Vec<Vec<f64>>,
    /// Time of each recorded row (row 0 = initial state) (s).
    pub time: Vec<f64>,
    /// qpos per row.
    pub qpos: Vec<Vec<f64>>,
    /// qvel per row.
    pub qvel: Vec<Vec<f64>>,
    /// Body origins per row, world body excluded.
    pub xpos: Vec<Vec<[f64; 3]>>,
    /// Whole-robot centre of mass per row.
    pub com: Vec<[f64; 3]>,
    /// `[potential, kinetic]` per row (J).
    pub energy: Vec<[f64; 2]>,
    /// Active contacts per row.
    pub ncon: Vec<usize>,
    /// MuJoCo's own comparison window (from its perturbation spread), if the file has one.
    #[serde(default)]
    pub window: Option<Window>,
    /// Every active MuJoCo contact per row, if the file records them.
    #[serde(default)]
    pub contacts: Option<Vec<Vec<RefContact>>>,
    /// Significant digits of the stored trajectory (8 when absent).
    #[serde(default)]
    pub significant_digits: Option<u32>,
}

/// How long MuJoCo's trajectory stays reproducible: the generator reruns the scenario with
/// every initial qvel raised and lowered by `perturbation` and records when the runs first
/// differ by more than `threshold` in a qpos or qvel entry. Pointwise checks stop there.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct Window {
    /// The qvel perturbation (rad/s or m/s).
    pub perturbation: f64,
    /// The spread that ends the window.
    pub threshold: f64,
    /// The last row inside the window.
    pub rows: usize,
    /// The time of that row (s).
    pub seconds: f64,
    /// Per joint tree (a child of the world with its subtree), its own window on its own
    /// coordinates; empty for a single tree.
    #[serde(default)]
    pub trees: Vec<TreeWindow>,
}

/// The window of one joint tree.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct TreeWindow {
    /// Name of the tree's root body.
    pub body: String,
    /// The last row inside its window.
    pub rows: usize,
    /// The time of that row (s).
    pub seconds: f64,
}

/// One MuJoCo contact, stored as `[geom1, geom2, dist, px, py, pz, nx, ny, nz]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(from = "[f64; 9]", into = "[f64; 9]")]
pub struct RefContact {
    /// First geom.
    pub geom1: usize,
    /// Second geom.
    pub geom2: usize,
    /// Signed distance (negative = penetration) (m).
    pub dist: f64,
    /// Contact point, world frame (m).
    pub pos: [f64; 3],
    /// Normal from geom1 to geom2.
    pub normal: [f64; 3],
}

impl From<[f64; 9]> for RefContact {
    fn from(a: [f64; 9]) -> Self {
        RefContact {
            geom1: a[0] as usize,
            geom2: a[1] as usize,
            dist: a[2],
            pos: [a[3], a[4], a[5]],
            normal: [a[6], a[7], a[8]],
        }
    }
}

impl From<RefContact> for [f64; 9] {
    fn from(c: RefContact) -> Self {
        let (p, n) = (c.pos, c.normal);
        [
            c.geom1 as f64,
            c.geom2 as f64,
            c.dist,
            p[0],
            p[1],
            p[2],
            n[0],
            n[1],
            n[2],
        ]
    }
}

impl Reference {
    /// Reads a reference file.
    pub fn load(path: impl AsRef<Path>) -> Result<Reference, CrosscheckError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| CrosscheckError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Reference::parse(&text, &path.display().to_string())
    }

    /// Parses reference JSON text; `label` names it in errors.
    pub fn parse(text: &str, label: &str) -> Result<Reference, CrosscheckError> {
        let r: Reference = serde_json::from_str(text).map_err(|source| CrosscheckError::Json {
            path: label.to_string(),
            source,
        })?;
        r.validate()?;
        Ok(r)
    }

    fn validate(&self) -> Result<(), CrosscheckError> {
        let bad = |what: String| CrosscheckError::Format {
            scenario: self.scenario.clone(),
            what,
        };
        let rows = self.ctrl.len() * self.frame_skip + 1;
        if self.frame_skip == 0 {
            return Err(bad("frame_skip is 0".into()));
        }
        for (name, len) in [
            ("time", self.time.len()),
            ("qpos", self.qpos.len()),
            ("qvel", self.qvel.len()),
            ("xpos", self.xpos.len()),
            ("com", self.com.len()),
            ("energy", self.energy.len()),
            ("ncon", self.ncon.len()),
        ] {
            if len != rows {
                return Err(bad(format!(
                    "{name} has {len} rows but {} env steps × frame skip {} + 1 = {rows}",
                    self.ctrl.len(),
                    self.frame_skip
                )));
            }
        }
        if self.initial_qpos.len() != self.model.nq || self.initial_qvel.len() != self.model.nv {
            return Err(bad("initial state does not match nq/nv".into()));
        }
        if let Some(i) = self.qpos.iter().position(|q| q.len() != self.model.nq) {
            return Err(bad(format!("qpos row {i} has the wrong length")));
        }
        if let Some(i) = self.qvel.iter().position(|v| v.len() != self.model.nv) {
            return Err(bad(format!("qvel row {i} has the wrong length")));
        }
        if let Some(w) = &self.window {
            let last = w.trees.iter().map(|t| t.rows).chain([w.rows]).max();
            if last.is_some_and(|r| r >= rows) {
                return Err(bad(format!(
                    "the window ends past the last row {}",
                    rows - 1
                )));
            }
        }
        if let Some(c) = &self.contacts
            && c.len() != rows
        {
            return Err(bad(format!(
                "contacts has {} rows, expected {rows}",
                c.len()
            )));
        }
        if let Some(i) = self.ctrl.iter().position(|c| c.len() != self.model.nu) {
            return Err(bad(format!("ctrl row {i} has the wrong length")));
        }
        if self.model.body_mass.len() != self.model.nbody
            || self.model.body_inertia_principal.len() != self.model.nbody
        {
            return Err(bad(
                "body_mass / body_inertia_principal do not match nbody".into()
            ));
        }
        Ok(())
    }

    /// Parses the MJCF inside the reference.
    pub fn build_model(&self) -> Result<Model, CrosscheckError> {
        mjcf::parse_str(&self.xml, ".", &format!("<reference {}>", self.scenario)).map_err(|e| {
            CrosscheckError::Mjcf {
                scenario: self.scenario.clone(),
                message: e.to_string(),
            }
        })
    }

    /// The kind of scenario, from its content.
    pub fn kind(&self) -> ScenarioKind {
        let ctrl_zero = self.ctrl.iter().all(|row| row.iter().all(|c| *c == 0.0));
        let contacts = self.ncon.iter().any(|&n| n > 0);
        if self.opt.density > 0.0 || self.opt.viscosity > 0.0 {
            ScenarioKind::Fluid
        } else if !contacts {
            ScenarioKind::ContactFree
        } else if ctrl_zero {
            ScenarioKind::Drop
        } else {
            ScenarioKind::DrivenContact
        }
    }
}

/// What a scenario exercises, which decides what is compared and how tightly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// No contacts, no fluid (the hinge chains): compared pointwise over the whole run.
    ContactFree,
    /// Fluid forces, no contacts (the swimmer): compared by x displacement.
    Fluid,
    /// A robot dropped with zero control (hopper, ant): first contact and resting height.
    Drop,
    /// Contacts under control (chaotic): first contact, and pointwise inside MuJoCo's
    /// comparison window ([`Window`]).
    DrivenContact,
}

impl ScenarioKind {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::ContactFree => "contact_free",
            ScenarioKind::Fluid => "fluid",
            ScenarioKind::Drop => "drop",
            ScenarioKind::DrivenContact => "driven_contact",
        }
    }
}

/// Pass/fail limits for one (scenario kind, backend). `None` = not checked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// Relative error of body masses and principal inertias.
    pub model_rel: f64,
    /// max |Δqpos| over the first second (rad or m).
    pub qpos_first_1s: Option<f64>,
    /// max |Δqpos| over the whole run.
    pub qpos_all: Option<f64>,
    /// Relative error of the x displacement (`qpos[0]`) over the run.
    pub x_displacement_rel: Option<f64>,
    /// |Δ first-contact time| (s).
    pub first_contact: Option<f64>,
    /// |Δ final torso (body 1) height| (m).
    pub rest_height: Option<f64>,
    /// max |Δqpos| and max |Δqvel| inside MuJoCo's comparison window ([`Window`]), for a
    /// reference stored with 8 significant digits and for one with 12 or more.
    pub state_window: Option<[f64; 2]>,
    /// (row, geom pair) instances inside the window whose contact count differs from MuJoCo's.
    pub contact_count: Option<f64>,
    /// max distance between a contact point and MuJoCo's (m), inside the window.
    pub contact_pos: Option<f64>,
    /// max |Δ contact distance| against MuJoCo's (m), inside the window.
    pub contact_depth: Option<f64>,
}

/// Only the model quantities are checked.
const MODEL_ONLY: Tolerance = Tolerance {
    model_rel: 1e-6,
    qpos_first_1s: None,
    qpos_all: None,
    x_displacement_rel: None,
    first_contact: None,
    rest_height: None,
    state_window: None,
    contact_count: None,
    contact_pos: None,
    contact_depth: None,
};

/// The articulated backend's pointwise limits inside MuJoCo's window, for every kind.
const ARTICULATED_POINTWISE: Tolerance = Tolerance {
    state_window: Some(ARTICULATED_STATE_WINDOW),
    contact_count: Some(0.0),
    contact_pos: Some(ARTICULATED_CONTACT),
    contact_depth: Some(ARTICULATED_CONTACT),
    ..MODEL_ONLY
};

/// max |Δqpos|, |Δqvel| the articulated backend must meet inside the window, for references
/// with 8 and with 12 significant digits: 10× the worst it reaches (5e-8, the 8-digit
/// rounding, and 5.1e-11; `docs/physics.md` §7). The target is 1e-6.
pub const ARTICULATED_STATE_WINDOW: [f64; 2] = [5e-7, 5e-10];

/// Contact position and depth limit for the articulated backend (m), for its contacts at
/// MuJoCo's states: 10× the worst matched box–box contact (9.9e-12 m). The target is
/// 1e-6.
pub const ARTICULATED_CONTACT: f64 = 1e-10;

/// The tolerance table: one row per (kind, backend). Rapier's rows hold the issues' targets;
/// the articulated rows are 10× what that backend reaches (first contact: the same step),
/// all tighter than the targets. A scenario that a backend cannot meet gets a documented row
/// in [`OVERRIDES`] instead of a looser limit here.
pub const TOLERANCES: &[(ScenarioKind, Backend, Tolerance)] = &[
    (
        ScenarioKind::ContactFree,
        Backend::Rapier,
        Tolerance {
            qpos_first_1s: Some(1e-3),
            qpos_all: Some(1e-2),
            ..MODEL_ONLY
        },
    ),
    (
        ScenarioKind::Fluid,
        Backend::Rapier,
        Tolerance {
            x_displacement_rel: Some(0.05),
            ..MODEL_ONLY
        },
    ),
    (
        ScenarioKind::Drop,
        Backend::Rapier,
        Tolerance {
            first_contact: Some(0.005),
            rest_height: Some(0.01),
            ..MODEL_ONLY
        },
    ),
    (
        ScenarioKind::DrivenContact,
        Backend::Rapier,
        Tolerance {
            first_contact: Some(0.005),
            ..MODEL_ONLY
        },
    ),
    (
        ScenarioKind::ContactFree,
        Backend::Articulated,
        Tolerance {
            qpos_first_1s: Some(5e-8),
            qpos_all: Some(5e-8),
            ..ARTICULATED_POINTWISE
        },
    ),
    (
        ScenarioKind::Fluid,
        Backend::Articulated,
        Tolerance {
            x_displacement_rel: Some(3e-8),
            ..ARTICULATED_POINTWISE
        },
    ),
    (
        ScenarioKind::Drop,
        Backend::Articulated,
        Tolerance {
            first_contact: Some(0.0),
            rest_height: Some(5e-8),
            ..ARTICULATED_POINTWISE
        },
    ),
    (
        ScenarioKind::DrivenContact,
        Backend::Articulated,
        Tolerance {
            first_contact: Some(0.0),
            ..ARTICULATED_POINTWISE
        },
    ),
];

/// Documented per-scenario exceptions to [`TOLERANCES`]: (scenario, backend, check name,
/// limit, reason). Each is the best the backend reaches, with the cause measured in
/// `docs/fidelity.md`; the target stays in [`TOLERANCES`].
pub const OVERRIDES: &[(&str, Backend, &str, f64, &str)] = &[
    (
        "c_hopper_zero",
        Backend::Rapier,
        "rest_height_m",
        0.11,
        "the hopper starts with knee and thigh exactly at their upper limit; with MuJoCo's limit \
     dynamics rapier's soft limit deflects ~20x more under static load (a0/w^2 instead of \
     (1-d)/d a0/k), the knee hyperextends at landing and the robot ends lying with a straight \
     leg (torso 0.067 m) instead of folded (0.174 m); limits >= 1.5x stiffer give MuJoCo's \
     branch but delay the Ant's first contact by 20-90 ms and double the swimmer's error \
     (docs/fidelity.md)",
    ),
    (
        "m_gap_sine",
        Backend::Articulated,
        "qpos_window",
        7.400000e-03,
        GAP_CAPSULE_BOX,
    ),
    (
        "m_gap_sine",
        Backend::Articulated,
        "qvel_window",
        5.400000e-01,
        GAP_CAPSULE_BOX,
    ),
    (
        "m_gap_sine",
        Backend::Articulated,
        "contacts_box-capsule_count_mismatch",
        3.000000e+00,
        GAP_CAPSULE_BOX,
    ),
    (
        "m_gap_sine",
        Backend::Articulated,
        "contacts_box-capsule_pos_m",
        6.500000e-10,
        GAP_CAPSULE_BOX,
    ),
    (
        "n_capsule_box",
        Backend::Articulated,
        "qpos_window",
        2.200000e-03,
        PAIRS_CAPSULE_BOX,
    ),
    (
        "n_capsule_box",
        Backend::Articulated,
        "qvel_window",
        3.500000e-02,
        PAIRS_CAPSULE_BOX,
    ),
    (
        "n_capsule_box",
        Backend::Articulated,
        "contacts_box-capsule_count_mismatch",
        1.000000e+00,
        PAIRS_CAPSULE_BOX,
    ),
    (
        "n_capsule_box",
        Backend::Articulated,
        "contacts_box-capsule_pos_m",
        1.700000e-08,
        PAIRS_CAPSULE_BOX,
    ),
    (
        "o_box_box",
        Backend::Articulated,
        "qvel_window",
        9.300000e-08,
        BOX_STACKS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "rest_height_m",
        8.100000e-03,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "qpos_window",
        4.200000e-02,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "qvel_window",
        5.200000e+00,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_box-cylinder_pos_m",
        5.900000e-02,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_box-cylinder_depth_m",
        2.600000e-03,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_capsule-cylinder_count_mismatch",
        2.300000e+01,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_capsule-cylinder_pos_m",
        4.200000e-07,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_capsule-cylinder_depth_m",
        2.300000e-09,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_cylinder-cylinder_count_mismatch",
        6.000000e+00,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_cylinder-cylinder_pos_m",
        8.500000e-04,
        CYLINDER_PAIRS,
    ),
    (
        "p_cylinder_pairs",
        Backend::Articulated,
        "contacts_cylinder-cylinder_depth_m",
        6.200000e-07,
        CYLINDER_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "rest_height_m",
        1.500000e-04,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "qpos_window",
        2.200000e-03,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "qvel_window",
        5.100000e-02,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_box-ellipsoid_pos_m",
        3.700000e-04,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_box-ellipsoid_depth_m",
        6.900000e-07,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_capsule-ellipsoid_pos_m",
        1.400000e-07,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_cylinder-ellipsoid_pos_m",
        4.200000e-04,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_cylinder-ellipsoid_depth_m",
        9.800000e-07,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_ellipsoid-ellipsoid_pos_m",
        6.400000e-06,
        ELLIPSOID_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Articulated,
        "contacts_ellipsoid-ellipsoid_depth_m",
        1.500000e-06,
        ELLIPSOID_PAIRS,
    ),
    (
        "n_capsule_box",
        Backend::Rapier,
        "rest_height_m",
        4.000000e-02,
        RAPIER_PAIRS,
    ),
    (
        "q_ellipsoid_pairs",
        Backend::Rapier,
        "rest_height_m",
        2.000000e-02,
        RAPIER_PAIRS,
    ),
];

/// Why `m_gap_sine` misses the articulated limits.
const GAP_CAPSULE_BOX: &str = "capsule-box: at MuJoCo's states our routine (golden-section minimiser of the box distance plus end spheres) makes MuJoCo's contacts in 192 of 195 (row, pair) instances inside the window (points to 4.3e-10 m); in the other 3 (from t = 1.148 s, the foot across a platform edge) MuJoCo's feature-based second-contact rule gives 2 contacts where we give 1, and from there the trajectory separates (docs/physics.md section 5)";
/// Why `n_capsule_box` misses the articulated limits.
const PAIRS_CAPSULE_BOX: &str = "capsule-box: at MuJoCo's states our contacts equal MuJoCo's in 1454 of 1455 (row, pair) instances (points to 1.1e-8 m, the golden-section tolerance; depths to 1.2e-12 m); at t = 0.956 s a capsule tilting off a box corner gets 3 contacts where MuJoCo's feature-based rule gives 2, and from there the trajectory separates (docs/physics.md section 5)";
/// Why `o_box_box` misses the articulated limits.
const BOX_STACKS: &str = "box stacks with 4-8 contacts each: qvel inside the window reaches 6.2e-8 (qpos 2.2e-10; every contact at MuJoCo's states to 1e-11 m); the stiff multi-contact impacts amplify the solver-tolerance differences more than the robots do (docs/physics.md section 7)";
/// Why `p_cylinder_pairs` misses the articulated limits.
const CYLINDER_PAIRS: &str = "a cylinder on a box face gets MuJoCo 4's multi-contact (its cap as a 16-gon or its side line clipped by the face): counts match everywhere and points to 1e-11 m, except where more than four cap vertices are under the face and MuJoCo's greedy largest-quadrilateral search picks another four of the regular 16-gon (ties broken by rounding; 0.039 m = one vertex step); capsule-cylinder and cylinder-cylinder go through parry's GJK/EPA with one contact where MuJoCo 4 gives 2-4; the trajectory separates from the first such contact (docs/fidelity.md)";
/// Why `q_ellipsoid_pairs` misses the articulated limits.
const ELLIPSOID_PAIRS: &str = "ellipsoid pairs other than ellipsoid-plane go through parry's GJK/EPA (f64): counts and depths agree with MuJoCo's at its states (one contact, depth to 1e-6 m, MuJoCo's ccd_tolerance), but the points differ by up to 2.8e-4 m (EPA witness points on flat faces), so the trajectory separates within 0.1 s (docs/physics.md section 5)";
/// Why rapier misses the rest height of the contact-pair scenes.
const RAPIER_PAIRS: &str = "the contact-pair scenes end after 1 s with bodies still sliding and rolling; rapier's stiffer contacts and one-sided friction model leave body 1 1.5-3.2 cm from MuJoCo's (docs/fidelity.md)";

/// The tolerance row for a kind and backend.
pub fn tolerance(kind: ScenarioKind, backend: Backend) -> Tolerance {
    TOLERANCES
        .iter()
        .find(|(k, b, _)| *k == kind && *b == backend)
        .map(|(_, _, t)| *t)
        .unwrap_or(MODEL_ONLY)
}

/// One compared quantity against its limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// What is checked.
    pub name: String,
    /// Our error.
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// `value <= limit`.
    pub pass: bool,
    /// Why the limit differs from the scenario kind's target, if it does ([`OVERRIDES`]).
    pub note: Option<String>,
}

/// Everything measured on one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Physics steps replayed.
    pub physics_steps: usize,
    /// max |Δqpos| over rows with t ≤ 1 s.
    pub max_dqpos_first_1s: f64,
    /// max |Δqpos| over the whole run.
    pub max_dqpos_all: f64,
    /// Time at which the largest |Δqpos| occurred (s).
    pub max_dqpos_time: f64,
    /// max |Δcom| over the run (m).
    pub com_max_err: f64,
    /// RMS |Δcom| over the run (m).
    pub com_rms_err: f64,
    /// MuJoCo's first-contact time (s).
    pub first_contact_ref: Option<f64>,
    /// Our first-contact time (s).
    pub first_contact_ours: Option<f64>,
    /// MuJoCo's final qpos.
    pub final_qpos_ref: Vec<f64>,
    /// Our final qpos.
    pub final_qpos_ours: Vec<f64>,
    /// MuJoCo's final height of body 1 (m).
    pub final_height_ref: f64,
    /// Our final height of body 1 (m).
    pub final_height_ours: f64,
    /// MuJoCo's x displacement, `qpos[0]` final − initial.
    pub x_displacement_ref: f64,
    /// Ours.
    pub x_displacement_ours: f64,
    /// MuJoCo's `[potential, kinetic]` at the start and end (J).
    pub energy_ref: [[f64; 2]; 2],
    /// Ours.
    pub energy_ours: [[f64; 2]; 2],
    /// max |E_ours − E_ref| of total energy over the run (J).
    pub energy_max_abs_diff: f64,
    /// max |E(t) − W(t) − E(0)| (W = actuator work) for MuJoCo: the energy drift of a
    /// conservative scenario.
    pub energy_drift_ref: f64,
    /// The same for us.
    pub energy_drift_ours: f64,
    /// Largest relative error of a body mass.
    pub mass_max_rel_err: f64,
    /// Largest relative error of a principal inertia (sorted triples compared).
    pub inertia_max_rel_err: f64,
    /// MuJoCo's total mass (kg).
    pub total_mass_ref: f64,
    /// Ours.
    pub total_mass_ours: f64,
    /// Mean contacts per row, MuJoCo.
    pub mean_ncon_ref: f64,
    /// Ours.
    pub mean_ncon_ours: f64,
    /// End of MuJoCo's comparison window (s), if the reference has one.
    pub window_s: Option<f64>,
    /// max |Δqpos| inside the window (each joint tree inside its own window).
    pub max_dqpos_window: f64,
    /// max |Δqvel| inside the window.
    pub max_dqvel_window: f64,
    /// Contact-by-contact comparison per pair of geom types at MuJoCo's stored states (the
    /// collider alone), if the reference records contacts.
    pub contact_pairs: Vec<ContactStats>,
}

/// Our contacts against MuJoCo's for one pair of geom types, inside the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactStats {
    /// The geom types, e.g. `box-capsule` (sorted).
    pub pair: String,
    /// (row, geom pair) instances where either simulator has a contact.
    pub instances: usize,
    /// Instances whose contact count differs.
    pub count_mismatch: usize,
    /// Time of the first count mismatch (s).
    pub first_mismatch_s: Option<f64>,
    /// At the first mismatch: the two geoms and the contact counts, ours then MuJoCo's.
    pub first_mismatch: Option<(usize, usize, usize, usize)>,
    /// Contacts matched (nearest point) in instances with equal counts.
    pub matched: usize,
    /// max distance between matched contact points (m).
    pub max_pos_err: f64,
    /// max |Δ distance| of matched contacts (m).
    pub max_depth_err: f64,
    /// max |Δ normal| of matched contacts.
    pub max_normal_err: f64,
}

/// The result of one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// Its kind.
    pub kind: ScenarioKind,
    /// The backend checked.
    pub backend: Backend,
    /// MuJoCo integrator of the reference.
    pub reference_integrator: String,
    /// Time step (s).
    pub timestep: f64,
    /// Measurements.
    pub metrics: Metrics,
    /// The checks of the tolerance row.
    pub checks: Vec<Check>,
    /// All checks passed.
    pub pass: bool,
}

fn rel_err(a: f64, b: f64) -> f64 {
    let scale = b.abs().max(a.abs());
    if scale == 0.0 {
        0.0
    } else {
        (a - b).abs() / scale
    }
}

/// Compares model quantities: (max mass rel. error, max inertia rel. error).
fn compare_model(ours: &Model, r: &ReferenceModel) -> (f64, f64) {
    let mut mass = 0.0f64;
    let mut inertia = 0.0f64;
    for (b, body) in ours.bodies.iter().enumerate().skip(1) {
        let (Some(&m), Some(i)) = (r.body_mass.get(b), r.body_inertia_principal.get(b)) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        mass = mass.max(rel_err(body.mass, m));
        let mut a = body.inertia;
        let mut c = *i;
        a.sort_by(f64::total_cmp);
        c.sort_by(f64::total_cmp);
        for k in 0..3 {
            inertia = inertia.max(rel_err(a[k], c[k]));
        }
    }
    if ours.bodies.len() != r.nbody {
        return (f64::INFINITY, f64::INFINITY);
    }
    (mass, inertia)
}

/// Runs the scenario on the chosen backend.
pub fn run(
    reference: &Reference,
    backend: Backend,
    options: &SimOptions,
) -> Result<Report, CrosscheckError> {
    run_with(reference, backend, |model| {
        crate::sim::build(backend, model, options)
    })
}

/// Runs the scenario on a simulator made by `make` (for backend settings other than the
/// defaults); `backend` selects the tolerance row.
pub fn run_with(
    reference: &Reference,
    backend: Backend,
    make: impl Fn(Arc<Model>) -> Result<Box<dyn Simulator>, SimError>,
) -> Result<Report, CrosscheckError> {
    let scenario = reference.scenario.clone();
    let sim_err = |source| CrosscheckError::Sim {
        scenario: scenario.clone(),
        source,
    };
    let model = Arc::new(reference.build_model()?);
    check_dimensions(&model, reference)?;
    let model_err = compare_model(&model, &reference.model);
    let mut sim = make(model.clone()).map_err(sim_err)?;
    sim.set_state(&reference.initial_qpos, &reference.initial_qvel)
        .map_err(sim_err)?;
    let (ours, work_ours) = record_trajectory(&model, reference, sim.as_mut()).map_err(sim_err)?;
    let limits = RowLimits::new(&model, reference);
    let window = window_errors(&model, reference, &ours, &limits);
    let contact_pairs = match &reference.contacts {
        Some(theirs) => {
            let mine =
                contacts_at_reference_states(reference, make(model.clone()).map_err(sim_err)?)
                    .map_err(sim_err)?;
            compare_contacts(&model, reference, theirs, &mine, &limits)?
        }
        None => Vec::new(),
    };
    let compared = Compared {
        ours,
        work_ours,
        model_err,
        window,
        contact_pairs,
    };
    let metrics = build_metrics(&model, reference, compared);
    let kind = reference.kind();
    let checks = checks(reference, kind, backend, &metrics);
    let pass = checks.iter().all(|c| c.pass);
    Ok(Report {
        scenario: reference.scenario.clone(),
        kind,
        backend,
        reference_integrator: reference.opt.integrator.clone(),
        timestep: reference.opt.timestep,
        metrics,
        checks,
        pass,
    })
}

/// Errors unless our model has the reference's nq, nv and nu.
fn check_dimensions(model: &Model, reference: &Reference) -> Result<(), CrosscheckError> {
    if model.nq != reference.model.nq
        || model.nv != reference.model.nv
        || model.nu != reference.model.nu
    {
        return Err(CrosscheckError::Format {
            scenario: reference.scenario.clone(),
            what: format!(
                "our model has nq {}, nv {}, nu {}; the reference has {}, {}, {}",
                model.nq,
                model.nv,
                model.nu,
                reference.model.nq,
                reference.model.nv,
                reference.model.nu
            ),
        });
    }
    Ok(())
}

/// Steps `sim` through the reference's controls; returns our trajectory (one entry per
/// reference row) and the cumulative actuator work at each row.
fn record_trajectory(
    model: &Model,
    reference: &Reference,
    sim: &mut dyn Simulator,
) -> Result<(Recorded, Vec<f64>), SimError> {
    let rows = reference.qpos.len();
    let mut ours = Recorded::new(rows);
    let mut work_ours = vec![0.0; rows];
    ours.push(sim);
    let mut row = 0;
    for ctrl in &reference.ctrl {
        for _ in 0..reference.frame_skip {
            let before = sim.qpos().to_vec();
            sim.step(ctrl)?;
            row += 1;
            work_ours[row] = work_ours[row - 1]
                + actuator_work(model, sim.actuator_force(), &before, sim.qpos());
            ours.push(sim);
        }
    }
    Ok((ours, work_ours))
}

/// What a run produced besides the reference, before it becomes [`Metrics`].
struct Compared {
    ours: Recorded,
    work_ours: Vec<f64>,
    /// Largest relative body mass and principal inertia errors.
    model_err: (f64, f64),
    /// Largest qpos and qvel errors inside the window.
    window: (f64, f64),
    contact_pairs: Vec<ContactStats>,
}

/// Pointwise maxima of our trajectory against the reference's.
struct Pointwise {
    max_1s: f64,
    max_all: f64,
    max_time: f64,
    com_max: f64,
    com_sq: f64,
    e_diff: f64,
}

/// Compares our qpos, centre of mass and energy with the reference's row by row.
fn pointwise(reference: &Reference, ours: &Recorded) -> Pointwise {
    let mut max_1s = 0.0f64;
    let mut max_all = 0.0f64;
    let mut max_time = 0.0;
    let mut com_max = 0.0f64;
    let mut com_sq = 0.0;
    let mut e_diff = 0.0f64;
    for i in 0..reference.qpos.len() {
        let d = ours.qpos[i]
            .iter()
            .zip(&reference.qpos[i])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if reference.time[i] <= 1.0 + 1e-9 {
            max_1s = max_1s.max(d);
        }
        if d > max_all {
            max_all = d;
            max_time = reference.time[i];
        }
        let dc = (0..3)
            .map(|k| (ours.com[i][k] - reference.com[i][k]).powi(2))
            .sum::<f64>()
            .sqrt();
        com_max = com_max.max(dc);
        com_sq += dc * dc;
        let et =
            ours.energy[i][0] + ours.energy[i][1] - reference.energy[i][0] - reference.energy[i][1];
        e_diff = e_diff.max(et.abs());
    }
    Pointwise {
        max_1s,
        max_all,
        max_time,
        com_max,
        com_sq,
        e_diff,
    }
}

/// Cumulative actuator work along the reference trajectory (its controls, clamped to the
/// control range, times the gear).
fn reference_work(model: &Model, reference: &Reference) -> Vec<f64> {
    let mut work_ref = vec![0.0; reference.qpos.len()];
    let mut r = 0;
    for ctrl in &reference.ctrl {
        let forces: Vec<f64> = model
            .actuators
            .iter()
            .zip(ctrl)
            .map(|(a, c)| {
                let c = if a.ctrllimited {
                    c.clamp(a.ctrlrange[0], a.ctrlrange[1])
                } else {
                    *c
                };
                a.gear[0] * c
            })
            .collect();
        for _ in 0..reference.frame_skip {
            r += 1;
            work_ref[r] = work_ref[r - 1]
                + actuator_work(model, &forces, &reference.qpos[r - 1], &reference.qpos[r]);
        }
    }
    work_ref
}

/// Every metric of a run against the reference.
fn build_metrics(model: &Model, reference: &Reference, c: Compared) -> Metrics {
    let rows = reference.qpos.len();
    let p = pointwise(reference, &c.ours);
    // Energy drift (E − W − E0) for both.
    let work_ref = reference_work(model, reference);
    let drift = |e: &[[f64; 2]], w: &[f64]| {
        let e0 = e[0][0] + e[0][1];
        e.iter()
            .zip(w)
            .map(|(x, w)| (x[0] + x[1] - w - e0).abs())
            .fold(0.0, f64::max)
    };
    let first = |n: &[usize]| n.iter().position(|&c| c > 0).map(|i| reference.time[i]);
    let Recorded {
        qpos: ours_qpos,
        energy: ours_energy,
        ncon: ours_ncon,
        height: ours_height,
        ..
    } = c.ours;
    let last = rows - 1;
    Metrics {
        physics_steps: last,
        max_dqpos_first_1s: p.max_1s,
        max_dqpos_all: p.max_all,
        max_dqpos_time: p.max_time,
        com_max_err: p.com_max,
        com_rms_err: (p.com_sq / rows as f64).sqrt(),
        first_contact_ref: first(&reference.ncon),
        first_contact_ours: first(&ours_ncon),
        final_qpos_ref: reference.qpos[last].clone(),
        final_qpos_ours: ours_qpos[last].clone(),
        final_height_ref: reference.xpos[last].first().map(|x| x[2]).unwrap_or(0.0),
        final_height_ours: ours_height[last],
        x_displacement_ref: reference.qpos[last].first().copied().unwrap_or(0.0)
            - reference.qpos[0].first().copied().unwrap_or(0.0),
        x_displacement_ours: ours_qpos[last].first().copied().unwrap_or(0.0)
            - ours_qpos[0].first().copied().unwrap_or(0.0),
        energy_ref: [reference.energy[0], reference.energy[last]],
        energy_ours: [ours_energy[0], ours_energy[last]],
        energy_max_abs_diff: p.e_diff,
        energy_drift_ref: drift(&reference.energy, &work_ref),
        energy_drift_ours: drift(&ours_energy, &c.work_ours),
        mass_max_rel_err: c.model_err.0,
        inertia_max_rel_err: c.model_err.1,
        total_mass_ref: reference.model.total_mass,
        total_mass_ours: model.total_mass(),
        mean_ncon_ref: reference.ncon.iter().sum::<usize>() as f64 / rows as f64,
        mean_ncon_ours: ours_ncon.iter().sum::<usize>() as f64 / rows as f64,
        window_s: reference.window.as_ref().map(|w| w.seconds),
        max_dqpos_window: c.window.0,
        max_dqvel_window: c.window.1,
        contact_pairs: c.contact_pairs,
    }
}

/// The checks of one scenario and backend, each against its limit (or its override in
/// [`OVERRIDES`]).
struct CheckList<'a> {
    scenario: &'a str,
    backend: Backend,
    checks: Vec<Check>,
}

impl CheckList<'_> {
    fn check(&mut self, name: &str, value: f64, limit: f64) {
        let over = OVERRIDES
            .iter()
            .find(|(s, b, c, _, _)| *s == self.scenario && *b == self.backend && *c == name);
        let (limit, note) = match over {
            Some((_, _, _, l, why)) => (*l, Some((*why).to_string())),
            None => (limit, None),
        };
        self.checks.push(Check {
            name: name.to_string(),
            value,
            limit,
            pass: value <= limit,
            note,
        });
    }
}

/// Checks the metrics against the tolerance row of `kind` and `backend`.
fn checks(
    reference: &Reference,
    kind: ScenarioKind,
    backend: Backend,
    metrics: &Metrics,
) -> Vec<Check> {
    let tol = tolerance(kind, backend);
    let mut list = CheckList {
        scenario: reference.scenario.as_str(),
        backend,
        checks: Vec::new(),
    };
    list.check("mass_rel", metrics.mass_max_rel_err, tol.model_rel);
    list.check("inertia_rel", metrics.inertia_max_rel_err, tol.model_rel);
    if let Some(l) = tol.qpos_first_1s {
        list.check("qpos_first_1s", metrics.max_dqpos_first_1s, l);
    }
    if let Some(l) = tol.qpos_all {
        list.check("qpos_all", metrics.max_dqpos_all, l);
    }
    if let Some(l) = tol.x_displacement_rel {
        list.check(
            "x_displacement_rel",
            rel_err(metrics.x_displacement_ours, metrics.x_displacement_ref),
            l,
        );
    }
    if let Some(l) = tol.first_contact {
        let v = match (metrics.first_contact_ref, metrics.first_contact_ours) {
            (Some(a), Some(b)) => (a - b).abs(),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        };
        list.check("first_contact_s", v, l);
    }
    if let Some(l) = tol.rest_height {
        list.check(
            "rest_height_m",
            (metrics.final_height_ours - metrics.final_height_ref).abs(),
            l,
        );
    }
    if let (Some([coarse, fine]), Some(_)) = (tol.state_window, &reference.window) {
        let l = if reference.significant_digits.unwrap_or(8) >= 12 {
            fine
        } else {
            coarse
        };
        list.check("qpos_window", metrics.max_dqpos_window, l);
        list.check("qvel_window", metrics.max_dqvel_window, l);
    }
    contact_checks(&mut list, &tol, metrics);
    list.checks
}

/// The per-pair contact checks.
fn contact_checks(list: &mut CheckList<'_>, tol: &Tolerance, metrics: &Metrics) {
    for c in &metrics.contact_pairs {
        if let Some(l) = tol.contact_count {
            list.check(
                &format!("contacts_{}_count_mismatch", c.pair),
                c.count_mismatch as f64,
                l,
            );
        }
        if let Some(l) = tol.contact_pos {
            list.check(&format!("contacts_{}_pos_m", c.pair), c.max_pos_err, l);
        }
        if let Some(l) = tol.contact_depth {
            list.check(&format!("contacts_{}_depth_m", c.pair), c.max_depth_err, l);
        }
    }
}

/// Our trajectory, one entry per reference row.
struct Recorded {
    qpos: Vec<Vec<f64>>,
    qvel: Vec<Vec<f64>>,
    com: Vec<[f64; 3]>,
    energy: Vec<[f64; 2]>,
    ncon: Vec<usize>,
    height: Vec<f64>,
}

impl Recorded {
    fn new(rows: usize) -> Self {
        Recorded {
            qpos: Vec::with_capacity(rows),
            qvel: Vec::with_capacity(rows),
            com: Vec::with_capacity(rows),
            energy: Vec::with_capacity(rows),
            ncon: Vec::with_capacity(rows),
            height: Vec::with_capacity(rows),
        }
    }

    fn push(&mut self, sim: &dyn Simulator) {
        self.qpos.push(sim.qpos().to_vec());
        self.qvel.push(sim.qvel().to_vec());
        self.com.push(sim.com());
        let en = sim.energy();
        self.energy.push([en.potential, en.kinetic]);
        self.ncon.push(sim.contacts().len());
        self.height
            .push(sim.xpos().get(1).map(|x| x[2]).unwrap_or(0.0));
    }
}

/// Our collider's contacts at each of MuJoCo's stored states: the collider compared on its
/// own, free of the trajectory's drift.
fn contacts_at_reference_states(
    reference: &Reference,
    mut sim: Box<dyn Simulator>,
) -> Result<Vec<Vec<Contact>>, SimError> {
    reference
        .qpos
        .iter()
        .zip(&reference.qvel)
        .map(|(q, v)| {
            sim.set_state(q, v)?;
            Ok(sim.contacts().to_vec())
        })
        .collect()
}

/// The last row of MuJoCo's comparison window for each body (its joint tree's window; the
/// whole window when the reference has no per-tree windows; every row without a window).
struct RowLimits {
    body: Vec<usize>,
}

impl RowLimits {
    fn new(model: &Model, reference: &Reference) -> Self {
        let all = reference.qpos.len() - 1;
        let body = (0..model.bodies.len())
            .map(|b| {
                let Some(w) = &reference.window else {
                    return all;
                };
                if b == 0 {
                    return all;
                }
                let mut root = b;
                while model.bodies[root].parent != 0 {
                    root = model.bodies[root].parent;
                }
                w.trees
                    .iter()
                    .find(|t| t.body == model.bodies[root].name)
                    .map_or(w.rows, |t| t.rows)
            })
            .collect();
        RowLimits { body }
    }
}

/// (max |Δqpos|, max |Δqvel|), each coordinate inside its joint tree's window.
fn window_errors(
    model: &Model,
    reference: &Reference,
    ours: &Recorded,
    limits: &RowLimits,
) -> (f64, f64) {
    let (mut dq, mut dv) = (0.0f64, 0.0f64);
    if reference.window.is_none() {
        return (dq, dv);
    }
    for j in &model.joints {
        let last = limits.body[j.body];
        let (nq, nv) = (j.kind.nq(), j.kind.nv());
        for r in 0..=last {
            for k in j.qpos_adr..j.qpos_adr + nq {
                dq = dq.max((ours.qpos[r][k] - reference.qpos[r][k]).abs());
            }
            for k in j.dof_adr..j.dof_adr + nv {
                dv = dv.max((ours.qvel[r][k] - reference.qvel[r][k]).abs());
            }
        }
    }
    (dq, dv)
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Our contacts (at MuJoCo's states) against MuJoCo's, row by row inside the window, per geom
/// pair: counts, and for equal counts each MuJoCo contact against our nearest unmatched one.
fn compare_contacts(
    model: &Model,
    reference: &Reference,
    theirs: &[Vec<RefContact>],
    mine: &[Vec<Contact>],
    limits: &RowLimits,
) -> Result<Vec<ContactStats>, CrosscheckError> {
    let ngeom = model.geoms.len();
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut stats: Vec<ContactStats> = Vec::new();
    for (r, (t_row, m_row)) in theirs.iter().zip(mine).enumerate() {
        if let Some(c) = t_row.iter().find(|c| c.geom1 >= ngeom || c.geom2 >= ngeom) {
            return Err(CrosscheckError::Format {
                scenario: reference.scenario.clone(),
                what: format!(
                    "row {r}: contact geom {} out of range",
                    c.geom1.max(c.geom2)
                ),
            });
        }
        let mut pairs: Vec<(usize, usize)> = t_row
            .iter()
            .map(|c| key(c.geom1, c.geom2))
            .chain(m_row.iter().map(|c| key(c.geom1, c.geom2)))
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        for (g1, g2) in pairs {
            let (b1, b2) = (model.geoms[g1].body, model.geoms[g2].body);
            if r > limits.body[b1].min(limits.body[b2]) {
                continue;
            }
            let mut names = [
                model.geoms[g1].kind.mjcf_name(),
                model.geoms[g2].kind.mjcf_name(),
            ];
            names.sort_unstable();
            let pair = names.join("-");
            let i = match stats.iter().position(|s| s.pair == pair) {
                Some(i) => i,
                None => {
                    stats.push(ContactStats {
                        pair,
                        instances: 0,
                        count_mismatch: 0,
                        first_mismatch_s: None,
                        first_mismatch: None,
                        matched: 0,
                        max_pos_err: 0.0,
                        max_depth_err: 0.0,
                        max_normal_err: 0.0,
                    });
                    stats.len() - 1
                }
            };
            let s = &mut stats[i];
            s.instances += 1;
            let t: Vec<&RefContact> = t_row
                .iter()
                .filter(|c| key(c.geom1, c.geom2) == (g1, g2))
                .collect();
            let mut m: Vec<&Contact> = m_row
                .iter()
                .filter(|c| key(c.geom1, c.geom2) == (g1, g2))
                .collect();
            if t.len() != m.len() {
                s.count_mismatch += 1;
                if s.first_mismatch_s.is_none() {
                    s.first_mismatch_s = Some(reference.time[r]);
                    s.first_mismatch = Some((g1, g2, m.len(), t.len()));
                }
                continue;
            }
            for c in t {
                let (j, _) = m
                    .iter()
                    .enumerate()
                    .map(|(j, o)| (j, dist3(o.pos, c.pos)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("equal counts");
                let o = m.swap_remove(j);
                let sign = if o.geom1 == c.geom1 { 1.0 } else { -1.0 };
                let n = o.normal.map(|x| sign * x);
                s.matched += 1;
                s.max_pos_err = s.max_pos_err.max(dist3(o.pos, c.pos));
                s.max_depth_err = s.max_depth_err.max((o.dist - c.dist).abs());
                s.max_normal_err = s.max_normal_err.max(dist3(n, c.normal));
            }
        }
    }
    stats.sort_by(|a, b| a.pair.cmp(&b.pair));
    Ok(stats)
}

/// Work done by the actuators over one step: Σ force · Δq on their joints.
fn actuator_work(model: &Model, forces: &[f64], before: &[f64], after: &[f64]) -> f64 {
    model
        .actuators
        .iter()
        .zip(forces)
        .map(|(a, f)| {
            let adr = model.joints[a.joint].qpos_adr;
            f * (after[adr] - before[adr])
        })
        .sum()
}

impl Report {
    /// A human-readable multi-line summary.
    pub fn to_text(&self) -> String {
        let m = &self.metrics;
        let opt = |x: Option<f64>| {
            x.map(|t| format!("{t:.4} s"))
                .unwrap_or_else(|| "none".into())
        };
        let mut s = format!(
            "{} ({}, backend {}, dt {} s, reference {}): {}\n",
            self.scenario,
            self.kind.name(),
            self.backend,
            self.timestep,
            self.reference_integrator,
            if self.pass { "PASS" } else { "FAIL" }
        );
        s += &format!(
            "  max |dqpos|: first 1 s {:.3e}, whole run {:.3e} (at t = {:.3} s)\n",
            m.max_dqpos_first_1s, m.max_dqpos_all, m.max_dqpos_time
        );
        s += &format!(
            "  COM error: max {:.3e} m, rms {:.3e} m\n",
            m.com_max_err, m.com_rms_err
        );
        s += &format!(
            "  first contact: MuJoCo {}, ours {}; mean contacts {:.2} vs {:.2}\n",
            opt(m.first_contact_ref),
            opt(m.first_contact_ours),
            m.mean_ncon_ref,
            m.mean_ncon_ours
        );
        s += &format!(
            "  final body-1 height: MuJoCo {:.4} m, ours {:.4} m; x displacement {:.4} vs {:.4}\n",
            m.final_height_ref, m.final_height_ours, m.x_displacement_ref, m.x_displacement_ours
        );
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        s += &format!(
            "  final qpos MuJoCo [{}]\n  final qpos ours   [{}]\n",
            fmt(&m.final_qpos_ref),
            fmt(&m.final_qpos_ours)
        );
        s += &format!(
            "  energy [pot, kin] start/end: MuJoCo {:.4?} → {:.4?}, ours {:.4?} → {:.4?}; max |ΔE| {:.3e} J; drift MuJoCo {:.3e} J, ours {:.3e} J\n",
            m.energy_ref[0],
            m.energy_ref[1],
            m.energy_ours[0],
            m.energy_ours[1],
            m.energy_max_abs_diff,
            m.energy_drift_ref,
            m.energy_drift_ours
        );
        s += &format!(
            "  model: mass rel err {:.2e}, inertia rel err {:.2e}, total mass {:.6} vs {:.6} kg\n",
            m.mass_max_rel_err, m.inertia_max_rel_err, m.total_mass_ref, m.total_mass_ours
        );
        if let Some(w) = m.window_s {
            s += &format!(
                "  inside MuJoCo's window (first {w} s): max |dqpos| {:.3e}, max |dqvel| {:.3e}\n",
                m.max_dqpos_window, m.max_dqvel_window
            );
        }
        for c in &m.contact_pairs {
            s += &format!(
                "  contacts {}: {} instances, {} count mismatches (first at {}{}), {} matched: \
                 max |dpos| {:.3e} m, |ddist| {:.3e} m, |dnormal| {:.3e}\n",
                c.pair,
                c.instances,
                c.count_mismatch,
                opt(c.first_mismatch_s),
                c.first_mismatch
                    .map(|(g1, g2, o, t)| format!(", geoms {g1}-{g2}: {o} ours vs {t}"))
                    .unwrap_or_default(),
                c.matched,
                c.max_pos_err,
                c.max_depth_err,
                c.max_normal_err
            );
        }
        for c in &self.checks {
            s += &format!(
                "  [{}] {} = {:.3e} (limit {:.3e}{})\n",
                if c.pass { "ok" } else { "FAIL" },
                c.name,
                c.value,
                c.limit,
                if c.note.is_some() {
                    ", documented exception: see docs/fidelity.md"
                } else {
                    ""
                }
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_a_row_for_every_backend() {
        for kind in [
            ScenarioKind::ContactFree,
            ScenarioKind::Fluid,
            ScenarioKind::Drop,
            ScenarioKind::DrivenContact,
        ] {
            for b in Backend::ALL {
                assert!(
                    TOLERANCES.iter().any(|(k, bb, _)| *k == kind && *bb == b),
                    "{kind:?} {b}"
                );
            }
        }
    }

    #[test]
    fn malformed_reference_is_a_clear_error() {
        let e = Reference::parse("{\"scenario\": 3}", "x.json").unwrap_err();
        assert!(matches!(e, CrosscheckError::Json { .. }), "{e}");
        assert!(e.to_string().contains("x.json"));
    }

    #[test]
    fn relative_error_is_symmetric_and_zero_safe() {
        assert_eq!(rel_err(0.0, 0.0), 0.0);
        assert!((rel_err(1.0, 1.1) - rel_err(1.1, 1.0)).abs() < 1e-15);
    }
}
