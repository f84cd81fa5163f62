//! Compiled quantities against MuJoCo 4.0.1: the `model` blocks of the reference rollouts in
//! `tests/data/mjcf/reference/` (written by MuJoCo; 8 significant digits). Body masses, COM
//! frames and principal inertias must agree to a relative error of 1e-6, as must joints,
//! geoms, actuators and qpos0.

use std::path::PathBuf;

use serde_json::Value;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/data/mjcf")
}

fn close(ours: f64, theirs: f64) -> bool {
    (ours - theirs).abs() <= 1e-6 * theirs.abs() + 1e-12
}

struct Check {
    file: String,
    failures: Vec<String>,
    compared: usize,
}

impl Check {
    fn num(&mut self, what: &str, ours: f64, theirs: &Value) {
        self.compared += 1;
        let t = theirs.as_f64().unwrap_or(f64::NAN);
        if !close(ours, t) {
            self.failures
                .push(format!("{}: {what}: ours {ours}, MuJoCo {t}", self.file));
        }
    }
    fn vec(&mut self, what: &str, ours: &[f64], theirs: &Value) {
        let t = theirs.as_array().cloned().unwrap_or_default();
        if t.len() != ours.len() {
            self.failures.push(format!(
                "{}: {what}: length {} vs MuJoCo {}",
                self.file,
                ours.len(),
                t.len()
            ));
            return;
        }
        for (i, (o, tv)) in ours.iter().zip(&t).enumerate() {
            self.num(&format!("{what}[{i}]"), *o, tv);
        }
    }
    fn int(&mut self, what: &str, ours: usize, theirs: &Value) {
        self.compared += 1;
        if theirs.as_u64() != Some(ours as u64) {
            self.failures.push(format!(
                "{}: {what}: ours {ours}, MuJoCo {theirs}",
                self.file
            ));
        }
    }
    fn boolean(&mut self, what: &str, ours: bool, theirs: &Value) {
        self.compared += 1;
        if theirs.as_bool() != Some(ours) {
            self.failures.push(format!(
                "{}: {what}: ours {ours}, MuJoCo {theirs}",
                self.file
            ));
        }
    }
}

