//! The backend's compiled, immutable view of an [`mjcf::Model`]: flat per-body, per-joint,
//! per-DoF and per-geom arrays, the DoF tree (`dof_parent`), the sparsity pattern of the
//! tree-sparse mass matrix, and the validation that turns a model we cannot simulate into a
//! clear [`SimError`] at build time.
//!
//! DoF tree: the parent of a body's first DoF is the last DoF of its nearest ancestor body that
//! has DoFs; the other DoFs of a body (several joints, or the 3/6 of a ball/free joint) chain
//! to the previous one. The mass matrix row of DoF `i` holds the columns of its ancestors in
//! increasing order followed by the diagonal (MuJoCo's `M_rowadr`/`M_rownnz`/`M_colind`).

use mjcf::{ActuatorKind, Cone, GeomKind, Integrator, JointKind, Model};

use super::spatial::{Q4, V3, norm3};
use crate::sim::{Backend, SimError};

/// "No index" marker for optional indices stored in `usize` arrays.
pub const NONE: usize = usize::MAX;

/// A joint, flattened.
#[derive(Debug, Clone)]
pub struct JointInfo {
    pub kind: JointKind,
    pub qadr: usize,
    pub dadr: usize,
    pub axis: V3,
    pub pos: V3,
    pub limited: bool,
    pub range: [f64; 2],
    pub margin: f64,
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
    pub stiffness: f64,
}

/// A geom, flattened.
#[derive(Debug, Clone)]
pub struct GeomInfo {
    pub kind: GeomKind,
    pub body: usize,
    pub size: V3,
    pub pos: V3,
    pub quat: Q4,
    /// Bounding-sphere radius about the geom centre (0 for planes and height fields).
    pub rbound: f64,
    pub contype: u32,
    pub conaffinity: u32,
    pub condim: usize,
    pub priority: i32,
    pub margin: f64,
    pub gap: f64,
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
    pub solmix: f64,
    pub friction: V3,
    pub hfield: usize,
}

/// A motor, flattened.
#[derive(Debug, Clone)]
pub struct ActuatorInfo {
    pub dof: usize,
    pub gear: f64,
    pub ctrllimited: bool,
    pub ctrlrange: [f64; 2],
    pub forcelimited: bool,
    pub forcerange: [f64; 2],
}

/// The compiled model.
#[derive(Debug, Clone)]
pub struct Layout {
    pub nbody: usize,
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub body_parent: Vec<usize>,
    /// The ancestor that is a child of the world (the tree root); 0 for the world.
    pub body_root: Vec<usize>,
    /// The nearest ancestor-or-self with joints (0 when welded to the world).
    pub body_weld: Vec<usize>,
    pub body_jnt_start: Vec<usize>,
    pub body_jnt_num: Vec<usize>,
    pub body_dof_start: Vec<usize>,
    pub body_dof_num: Vec<usize>,
    /// Last DoF of the body or of its nearest ancestor with DoFs ([`NONE`] if none): the start
    /// of the walk over every DoF that moves the body.
    pub body_last_dof: Vec<usize>,
    pub body_pos: Vec<V3>,
    pub body_quat: Vec<Q4>,
    pub body_mass: Vec<f64>,
    pub body_inertia: Vec<V3>,
    pub body_ipos: Vec<V3>,
    pub body_iquat: Vec<Q4>,
    pub body_subtree_mass: Vec<f64>,
    pub body_gravcomp: Vec<f64>,
    /// Whether any body has gravity compensation.
    pub has_gravcomp: bool,
    pub jnt: Vec<JointInfo>,
    pub dof_body: Vec<usize>,
    pub dof_jnt: Vec<usize>,
    /// Parent DoF in the DoF tree, [`NONE`] for a DoF with no ancestors.
    pub dof_parent: Vec<usize>,
    pub dof_armature: Vec<f64>,
    pub dof_damping: Vec<f64>,
    pub dof_frictionloss: Vec<f64>,
    pub m_rowadr: Vec<usize>,
    pub m_rownnz: Vec<usize>,
    pub m_colind: Vec<usize>,
    /// Number of stored mass-matrix entries.
    pub nc: usize,
    pub qpos0: Vec<f64>,
    pub qpos_spring: Vec<f64>,
    pub geoms: Vec<GeomInfo>,
    /// Highest elevation of each height field above its frame, `size[2] · max(data)` (m).
    pub hfield_zmax: Vec<f64>,
    pub actuators: Vec<ActuatorInfo>,
    pub timestep: f64,
    pub gravity: V3,
    pub density: f64,
    pub viscosity: f64,
    pub wind: V3,
    pub integrator: Integrator,
    pub impratio: f64,
    pub iterations: usize,
    pub tolerance: f64,
    pub disable_contact: bool,
    /// Whether the Euler integrator must treat damping implicitly (any DoF damping > 0).
    pub any_damping: bool,
    /// Whether any joint has a spring.
    pub any_stiffness: bool,
    /// Whether any DoF has dry friction.
    pub any_frictionloss: bool,
    /// Whether any joint is limited (and limits are enabled).
    pub any_limit: bool,
}

