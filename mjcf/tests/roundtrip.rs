//! The canonical writer: parse → write → parse gives an equal model (exactly), write is
//! idempotent byte for byte, the hash is stable, and recompiling an unedited model changes
//! nothing. Checked on every loadable corpus file.

mod common;

use common::*;

#[test]
fn parse_write_parse_is_exact_and_write_is_idempotent() {
    let files = loadable();
    assert!(files.len() >= 10);
    let mut problems = Vec::new();
    for f in &files {
        let name = rel(f);
        let m = mjcf::parse_file(f).unwrap();
        let text = mjcf::write(&m);
        let dir = f.parent().unwrap();
        let m2 = match mjcf::parse_str(&text, dir, &format!("canon({name})")) {
            Ok(m2) => m2,
            Err(e) => {
                problems.push(format!(
                    "{name}: canonical output does not load: {e}\n{text}"
                ));
                continue;
            }
        };
        if m2 != m {
            problems.push(format!(
                "{name}: parse(write(m)) != m: {}",
                common::first_difference(&m, &m2)
            ));
        }
        let text2 = mjcf::write(&m2);
        if text2 != text {
            problems.push(format!("{name}: write is not idempotent"));
        }
        if mjcf::canonical_hash(&m) != mjcf::canonical_hash(&m2) {
            problems.push(format!("{name}: hash changed"));
        }
        match m.recompile() {
            Ok(r) if r == m => {}
            Ok(r) => problems.push(format!(
                "{name}: recompile changed the model: {}",
                common::first_difference(&m, &r)
            )),
            Err(e) => problems.push(format!("{name}: recompile failed: {e}")),
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n\n"));
}

#[test]
fn hash_ignores_formatting_and_classes() {
    let with_classes = r#"<mujoco model="m">
      <default><geom density="500"/><default class="leg"><joint damping="2"/></default></default>
      <worldbody><body name="a" pos="0 0 1"><joint name="j" class="leg"/><geom type="capsule" size=".05" fromto="0 0 0 0 0 -.5"/></body></worldbody>
      <actuator><motor joint="j" gear="10"/></actuator></mujoco>"#;
    let expanded = r#"<mujoco model="m"><worldbody>
        <body name="a" pos="0 0 1">
          <joint name="j" damping="2"/>
          <geom type="capsule" size="0.05" fromto="0 0 0 0 0 -0.5" density="500"/>
        </body></worldbody><actuator><motor joint="j" gear="10"/></actuator></mujoco>"#;
    let a = mjcf::parse_str(with_classes, ".", "a").unwrap();
    let b = mjcf::parse_str(expanded, ".", "b").unwrap();
    assert_eq!(a, b);
    assert_eq!(mjcf::canonical_hash(&a), mjcf::canonical_hash(&b));
    assert_eq!(mjcf::canonical_hash(&a).len(), 64);
    let mut c = a.clone();
    c.joints[0].damping = 3.0;
    assert_ne!(mjcf::canonical_hash(&a), mjcf::canonical_hash(&c));
}

#[test]
fn recompile_recomputes_mass_and_addresses_after_an_edit() {
    let m = mjcf::parse_file(data().join("gymnasium/hopper.xml")).unwrap();
    // Make the thigh twice as thick and drop the foot (joint, geom, motor).
    let mut e = m.clone();
    let thigh = e.body_id("thigh").unwrap();
    let g = e.bodies[thigh].geoms[0];
    e.geoms[g].size[0] *= 2.0;
    let r = e.recompile().unwrap();
    assert!(r.bodies[thigh].mass > 3.0 * m.bodies[thigh].mass);
    assert_eq!(r.nq, m.nq);

    let mut e = m.clone();
    let foot = e.body_id("foot").unwrap();
    let leg = e.body_id("leg").unwrap();
    let fj = e.joint_id("foot_joint").unwrap();
    e.bodies[leg].children.clear();
    e.bodies.truncate(foot);
    e.passthrough.body_extras.truncate(foot);
    e.joints.truncate(fj);
    let fg = e.geoms.iter().position(|g| g.body == foot).unwrap();
    e.geoms.truncate(fg);
    e.actuators.retain(|a| a.joint != fj);
    let r = e.recompile().unwrap();
    assert_eq!((r.nq, r.nv, r.nu), (5, 5, 2));
    assert_eq!(r.qpos0.len(), 5);
    assert!((r.total_mass() - (m.total_mass() - m.bodies[foot].mass)).abs() < 1e-12);
}

#[test]
fn recompile_reports_validation_errors_with_element_paths() {
    let m = mjcf::parse_file(data().join("gymnasium/hopper.xml")).unwrap();
    let mut e = m.clone();
    e.actuators.pop();
    let g = e.geom_id("leg_geom").unwrap();
    e.geoms[g].size[0] = -0.1;
    let err = e.recompile().unwrap_err().to_string();
    assert!(
        err.contains("worldbody/body[torso]/body[thigh]/body[leg]/geom[leg_geom]"),
        "{err}"
    );
    assert!(
        err.contains("size[0] of a capsule geom must be positive"),
        "{err}"
    );
    // a passive joint is valid MJCF; only the design rules refuse it, at the recompiled
    // text's line
    let mut e = m;
    e.actuators.pop();
    let r = e.recompile().unwrap();
    let err = mjcf::validate(&r, &mjcf::ValidateOptions::design()).unwrap_err();
    let d = &err.diagnostics()[0];
    assert!(
        d.path.ends_with("joint[foot_joint]") && d.message.contains("has no motor"),
        "{err}"
    );
    assert!(
        d.file == "<recompile hopper>" && d.line > 0 && d.column > 0,
        "{err}"
    );
}
