//! The compiled, immutable robot-and-world model (MuJoCo's `mjModel`, for our MJCF subset).
//!
//! Everything here is plain data with every default resolved and every angle in radians, in
//! local coordinates (each frame relative to its parent body). There is no simulation state:
//! simulators borrow or share (`Arc<Model>`) a model and keep their own mutable data.
//!
//! Conventions (MuJoCo's): quaternions are `[w, x, y, z]`; body 0 is the world body; bodies are
//! stored in depth-first order so a parent always precedes its children; joints, geoms and sites
//! are numbered as MuJoCo numbers them (by body, in body order, then in document order within
//! the body — which is document order unless a body's elements are interleaved with its child
//! bodies); actuators are in document order; `qpos`/`qvel` addresses follow joint order.
//! Sizes use MuJoCo's names: `nq`, `nv`, `nu`, `nbody`.

/// A 3-vector (m, or unitless for axes).
pub type Vec3 = [f64; 3];
/// A unit quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// The identity quaternion.
pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// MuJoCo's default contact/limit `solref` (time constant, damping ratio).
pub const DEFAULT_SOLREF: [f64; 2] = [0.02, 1.0];
/// MuJoCo's default `solimp` (dmin, dmax, width, midpoint, power).
pub const DEFAULT_SOLIMP: [f64; 5] = [0.9, 0.95, 0.001, 0.5, 2.0];

/// A compiled model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Model {
    /// `<mujoco model="…">`.
    pub name: String,
    /// Compiler settings as written (angles are already converted to radians everywhere else).
    pub compiler: Compiler,
    /// `<option>`.
    pub option: SimOption,
    /// Bodies, world first (index 0), parents before children (nbody).
    pub bodies: Vec<Body>,
    /// Joints in document order (njnt).
    pub joints: Vec<Joint>,
    /// Geoms in document order, world geoms included (ngeom).
    pub geoms: Vec<Geom>,
    /// Sites in document order (nsite).
    pub sites: Vec<Site>,
    /// Actuators in document order (nu).
    pub actuators: Vec<Actuator>,
    /// Height fields from `<asset><hfield>` (nhfield).
    pub hfields: Vec<HField>,
    /// `<contact><exclude body1 body2>` as body-index pairs.
    pub contact_excludes: Vec<(usize, usize)>,
    /// Number of position coordinates (dim of qpos).
    pub nq: usize,
    /// Number of degrees of freedom (dim of qvel).
    pub nv: usize,
    /// Number of actuators (dim of ctrl).
    pub nu: usize,
    /// Reference configuration (nq): hinge/slide `ref`, free joints at their body's pose.
    pub qpos0: Vec<f64>,
    /// Elements that do not change the dynamics but are kept so the writer can re-emit them
    /// (visual, textures, materials, cameras, lights, sensors, custom, keyframes, ...).
    pub passthrough: Passthrough,
    /// Where the elements were written (file, line, column) when the model was loaded; empty
    /// for a model built in code. Not serialised and ignored by `==` (see
    /// [`crate::source`]).
    #[serde(skip)]
    pub source: crate::source::SourceLocations,
}

/// `<compiler>` settings that survive compilation (for the writer and for reporting).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Compiler {
    /// `inertiafromgeom` (default: auto).
    pub inertia_from_geom: InertiaFromGeom,
    /// `autolimits` (default: true).
    pub autolimits: bool,
    /// `settotalmass`, if given (the body masses in this model are already scaled).
    pub settotalmass: Option<f64>,
}

/// `inertiafromgeom` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum InertiaFromGeom {
    /// `false`: use `<inertial>` only.
    False,
    /// `true`: always compute from geoms (overrides `<inertial>`).
    True,
    /// `auto`: compute from geoms only where `<inertial>` is missing.
    Auto,
}

/// Numerical integrator (`option integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Integrator {
    /// Semi-implicit Euler with implicit joint damping (MuJoCo's default).
    Euler,
    /// Fourth-order Runge-Kutta.
    Rk4,
    /// Implicit in velocity.
    Implicit,
    /// Implicit in velocity, without the Coriolis/centrifugal derivatives.
    ImplicitFast,
}

/// Friction cone (`option cone`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Cone {
    /// Pyramidal (MuJoCo's default).
    Pyramidal,
    /// Elliptic.
    Elliptic,
}