fn unsupported(what: impl Into<String>) -> SimError {
    SimError::Unsupported {
        backend: Backend::Articulated,
        what: what.into(),
    }
}

fn named(kind: &str, name: &str, index: usize) -> String {
    if name.is_empty() {
        format!("{kind} #{index}")
    } else {
        format!("{kind} `{name}`")
    }
}

fn finite(values: &[f64], what: impl Fn() -> String) -> Result<(), SimError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::InvalidModel(format!("{} is not finite", what())))
    }
}

/// Bounding-sphere radius of a geom about its centre.
pub(crate) fn geom_rbound(kind: GeomKind, s: V3) -> f64 {
    match kind {
        GeomKind::Plane | GeomKind::HField => 0.0,
        GeomKind::Sphere => s[0],
        GeomKind::Capsule => s[0] + s[1],
        GeomKind::Cylinder => (s[0] * s[0] + s[1] * s[1]).sqrt(),
        GeomKind::Ellipsoid => s[0].max(s[1]).max(s[2]),
        GeomKind::Box => norm3(s),
    }
}

impl Layout {
    /// Compiles and validates `model`.
    pub fn new(model: &Model) -> Result<Layout, SimError> {
        let nbody = model.bodies.len();
        if nbody == 0 || model.bodies[0].parent != 0 {
            return Err(SimError::InvalidModel(
                "the model has no world body at index 0".into(),
            ));
        }
        let opt = &model.option;
        check_option(opt)?;
        let tree = body_tree(model)?;
        let dofs = dof_layout(model, &tree)?;
        let (m_rowadr, m_rownnz, m_colind) = mass_sparsity(&dofs.dof_parent);
        let nc = m_colind.len();
        let (body_mass, body_subtree_mass) = subtree_masses(model, &tree, &dofs)?;
        let geoms = geom_infos(model, &tree.weld)?;
        check_hfields(model)?;
        let actuators = actuator_infos(model)?;
        check_excludes(model)?;

        let any_damping = dofs.dof_damping.iter().any(|&d| d > 0.0);
        let any_stiffness = dofs.jnt.iter().any(|j| j.stiffness != 0.0);
        let any_frictionloss = dofs.dof_frictionloss.iter().any(|&f| f > 0.0);
        let any_limit = !opt.disable_limit && dofs.jnt.iter().any(|j| j.limited);
        let body_gravcomp: Vec<f64> = model.bodies.iter().map(|b| b.gravcomp).collect();
        let has_gravcomp = !opt.disable_gravity && body_gravcomp.iter().any(|&g| g != 0.0);
        Ok(Layout {
            nbody,
            nq: dofs.nq,
            nv: dofs.nv,
            nu: actuators.len(),
            body_parent: tree.parent,
            body_root: tree.root,
            body_weld: tree.weld,
            body_jnt_start: tree.jnt_start,
            body_jnt_num: tree.jnt_num,
            body_dof_start: dofs.body_dof_start,
            body_dof_num: dofs.body_dof_num,
            body_last_dof: dofs.body_last_dof,
            body_pos: model.bodies.iter().map(|b| b.pos).collect(),
            body_quat: model.bodies.iter().map(|b| b.quat).collect(),
            body_mass,
            body_inertia: model.bodies.iter().map(|b| b.inertia).collect(),
            body_ipos: model.bodies.iter().map(|b| b.ipos).collect(),
            body_iquat: model.bodies.iter().map(|b| b.iquat).collect(),
            body_subtree_mass,
            body_gravcomp,
            has_gravcomp,
            jnt: dofs.jnt,
            dof_body: dofs.dof_body,
            dof_jnt: dofs.dof_jnt,
            dof_parent: dofs.dof_parent,
            dof_armature: dofs.dof_armature,
            dof_damping: dofs.dof_damping,
            dof_frictionloss: dofs.dof_frictionloss,
            m_rowadr,
            m_rownnz,
            m_colind,
            nc,
            qpos0: model.qpos0.clone(),
            qpos_spring: dofs.qpos_spring,
            geoms,
            hfield_zmax: model
                .hfields
                .iter()
                .map(|h| h.size[2] * h.data.iter().fold(0.0f64, |m, &v| m.max(v as f64)))
                .collect(),
            actuators,
            timestep: opt.timestep,
            gravity: if opt.disable_gravity {
                [0.0; 3]
            } else {
                opt.gravity
            },
            density: opt.density,
            viscosity: opt.viscosity,
            wind: opt.wind,
            integrator: opt.integrator,
            impratio: opt.impratio,
            iterations: opt.iterations.max(1),
            tolerance: opt.tolerance,
            disable_contact: opt.disable_contact,
            any_damping,
            any_stiffness,
            any_frictionloss,
            any_limit,
        })
    }
}

