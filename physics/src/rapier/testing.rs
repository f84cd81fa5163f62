//! Hand-built models for the backend's unit tests (no XML parser needed).

use mjcf::{
    Actuator, ActuatorKind, Body, Compiler, DEFAULT_SOLIMP, DEFAULT_SOLREF, Geom, GeomKind,
    InertiaFromGeom, Joint, JointKind, Model, Passthrough, QUAT_IDENTITY, SimOption,
};

/// Builds a [`Model`] piece by piece.
pub(crate) struct ModelBuilder {
    model: Model,
}

impl ModelBuilder {
    /// An empty world with gravity −9.81 z and this time step.
    pub(crate) fn new(timestep: f64) -> Self {
        let world = Body {
            name: "world".into(),
            parent: 0,
            pos: [0.0; 3],
            quat: QUAT_IDENTITY,
            mass: 0.0,
            ipos: [0.0; 3],
            iquat: QUAT_IDENTITY,
            inertia: [0.0; 3],
            explicit_inertial: false,
            joints: vec![],
            geoms: vec![],
            sites: vec![],
            children: vec![],
            gravcomp: 0.0,
        };
        ModelBuilder {
            model: Model {
                name: "test".into(),
                compiler: Compiler {
                    inertia_from_geom: InertiaFromGeom::Auto,
                    autolimits: true,
                    settotalmass: None,
                },
                option: SimOption {
                    timestep,
                    ..SimOption::default()
                },
                bodies: vec![world],
                joints: vec![],
                geoms: vec![],
                sites: vec![],
                actuators: vec![],
                hfields: vec![],
                contact_excludes: vec![],
                nq: 0,
                nv: 0,
                nu: 0,
                qpos0: vec![],
                passthrough: Passthrough::default(),
                source: Default::default(),
            },
        }
    }

    /// Mutable access to the option block.
    pub(crate) fn option(&mut self) -> &mut SimOption {
        &mut self.model.option
    }

    /// Adds a body; returns its index.
    pub(crate) fn body(
        &mut self,
        parent: usize,
        pos: [f64; 3],
        mass: f64,
        inertia: [f64; 3],
        ipos: [f64; 3],
    ) -> usize {
        let i = self.model.bodies.len();
        self.model.bodies.push(Body {
            name: format!("b{i}"),
            parent,
            pos,
            quat: QUAT_IDENTITY,
            mass,
            ipos,
            iquat: QUAT_IDENTITY,
            inertia,
            explicit_inertial: true,
            joints: vec![],
            geoms: vec![],
            sites: vec![],
            children: vec![],
            gravcomp: 0.0,
        });
        self.model.bodies[parent].children.push(i);
        i
    }

    /// Adds a joint to `body`; returns its index.
    pub(crate) fn joint(
        &mut self,
        body: usize,
        kind: JointKind,
        axis: [f64; 3],
        pos: [f64; 3],
    ) -> usize {
        let j = self.model.joints.len();
        let qpos_adr = self.model.nq;
        let dof_adr = self.model.nv;
        self.model.nq += kind.nq();
        self.model.nv += kind.nv();
        match kind {
            JointKind::Free => {
                let b = &self.model.bodies[body];
                self.model.qpos0.extend_from_slice(&b.pos);
                self.model.qpos0.extend_from_slice(&b.quat);
            }
            JointKind::Ball => self.model.qpos0.extend_from_slice(&QUAT_IDENTITY),
            _ => self.model.qpos0.push(0.0),
        }
        self.model.joints.push(Joint {
            name: format!("j{j}"),
            kind,
            body,
            pos,
            axis,
            limited: false,
            range: [0.0, 0.0],
            reference: 0.0,
            springref: 0.0,
            stiffness: 0.0,
            damping: 0.0,
            armature: 0.0,
            frictionloss: 0.0,
            margin: 0.0,
            solref_limit: DEFAULT_SOLREF,
            solimp_limit: DEFAULT_SOLIMP,
            qpos_adr,
            dof_adr,
        });
        self.model.bodies[body].joints.push(j);
        j
    }

    /// Mutable access to a joint (limits, damping, ...).
    pub(crate) fn joint_mut(&mut self, j: usize) -> &mut Joint {
        &mut self.model.joints[j]
    }

    /// Adds a geom; returns its index.
    pub(crate) fn geom(
        &mut self,
        body: usize,
        kind: GeomKind,
        size: [f64; 3],
        pos: [f64; 3],
    ) -> usize {
        let g = self.model.geoms.len();
        self.model.geoms.push(Geom {
            name: format!("g{g}"),
            ..Geom::new(kind, body, size, pos)
        });
        self.model.bodies[body].geoms.push(g);
        g
    }

    /// Mutable access to a geom.
    pub(crate) fn geom_mut(&mut self, g: usize) -> &mut Geom {
        &mut self.model.geoms[g]
    }

    /// Adds a motor on `joint` with this gear.
    pub(crate) fn motor(&mut self, joint: usize, gear: f64) -> usize {
        let a = self.model.actuators.len();
        self.model.actuators.push(Actuator {
            name: format!("a{a}"),
            kind: ActuatorKind::Motor,
            joint,
            gear: [gear, 0.0, 0.0, 0.0, 0.0, 0.0],
            ctrllimited: false,
            ctrlrange: [0.0, 0.0],
            forcelimited: false,
            forcerange: [0.0, 0.0],
        });
        self.model.nu += 1;
        a
    }

    /// The finished model.
    pub(crate) fn build(self) -> Model {
        self.model
    }
}