/// `<option>` (the subset that matters for us; all fields resolved to MuJoCo's defaults).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimOption {
    /// Time step in s (default: 0.002).
    pub timestep: f64,
    /// Gravity in m/s² (default: `[0, 0, -9.81]`).
    pub gravity: Vec3,
    /// Medium density in kg/m³ for the fluid model (default: 0).
    pub density: f64,
    /// Medium viscosity in Pa·s for the fluid model (default: 0).
    pub viscosity: f64,
    /// Wind velocity in m/s (default: 0).
    pub wind: Vec3,
    /// Integrator (default: Euler).
    pub integrator: Integrator,
    /// Friction cone (default: pyramidal).
    pub cone: Cone,
    /// Ratio of frictional to normal constraint impedance (default: 1).
    pub impratio: f64,
    /// Constraint solver iterations (default: 100).
    pub iterations: usize,
    /// Constraint solver tolerance (default: 1e-8).
    pub tolerance: f64,
    /// `<flag contact="disable">` (default: false).
    pub disable_contact: bool,
    /// `<flag limit="disable">` (default: false).
    pub disable_limit: bool,
    /// `<flag gravity="disable">` (default: false).
    pub disable_gravity: bool,
}

/// A rigid body. Frames are relative to the parent body.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Body {
    /// Name (unique when given; the world body is "world").
    pub name: String,
    /// Parent body index (the world body is its own parent, 0).
    pub parent: usize,
    /// Position of the body frame in the parent frame (m).
    pub pos: Vec3,
    /// Orientation of the body frame in the parent frame.
    pub quat: Quat,
    /// Mass (kg), from `<inertial>` or the geoms.
    pub mass: f64,
    /// Position of the centre of mass in the body frame (m).
    pub ipos: Vec3,
    /// Orientation of the principal inertia axes in the body frame.
    pub iquat: Quat,
    /// Principal moments of inertia about the COM (kg·m²).
    pub inertia: Vec3,
    /// Whether `<inertial>` was given explicitly (for the writer).
    pub explicit_inertial: bool,
    /// Joints of this body (indices into `Model::joints`, in order).
    pub joints: Vec<usize>,
    /// Geoms of this body (indices into `Model::geoms`, in order).
    pub geoms: Vec<usize>,
    /// Sites of this body (indices into `Model::sites`, in order).
    pub sites: Vec<usize>,
    /// Child bodies (indices, in order).
    pub children: Vec<usize>,
    /// Gravity compensation factor (default: 0).
    pub gravcomp: f64,
}

/// Joint types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum JointKind {
    /// 6 DoF: position + quaternion (nq 7, nv 6; linear velocity in world frame, angular in body frame).
    Free,
    /// 3 rotational DoF: quaternion (nq 4, nv 3).
    Ball,
    /// Translation along `axis` (nq 1, nv 1; qpos measured from `ref`... see [`Joint::reference`]).
    Slide,
    /// Rotation about `axis` (nq 1, nv 1; rad).
    Hinge,
}

impl JointKind {
    /// The MJCF `type` keyword (`free`, `ball`, `slide`, `hinge`).
    pub fn mjcf_name(self) -> &'static str {
        match self {
            JointKind::Free => "free",
            JointKind::Ball => "ball",
            JointKind::Slide => "slide",
            JointKind::Hinge => "hinge",
        }
    }

    /// Number of position coordinates.
    pub fn nq(self) -> usize {
        match self {
            JointKind::Free => 7,
            JointKind::Ball => 4,
            JointKind::Slide | JointKind::Hinge => 1,
        }
    }
    /// Number of degrees of freedom.
    pub fn nv(self) -> usize {
        match self {
            JointKind::Free => 6,
            JointKind::Ball => 3,
            JointKind::Slide | JointKind::Hinge => 1,
        }
    }
}

/// A joint, attached to `body` and moving it relative to its parent.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Joint {
    /// Name (may be empty).
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// Body the joint belongs to.
    pub body: usize,
    /// Anchor in the body frame (m).
    pub pos: Vec3,
    /// Unit axis in the body frame (hinge, slide).
    pub axis: Vec3,
    /// Whether the range is enforced.
    pub limited: bool,
    /// Range (rad or m), meaningful when `limited`. (As in MuJoCo, the range of an unlimited
    /// hinge is kept as written, i.e. not converted from degrees.)
    pub range: [f64; 2],
    /// `ref`: the value of qpos in the model's reference configuration (rad or m).
    pub reference: f64,
    /// Spring rest position (rad or m).
    pub springref: f64,
    /// Spring stiffness (N·m/rad or N/m).
    pub stiffness: f64,
    /// Viscous damping (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Armature inertia added to the diagonal of the mass matrix (kg·m² or kg).
    pub armature: f64,
    /// Dry friction loss (N·m or N).
    pub frictionloss: f64,
    /// Limit margin.
    pub margin: f64,
    /// Limit `solref`.
    pub solref_limit: [f64; 2],
    /// Limit `solimp`.
    pub solimp_limit: [f64; 5],
    /// Address of this joint's first coordinate in qpos.
    pub qpos_adr: usize,
    /// Address of this joint's first DoF in qvel.
    pub dof_adr: usize,
}