/// Checks the `<option>` values and rejects the options we do not implement.
fn check_option(opt: &mjcf::SimOption) -> Result<(), SimError> {
    finite(
        &[opt.timestep, opt.density, opt.viscosity, opt.impratio],
        || "an <option> value".into(),
    )?;
    finite(&opt.gravity, || "option gravity".into())?;
    finite(&opt.wind, || "option wind".into())?;
    if opt.timestep <= 0.0 {
        return Err(SimError::InvalidModel(format!(
            "option timestep must be positive (got {})",
            opt.timestep
        )));
    }
    if opt.cone == Cone::Elliptic {
        return Err(unsupported(
            "<option cone=\"elliptic\"> (only the pyramidal friction cone is implemented)",
        ));
    }
    match opt.integrator {
        Integrator::Euler | Integrator::Rk4 => {}
        Integrator::Implicit | Integrator::ImplicitFast => {
            return Err(unsupported(
                "<option integrator=\"implicit\"/\"implicitfast\"> (use Euler or RK4)",
            ));
        }
    }
    Ok(())
}

/// The body tree: parents, roots, welds and each body's joint range.
struct BodyTree {
    parent: Vec<usize>,
    root: Vec<usize>,
    weld: Vec<usize>,
    jnt_start: Vec<usize>,
    jnt_num: Vec<usize>,
}

/// Builds the body tree, checking every body's values and that its joints are contiguous.
fn body_tree(model: &Model) -> Result<BodyTree, SimError> {
    let nbody = model.bodies.len();
    let mut t = BodyTree {
        parent: vec![0; nbody],
        root: vec![0; nbody],
        weld: vec![0; nbody],
        jnt_start: vec![0; nbody],
        jnt_num: vec![0; nbody],
    };
    for (i, b) in model.bodies.iter().enumerate().skip(1) {
        let bname = || named("body", &b.name, i);
        check_body(b, i, &bname)?;
        t.parent[i] = b.parent;
        t.root[i] = if b.parent == 0 { i } else { t.root[b.parent] };
        // joints: contiguous and increasing
        if let Some(&first) = b.joints.first() {
            for (k, &j) in b.joints.iter().enumerate() {
                if j != first + k || j >= model.joints.len() {
                    return Err(SimError::InvalidModel(format!(
                        "the joints of {} are not stored contiguously",
                        bname()
                    )));
                }
            }
            t.jnt_start[i] = first;
            t.jnt_num[i] = b.joints.len();
        } else {
            t.jnt_start[i] = if i > 0 {
                t.jnt_start[i - 1] + t.jnt_num[i - 1]
            } else {
                0
            };
        }
        t.weld[i] = if t.jnt_num[i] > 0 {
            i
        } else {
            t.weld[b.parent]
        };
    }
    Ok(t)
}