fn check_reference(name: &str) -> Check {
    let path = data_dir().join(format!("reference/{name}.model.json"));
    let text = std::fs::read_to_string(&path).expect("reference file");
    let doc: Value = serde_json::from_str(&text).expect("json");
    let xml = doc["xml"].as_str().expect("xml");
    // The robot files are ours too: the stored text must be the file we test elsewhere.
    if let Some(src) = doc["xml_source"].as_str()
        && let Some(file) = src.strip_prefix("gymnasium/envs/mujoco/assets/")
    {
        let copy = std::fs::read_to_string(data_dir().join("gymnasium").join(file)).unwrap();
        assert_eq!(copy, xml, "{file} differs from the reference's xml");
    }
    let m =
        mjcf::parse_str(xml, data_dir().join("gymnasium"), name).unwrap_or_else(|e| panic!("{e}"));
    let r = &doc["model"];
    let mut c = Check {
        file: name.to_string(),
        failures: Vec::new(),
        compared: 0,
    };
    c.int("nq", m.nq, &r["nq"]);
    c.int("nv", m.nv, &r["nv"]);
    c.int("nu", m.nu, &r["nu"]);
    c.int("nbody", m.nbody(), &r["nbody"]);
    c.int("njnt", m.joints.len(), &r["njnt"]);
    c.int("ngeom", m.geoms.len(), &r["ngeom"]);
    for (i, b) in m.bodies.iter().enumerate() {
        let tag = format!("body[{i}]");
        c.int(&format!("{tag}.parent"), b.parent, &r["body_parent"][i]);
        c.vec(&format!("{tag}.pos"), &b.pos, &r["body_pos"][i]);
        c.vec(&format!("{tag}.quat"), &b.quat, &r["body_quat"][i]);
        c.num(&format!("{tag}.mass"), b.mass, &r["body_mass"][i]);
        c.vec(
            &format!("{tag}.inertia"),
            &b.inertia,
            &r["body_inertia_principal"][i],
        );
        c.vec(&format!("{tag}.ipos"), &b.ipos, &r["body_ipos"][i]);
        c.vec(&format!("{tag}.iquat"), &b.iquat, &r["body_iquat"][i]);
        // The reference names unnamed bodies "<id>".
        let expected = r["body_names"][i].as_str().unwrap_or_default();
        if i > 0 && !expected.starts_with('<') {
            assert_eq!(b.name, expected);
        }
    }
    c.num("total_mass", m.total_mass(), &r["total_mass"]);
    for (i, j) in m.joints.iter().enumerate() {
        let tag = format!("joint[{}]", j.name);
        c.int(&format!("{tag}.body"), j.body, &r["joint_body"][i]);
        c.int(
            &format!("{tag}.qposadr"),
            j.qpos_adr,
            &r["joint_qposadr"][i],
        );
        c.int(&format!("{tag}.dofadr"), j.dof_adr, &r["joint_dofadr"][i]);
        c.vec(&format!("{tag}.axis"), &j.axis, &r["joint_axis"][i]);
        c.vec(&format!("{tag}.pos"), &j.pos, &r["joint_pos"][i]);
        c.boolean(&format!("{tag}.limited"), j.limited, &r["joint_limited"][i]);
        c.vec(&format!("{tag}.range"), &j.range, &r["joint_range"][i]);
        c.num(
            &format!("{tag}.stiffness"),
            j.stiffness,
            &r["joint_stiffness"][i],
        );
        let kind = match j.kind {
            mjcf::JointKind::Free => "free",
            mjcf::JointKind::Ball => "ball",
            mjcf::JointKind::Slide => "slide",
            mjcf::JointKind::Hinge => "hinge",
        };
        assert_eq!(Some(kind), r["joint_type"][i].as_str(), "{tag}");
        for d in j.dof_adr..j.dof_adr + j.kind.nv() {
            c.num(&format!("{tag}.damping"), j.damping, &r["dof_damping"][d]);
            c.num(
                &format!("{tag}.armature"),
                j.armature,
                &r["dof_armature"][d],
            );
            c.num(
                &format!("{tag}.frictionloss"),
                j.frictionloss,
                &r["dof_frictionloss"][d],
            );
        }
    }
    c.vec("qpos0", &m.qpos0, &r["qpos0"]);
    for (i, g) in m.geoms.iter().enumerate() {
        let tag = format!("geom[{i}]");
        c.int(&format!("{tag}.body"), g.body, &r["geom_body"][i]);
        c.vec(&format!("{tag}.size"), &g.size, &r["geom_size"][i]);
        c.vec(&format!("{tag}.pos"), &g.pos, &r["geom_pos"][i]);
        c.vec(&format!("{tag}.quat"), &g.quat, &r["geom_quat"][i]);
        c.vec(
            &format!("{tag}.friction"),
            &g.friction,
            &r["geom_friction"][i],
        );
        c.int(
            &format!("{tag}.contype"),
            g.contype as usize,
            &r["geom_contype"][i],
        );
        c.int(
            &format!("{tag}.conaffinity"),
            g.conaffinity as usize,
            &r["geom_conaffinity"][i],
        );
        c.int(
            &format!("{tag}.condim"),
            g.condim as usize,
            &r["geom_condim"][i],
        );
        c.num(&format!("{tag}.margin"), g.margin, &r["geom_margin"][i]);
        c.vec(&format!("{tag}.solref"), &g.solref, &r["geom_solref"][i]);
        c.vec(&format!("{tag}.solimp"), &g.solimp, &r["geom_solimp"][i]);
    }
    for (i, a) in m.actuators.iter().enumerate() {
        let tag = format!("actuator[{i}]");
        assert_eq!(
            Some(m.joints[a.joint].name.as_str()),
            r["actuator_joint"][i].as_str()
        );
        c.num(&format!("{tag}.gear"), a.gear[0], &r["actuator_gear"][i]);
        c.boolean(
            &format!("{tag}.ctrllimited"),
            a.ctrllimited,
            &r["actuator_ctrllimited"][i],
        );
        c.vec(
            &format!("{tag}.ctrlrange"),
            &a.ctrlrange,
            &r["actuator_ctrlrange"][i],
        );
    }
    c
}

#[test]
fn compiled_models_match_mujoco_reference() {
    let mut all = Vec::new();
    let mut compared = 0;
    for name in [
        "a_chain3_swing",
        "b_chain3_torque",
        "c_hopper_zero",
        "e_swimmer_wave",
        "f_ant_zero",
    ] {
        let c = check_reference(name);
        compared += c.compared;
        all.extend(c.failures);
    }
    assert!(compared > 500, "only {compared} quantities compared");
    assert!(
        all.is_empty(),
        "{} mismatches:\n{}",
        all.len(),
        all.join("\n")
    );
}