/// Geom types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum GeomKind {
    /// Infinite plane (z-up in its frame); size = [half x, half y, grid spacing] for rendering.
    Plane,
    /// Height field; `Geom::hfield` names it.
    HField,
    /// `size` = `[radius]`.
    Sphere,
    /// `size` = `[radius, half-length]` along the frame's z.
    Capsule,
    /// `size` = `[rx, ry, rz]`.
    Ellipsoid,
    /// `size` = `[radius, half-length]` along z.
    Cylinder,
    /// `size` = `[half x, half y, half z]`.
    Box,
}

impl GeomKind {
    /// The MJCF `type` keyword (`plane`, `hfield`, `sphere`, `capsule`, `ellipsoid`,
    /// `cylinder`, `box`).
    pub fn mjcf_name(self) -> &'static str {
        match self {
            GeomKind::Plane => "plane",
            GeomKind::HField => "hfield",
            GeomKind::Sphere => "sphere",
            GeomKind::Capsule => "capsule",
            GeomKind::Ellipsoid => "ellipsoid",
            GeomKind::Cylinder => "cylinder",
            GeomKind::Box => "box",
        }
    }
}

/// A geom: collision shape and (when inertia comes from geoms) a mass contributor.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Geom {
    /// Name (may be empty).
    pub name: String,
    /// Type.
    pub kind: GeomKind,
    /// Body it belongs to (0 = world).
    pub body: usize,
    /// MuJoCo size triple (see [`GeomKind`]; unused entries are 0).
    pub size: Vec3,
    /// Position in the body frame (m).
    pub pos: Vec3,
    /// Orientation in the body frame.
    pub quat: Quat,
    /// The `fromto` this geom was written with, in the body frame, if any (kept for the writer).
    /// The loader also fills it in for a capsule or cylinder written with `pos`/`quat` when a
    /// segment exists that compiles back to exactly the same `pos`, `quat` and `size`, so that
    /// the canonical writer can write `fromto`. When it is `Some`, it (with `size[0]`) is what
    /// the writer writes and therefore what [`Model::recompile`] uses for the frame and length.
    pub fromto: Option<[f64; 6]>,
    /// Mass (kg) this geom contributes (from `mass`, or density × volume).
    pub mass: f64,
    /// Density (kg/m³) (default: 1000).
    pub density: f64,
    /// Sliding, torsional, rolling friction (default: [1, 0.005, 0.0001]).
    pub friction: Vec3,
    /// Contact type bits (default: 1).
    pub contype: u32,
    /// Contact affinity bits (default: 1).
    pub conaffinity: u32,
    /// Contact dimensionality: 1, 3, 4 or 6 (default: 3).
    pub condim: u32,
    /// Contact priority (default: 0).
    pub priority: i32,
    /// Contact margin (m) (default: 0).
    pub margin: f64,
    /// Contact gap (m) (default: 0).
    pub gap: f64,
    /// Contact `solref` (default: [0.02, 1]).
    pub solref: [f64; 2],
    /// Contact `solimp` (default: [0.9, 0.95, 0.001, 0.5, 2]).
    pub solimp: [f64; 5],
    /// Mixing weight for solref/solimp (default: 1).
    pub solmix: f64,
    /// Height field index when `kind == HField`.
    pub hfield: Option<usize>,
    /// RGBA colour (default: [0.5, 0.5, 0.5, 1]).
    pub rgba: [f64; 4],
    /// Material name, if any (kept for the writer).
    pub material: Option<String>,
    /// Visualisation group (default: 0).
    pub group: i32,
}