/// Checks body `i`'s parent order and that its pose and inertia are finite and non-negative.
fn check_body(b: &mjcf::Body, i: usize, bname: &dyn Fn() -> String) -> Result<(), SimError> {
    if b.parent >= i {
        return Err(SimError::InvalidModel(format!(
            "{} has parent {} which does not precede it",
            bname(),
            b.parent
        )));
    }
    finite(&b.pos, bname)?;
    finite(&b.quat, bname)?;
    finite(&b.ipos, bname)?;
    finite(&b.iquat, bname)?;
    finite(&b.inertia, bname)?;
    finite(&[b.mass, b.gravcomp], bname)?;
    if b.mass < 0.0 || b.inertia.iter().any(|&v| v < 0.0) {
        return Err(SimError::InvalidModel(format!(
            "{} has negative mass or inertia",
            bname()
        )));
    }
    Ok(())
}

/// Joints, DoFs and their per-body ranges, laid out as MuJoCo does.
struct Dofs {
    jnt: Vec<JointInfo>,
    nq: usize,
    nv: usize,
    dof_body: Vec<usize>,
    dof_jnt: Vec<usize>,
    dof_parent: Vec<usize>,
    dof_armature: Vec<f64>,
    dof_damping: Vec<f64>,
    dof_frictionloss: Vec<f64>,
    qpos_spring: Vec<f64>,
    body_dof_start: Vec<usize>,
    body_dof_num: Vec<usize>,
    body_last_dof: Vec<usize>,
}

/// Lays out joints and DoFs body by body, checked against MuJoCo's layout.
fn dof_layout(model: &Model, tree: &BodyTree) -> Result<Dofs, SimError> {
    let nbody = model.bodies.len();
    let mut d = Dofs {
        jnt: Vec::with_capacity(model.joints.len()),
        nq: 0,
        nv: 0,
        dof_body: Vec::new(),
        dof_jnt: Vec::new(),
        dof_parent: Vec::new(),
        dof_armature: Vec::new(),
        dof_damping: Vec::new(),
        dof_frictionloss: Vec::new(),
        qpos_spring: model.qpos0.clone(),
        body_dof_start: vec![0; nbody],
        body_dof_num: vec![0; nbody],
        // last DoF of each body's nearest DoF-carrying ancestor-or-self
        body_last_dof: vec![NONE; nbody],
    };
    let mut expected_joint = 0usize;
    for i in 1..nbody {
        let parent_last = d.body_last_dof[tree.parent[i]];
        d.body_dof_start[i] = d.nv;
        let mut prev = parent_last;
        for j in tree.jnt_start[i]..tree.jnt_start[i] + tree.jnt_num[i] {
            let jm = &model.joints[j];
            if j != expected_joint {
                return Err(SimError::InvalidModel(format!(
                    "{} is out of body order (joints must be stored body by body)",
                    named("joint", &jm.name, j)
                )));
            }
            expected_joint += 1;
            let axis = check_joint(jm, j, i, d.nq, d.nv, tree)?;
            d.push_joint(jm, j, i, axis, &mut prev);
        }
        d.body_dof_num[i] = d.nv - d.body_dof_start[i];
        d.body_last_dof[i] = prev;
    }
    check_dof_sizes(model, &d, expected_joint)?;
    Ok(d)
}

impl Dofs {
    /// Appends joint `j` of body `i` and its DoFs (`prev` is the last DoF so far).
    fn push_joint(&mut self, jm: &mjcf::Joint, j: usize, i: usize, axis: V3, prev: &mut usize) {
        match jm.kind {
            JointKind::Hinge | JointKind::Slide => self.qpos_spring[self.nq] = jm.springref,
            JointKind::Free | JointKind::Ball => {}
        }
        self.jnt.push(JointInfo {
            kind: jm.kind,
            qadr: self.nq,
            dadr: self.nv,
            axis,
            pos: jm.pos,
            limited: jm.limited,
            range: jm.range,
            margin: jm.margin,
            solref: jm.solref_limit,
            solimp: jm.solimp_limit,
            stiffness: jm.stiffness,
        });
        for _ in 0..jm.kind.nv() {
            self.dof_body.push(i);
            self.dof_jnt.push(j);
            self.dof_parent.push(*prev);
            self.dof_armature.push(jm.armature);
            self.dof_damping.push(jm.damping);
            self.dof_frictionloss.push(jm.frictionloss);
            *prev = self.nv;
            self.nv += 1;
        }
        self.nq += jm.kind.nq();
    }
}

/// Checks joint `j` (listed by body `i`, expected at qpos/qvel address `nq`/`nv`); returns
/// its unit axis.
fn check_joint(
    jm: &mjcf::Joint,
    j: usize,
    i: usize,
    nq: usize,
    nv: usize,
    tree: &BodyTree,
) -> Result<V3, SimError> {
    let jname = || named("joint", &jm.name, j);
    if jm.body != i {
        return Err(SimError::InvalidModel(format!(
            "{} belongs to body {} but is listed by body {i}",
            jname(),
            jm.body
        )));
    }
    if jm.qpos_adr != nq || jm.dof_adr != nv {
        return Err(SimError::InvalidModel(format!(
            "{} has qpos/qvel address {}/{} where MuJoCo's layout puts {nq}/{nv}",
            jname(),
            jm.qpos_adr,
            jm.dof_adr
        )));
    }
    check_joint_values(jm, &jname)?;
    let mut axis = jm.axis;
    if matches!(jm.kind, JointKind::Hinge | JointKind::Slide) {
        let n = norm3(axis);
        if n < 1e-10 {
            return Err(SimError::InvalidModel(format!(
                "{} has a zero axis",
                jname()
            )));
        }
        axis = [axis[0] / n, axis[1] / n, axis[2] / n];
    }
    if jm.kind == JointKind::Free {
        if tree.parent[i] != 0 {
            return Err(unsupported(format!(
                "free {} in a nested body (free joints must be on children of the world)",
                jname()
            )));
        }
        if tree.jnt_num[i] != 1 {
            return Err(unsupported(format!(
                "free {} combined with other joints on one body",
                jname()
            )));
        }
    }
    Ok(axis)
}

/// Checks that a joint's values are finite and its armature, damping and friction loss
/// non-negative.
fn check_joint_values(jm: &mjcf::Joint, jname: &dyn Fn() -> String) -> Result<(), SimError> {
    finite(&jm.pos, jname)?;
    finite(&jm.axis, jname)?;
    finite(
        &[
            jm.reference,
            jm.springref,
            jm.stiffness,
            jm.damping,
            jm.armature,
            jm.frictionloss,
            jm.margin,
            jm.range[0],
            jm.range[1],
        ],
        jname,
    )?;
    if jm.armature < 0.0 || jm.damping < 0.0 || jm.frictionloss < 0.0 {
        return Err(SimError::InvalidModel(format!(
            "{} has negative armature, damping or frictionloss",
            jname()
        )));
    }
    Ok(())
}

/// Checks that every joint was laid out and that the model's sizes agree with the layout.
fn check_dof_sizes(model: &Model, d: &Dofs, expected_joint: usize) -> Result<(), SimError> {
    let (nq, nv) = (d.nq, d.nv);
    if expected_joint != model.joints.len() {
        return Err(SimError::InvalidModel(format!(
            "{} joints are not attached to any body",
            model.joints.len() - expected_joint
        )));
    }
    if nq != model.nq || nv != model.nv || model.qpos0.len() != nq {
        return Err(SimError::InvalidModel(format!(
            "model sizes nq={} nv={} (qpos0 {}) disagree with its joints (nq={nq}, nv={nv})",
            model.nq,
            model.nv,
            model.qpos0.len()
        )));
    }
    finite(&model.qpos0, || "qpos0".into())
}