impl Geom {
    /// A massless, unnamed geom of `kind` on `body` at `pos` (identity orientation) with
    /// MuJoCo's default for every other attribute (the defaults documented on the fields).
    pub fn new(kind: GeomKind, body: usize, size: Vec3, pos: Vec3) -> Geom {
        Geom {
            name: String::new(),
            kind,
            body,
            size,
            pos,
            quat: QUAT_IDENTITY,
            fromto: None,
            mass: 0.0,
            density: 1000.0,
            friction: [1.0, 0.005, 0.0001],
            contype: 1,
            conaffinity: 1,
            condim: 3,
            priority: 0,
            margin: 0.0,
            gap: 0.0,
            solref: DEFAULT_SOLREF,
            solimp: DEFAULT_SOLIMP,
            solmix: 1.0,
            hfield: None,
            rgba: [0.5, 0.5, 0.5, 1.0],
            material: None,
            group: 0,
        }
    }
}

/// A site (a named frame; no dynamics).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Site {
    /// Name (may be empty).
    pub name: String,
    /// Body it belongs to.
    pub body: usize,
    /// Position in the body frame (m).
    pub pos: Vec3,
    /// Orientation in the body frame.
    pub quat: Quat,
    /// Other attributes as written (type, size, rgba, ...), for the writer.
    pub attrs: Vec<(String, String)>,
}

/// Actuator kinds we accept (both are direct torque/force motors).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ActuatorKind {
    /// `<motor>`.
    Motor,
    /// `<general>` with gaintype fixed, biastype none, dyntype none (i.e. a motor).
    General,
}

/// A motor on a hinge or slide joint, as MuJoCo's: actuator force =
/// clamp(clamp(ctrl, ctrlrange), forcerange) (gain 1), and the joint receives gear × that force.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Actuator {
    /// Name (may be empty).
    pub name: String,
    /// How it was written.
    pub kind: ActuatorKind,
    /// Transmission joint index.
    pub joint: usize,
    /// Gear (only the first component acts on a hinge or slide).
    pub gear: [f64; 6],
    /// Whether ctrl is clamped to `ctrlrange`.
    pub ctrllimited: bool,
    /// Control range.
    pub ctrlrange: [f64; 2],
    /// Whether the force is clamped to `forcerange`.
    pub forcelimited: bool,
    /// Force range (N·m or N).
    pub forcerange: [f64; 2],
}

/// A height field: elevation samples in [0, 1] scaled by `size`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HField {
    /// Name.
    pub name: String,
    /// `[radius_x, radius_y, elevation_z, base_z]` (m).
    pub size: [f64; 4],
    /// Number of rows (samples along y).
    pub nrow: usize,
    /// Number of columns (samples along x).
    pub ncol: usize,
    /// Row-major elevations in [0, 1] (nrow × ncol), row 0 at y = −radius_y, as MuJoCo stores
    /// them after loading.
    pub data: Vec<f32>,
    /// The `file` attribute as written (relative to the model file), if any.
    pub file: Option<String>,
}

/// An XML element kept verbatim (name, attributes in document order, children).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RawElement {
    /// Tag name.
    pub tag: String,
    /// Attributes in document order.
    pub attrs: Vec<(String, String)>,
    /// Child elements.
    pub children: Vec<RawElement>,
}

/// Elements with no effect on the dynamics, kept for the canonical writer.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Passthrough {
    /// `<visual>`, `<statistic>`, `<size>`, `<custom>`, `<keyframe>` and similar top-level
    /// sections; also a `compiler` and an `option` element (with a `flag` child) holding the
    /// settings the model has no field for but the writer must keep (directories, solver
    /// numerics, flags without effect on our dynamics).
    pub top_level: Vec<RawElement>,
    /// `<asset>` children other than height fields (textures, materials, meshes not used).
    pub assets: Vec<RawElement>,
    /// `<sensor>` children.
    pub sensors: Vec<RawElement>,
    /// Per body index: `<camera>` and `<light>` elements, in order (default classes expanded,
    /// camera orientations converted to `quat`).
    pub body_extras: Vec<Vec<RawElement>>,
}

impl Model {
    /// Number of bodies, world included.
    pub fn nbody(&self) -> usize {
        self.bodies.len()
    }

    /// Index of the body with this name.
    pub fn body_id(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index of the joint with this name.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the geom with this name.
    pub fn geom_id(&self, name: &str) -> Option<usize> {
        self.geoms.iter().position(|g| g.name == name)
    }

    /// Total mass of all bodies except the world (kg).
    pub fn total_mass(&self) -> f64 {
        // `fold` from +0: an empty `sum` of f64 is −0, printed as "-0.0000".
        self.bodies
            .iter()
            .skip(1)
            .fold(0.0, |total, b| total + b.mass)
    }
}