/// Mass matrix sparsity (row addresses, row lengths, column indices): each row holds the
/// DoF's ancestors in increasing order, then the diagonal.
fn mass_sparsity(dof_parent: &[usize]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let nv = dof_parent.len();
    let mut m_rowadr = Vec::with_capacity(nv);
    let mut m_rownnz = Vec::with_capacity(nv);
    let mut m_colind = Vec::new();
    for i in 0..nv {
        let mut anc = Vec::new();
        let mut j = dof_parent[i];
        while j != NONE {
            anc.push(j);
            j = dof_parent[j];
        }
        anc.reverse();
        m_rowadr.push(m_colind.len());
        m_rownnz.push(anc.len() + 1);
        m_colind.extend(anc);
        m_colind.push(i);
    }
    (m_rowadr, m_rownnz, m_colind)
}

/// Body masses and subtree masses; a body that moves must have mass somewhere below it.
fn subtree_masses(
    model: &Model,
    tree: &BodyTree,
    dofs: &Dofs,
) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let nbody = model.bodies.len();
    let body_mass: Vec<f64> = model.bodies.iter().map(|b| b.mass).collect();
    let mut body_subtree_mass = body_mass.clone();
    for i in (1..nbody).rev() {
        let p = tree.parent[i];
        body_subtree_mass[p] += body_subtree_mass[i];
    }
    for i in 1..nbody {
        if dofs.body_dof_num[i] > 0 && body_subtree_mass[i] < 1e-12 {
            return Err(SimError::InvalidModel(format!(
                "{} has joints but no mass in its subtree",
                named("body", &model.bodies[i].name, i)
            )));
        }
    }
    Ok((body_mass, body_subtree_mass))
}

/// Checks and compiles every geom (`body_weld` tells which bodies are welded to the world).
fn geom_infos(model: &Model, body_weld: &[usize]) -> Result<Vec<GeomInfo>, SimError> {
    let mut geoms = Vec::with_capacity(model.geoms.len());
    for (gi, g) in model.geoms.iter().enumerate() {
        let hfield = check_geom(model, gi, g, body_weld)?;
        geoms.push(GeomInfo {
            kind: g.kind,
            body: g.body,
            size: g.size,
            pos: g.pos,
            quat: g.quat,
            rbound: geom_rbound(g.kind, g.size),
            contype: g.contype,
            conaffinity: g.conaffinity,
            condim: g.condim as usize,
            priority: g.priority,
            margin: g.margin,
            gap: g.gap,
            solref: g.solref,
            solimp: g.solimp,
            solmix: g.solmix,
            friction: g.friction,
            hfield,
        });
    }
    Ok(geoms)
}

/// Checks geom `gi`; returns its height field index ([`NONE`] for other kinds).
fn check_geom(
    model: &Model,
    gi: usize,
    g: &mjcf::Geom,
    body_weld: &[usize],
) -> Result<usize, SimError> {
    let gname = || named("geom", &g.name, gi);
    finite(&g.size, gname)?;
    finite(&g.pos, gname)?;
    finite(&g.quat, gname)?;
    finite(&g.friction, gname)?;
    finite(&g.solref, gname)?;
    finite(&g.solimp, gname)?;
    finite(&[g.margin, g.gap, g.solmix], gname)?;
    if g.body >= model.bodies.len() {
        return Err(SimError::InvalidModel(format!(
            "{} belongs to body {} which does not exist",
            gname(),
            g.body
        )));
    }
    let hfield = match (g.kind, g.hfield) {
        (GeomKind::HField, Some(h)) if h < model.hfields.len() => h,
        (GeomKind::HField, _) => {
            return Err(SimError::InvalidModel(format!(
                "{} is a height field without a valid hfield",
                gname()
            )));
        }
        _ => NONE,
    };
    if matches!(g.kind, GeomKind::Plane | GeomKind::HField) && g.body != 0 {
        let world_welded = body_weld[g.body] == 0;
        if !world_welded {
            return Err(unsupported(format!(
                "{} is a plane or height field on a moving body",
                gname()
            )));
        }
    }
    check_geom_size_condim(g, &gname)?;
    Ok(hfield)
}

/// Checks that the sizes a geom's type uses are positive and its condim is valid.
fn check_geom_size_condim(g: &mjcf::Geom, gname: &dyn Fn() -> String) -> Result<(), SimError> {
    let needed = match g.kind {
        GeomKind::Plane | GeomKind::HField => 0,
        GeomKind::Sphere => 1,
        GeomKind::Capsule | GeomKind::Cylinder => 2,
        GeomKind::Ellipsoid | GeomKind::Box => 3,
    };
    if g.size[..needed].iter().any(|&s| s <= 0.0) {
        return Err(SimError::InvalidModel(format!(
            "{} has a non-positive size {:?}",
            gname(),
            g.size
        )));
    }
    if !matches!(g.condim, 1 | 3 | 4 | 6) {
        return Err(SimError::InvalidModel(format!(
            "{} has condim {} (must be 1, 3, 4 or 6)",
            gname(),
            g.condim
        )));
    }
    Ok(())
}

/// Checks every height field's sample count and size.
fn check_hfields(model: &Model) -> Result<(), SimError> {
    for h in &model.hfields {
        if h.nrow < 2 || h.ncol < 2 || h.data.len() != h.nrow * h.ncol {
            return Err(SimError::InvalidModel(format!(
                "hfield `{}` has {}×{} samples but {} values (needs at least 2×2)",
                h.name,
                h.nrow,
                h.ncol,
                h.data.len()
            )));
        }
        if h.size.iter().any(|v| !v.is_finite()) || h.size[0] <= 0.0 || h.size[1] <= 0.0 {
            return Err(SimError::InvalidModel(format!(
                "hfield `{}` has an invalid size {:?}",
                h.name, h.size
            )));
        }
    }
    Ok(())
}

/// Checks and compiles every actuator (motors on hinge and slide joints).
fn actuator_infos(model: &Model) -> Result<Vec<ActuatorInfo>, SimError> {
    let mut actuators = Vec::with_capacity(model.actuators.len());
    for (ai, a) in model.actuators.iter().enumerate() {
        let aname = || named("actuator", &a.name, ai);
        match a.kind {
            ActuatorKind::Motor | ActuatorKind::General => {}
        }
        let Some(jm) = model.joints.get(a.joint) else {
            return Err(SimError::InvalidModel(format!(
                "{} drives joint {} which does not exist",
                aname(),
                a.joint
            )));
        };
        if !matches!(jm.kind, JointKind::Hinge | JointKind::Slide) {
            return Err(unsupported(format!(
                "{} on a {:?} joint (motors drive hinge and slide joints)",
                aname(),
                jm.kind
            )));
        }
        finite(&a.gear, aname)?;
        finite(&a.ctrlrange, aname)?;
        finite(&a.forcerange, aname)?;
        actuators.push(ActuatorInfo {
            dof: jm.dof_adr,
            gear: a.gear[0],
            ctrllimited: a.ctrllimited,
            ctrlrange: a.ctrlrange,
            forcelimited: a.forcelimited,
            forcerange: a.forcerange,
        });
    }
    if model.nu != actuators.len() {
        return Err(SimError::InvalidModel(format!(
            "model nu = {} but it has {} actuators",
            model.nu,
            actuators.len()
        )));
    }
    Ok(actuators)
}

/// Checks that every `<contact><exclude>` names existing bodies.
fn check_excludes(model: &Model) -> Result<(), SimError> {
    let nbody = model.bodies.len();
    for &(b1, b2) in &model.contact_excludes {
        if b1 >= nbody || b2 >= nbody {
            return Err(SimError::InvalidModel(format!(
                "<contact><exclude> names body {} which does not exist",
                b1.max(b2)
            )));
        }
    }
    Ok(())
}
