//! Contacts of the rapier backend on MJCF scenes: shapes at rest, height fields, friction
//! combination, condim 1, and MuJoCo's filtering (parent/child, `<contact><exclude>`).

#![cfg(feature = "rapier")]

use std::sync::Arc;

use physics::{Backend, SimOptions, Simulator, build};

fn sim(xml: &str) -> Box<dyn Simulator> {
    let model = match mjcf::parse_str(xml, ".", "test") {
        Ok(m) => m,
        Err(e) => panic!("parse: {e}"),
    };
    match build(Backend::Rapier, Arc::new(model), &SimOptions::default()) {
        Ok(s) => s,
        Err(e) => panic!("build: {e}"),
    }
}

fn run(s: &mut dyn Simulator, steps: usize) {
    let ctrl = vec![0.0; s.model().nu];
    for _ in 0..steps {
        if let Err(e) = s.step(&ctrl) {
            panic!("t = {}: {e}", s.time());
        }
    }
}

/// Each shape, dropped from 2 cm above its resting height, comes to rest on the plane.
#[test]
fn shapes_rest_on_the_plane_at_their_size() {
    let cases = [
        ("sphere", "type=\"sphere\" size=\"0.1\"", 0.1),
        (
            "capsule lying",
            "type=\"capsule\" size=\"0.05 0.2\" euler=\"0 90 0\"",
            0.05,
        ),
        (
            "cylinder upright",
            "type=\"cylinder\" size=\"0.1 0.15\"",
            0.15,
        ),
        ("box", "type=\"box\" size=\"0.1 0.2 0.07\"", 0.07),
        ("ellipsoid", "type=\"ellipsoid\" size=\"0.1 0.12 0.2\"", 0.2),
    ];
    for (name, geom, rest) in cases {
        let xml = format!(
            r#"<mujoco><compiler angle="degree"/><worldbody>
               <geom type="plane" size="5 5 0.1"/>
               <body pos="0 0 {z}"><freejoint/><geom {geom} density="500"/></body>
               </worldbody></mujoco>"#,
            z = rest + 0.02
        );
        let mut s = sim(&xml);
        run(s.as_mut(), 1000);
        let z = s.qpos()[2];
        // The ellipsoid is a convex hull inside the surface (up to 1.4 % of a radius).
        let tol = if name == "ellipsoid" { 4e-3 } else { 1.5e-3 };
        assert!(
            (z - rest).abs() < tol,
            "{name}: rests at {z}, expected {rest}"
        );
        assert!(
            !s.contacts().is_empty(),
            "{name}: no contact reported at rest"
        );
        assert!(
            s.qvel().iter().all(|v| v.abs() < 0.05),
            "{name}: still moving {:?}",
            s.qvel()
        );
    }
}

/// Boxes on a sloped height field rest at the surface the model's samples describe (row 0
/// at y = −radius_y), which checks the row order and the z-up rotation of the field.
#[test]
fn height_field_surface_follows_the_model_samples() {
    let xml = r#"<mujoco><asset>
        <hfield name="ramp" size="1 1 0.2 0.1" nrow="2" ncol="2" elevation="0 0 1 1"/>
        </asset><worldbody>
        <geom type="hfield" hfield="ramp" friction="1.5"/>
        <body name="a" pos="0 -0.5 0.4"><freejoint/><geom type="box" size="0.05 0.05 0.05" contype="1" conaffinity="0" friction="1.5"/></body>
        <body name="b" pos="0 0.5 0.4"><freejoint/><geom type="box" size="0.05 0.05 0.05" contype="1" conaffinity="0" friction="1.5"/></body>
        </worldbody></mujoco>"#;
    let model = mjcf::parse_str(xml, ".", "ramp").unwrap();
    let hf = &model.hfields[0];
    let (ncol, elev, ry) = (hf.ncol, hf.size[2], hf.size[1]);
    // Surface height at y (x = 0): rows at y = −ry and +ry, averaged over the two columns.
    let row = |r: usize| (hf.data[r * ncol] + hf.data[r * ncol + 1]) as f64 / 2.0;
    let surface = |y: f64| elev * (row(0) + (row(1) - row(0)) * (y + ry) / (2.0 * ry));
    assert!(
        (row(0) - row(1)).abs() > 0.5,
        "the test field must be sloped"
    );
    let mut s = sim(xml);
    run(s.as_mut(), 1500);
    let slope = (elev / (2.0 * ry)).atan();
    for (b, y) in [(1usize, -0.5), (2, 0.5)] {
        let z = s.xpos()[b][2];
        let expected = surface(y) + 0.05 / slope.cos();
        assert!(
            (z - expected).abs() < 3e-3,
            "box {b} at y {y}: z {z}, surface says {expected}"
        );
    }
}

fn slide(floor_friction: f64, box_friction: f64, condim: u32) -> f64 {
    let xml = format!(
        r#"<mujoco><worldbody>
           <geom type="plane" size="10 10 0.1" friction="{floor_friction}" condim="{condim}"/>
           <body pos="0 0 0.05"><freejoint/>
             <geom type="box" size="0.05 0.05 0.05" friction="{box_friction}" condim="{condim}"/></body>
           </worldbody></mujoco>"#
    );
    let mut s = sim(&xml);
    run(s.as_mut(), 100);
    let mut q = s.qpos().to_vec();
    let mut v = vec![0.0; 6];
    v[0] = 2.0;
    q[0] = 0.0;
    s.set_state(&q, &v).unwrap();
    run(s.as_mut(), 500);
    s.qpos()[0]
}

/// Sliding friction is the larger of the two geoms' (MuJoCo's default combination), and a pair
/// whose condim is 1 has none.
#[test]
fn friction_is_the_max_of_the_pair_and_condim_1_is_frictionless() {
    let d = slide(0.2, 0.6, 3);
    let ideal = 4.0 / (2.0 * 0.6 * 9.81);
    assert!(
        (d - ideal).abs() / ideal < 0.05,
        "stopped after {d} m, μ = 0.6 gives {ideal}"
    );
    let d_swapped = slide(0.6, 0.2, 3);
    assert!(
        (d_swapped - ideal).abs() / ideal < 0.05,
        "swapped: {d_swapped} m"
    );
    let d_free = slide(0.6, 0.6, 1);
    assert!(d_free > 1.9, "condim 1 must not brake: {d_free} m in 1 s");
}

fn overlapping(exclude: bool) -> Box<dyn Simulator> {
    let excl = if exclude {
        r#"<contact><exclude body1="a" body2="c"/></contact>"#
    } else {
        ""
    };
    let xml = format!(
        r#"<mujoco><option gravity="0 0 0"/><worldbody>
           <body name="a" pos="0 0 1"><freejoint/><geom type="sphere" size="0.1"/>
             <body name="b" pos="-0.05 0 0"><joint type="hinge" axis="0 0 1"/><geom type="sphere" size="0.1"/></body>
           </body>
           <body name="c" pos="0.17 0 1"><freejoint/><geom type="sphere" size="0.1"/></body>
           </worldbody>{excl}</mujoco>"#
    );
    sim(&xml)
}

/// A body never collides with its parent; `<contact><exclude>` removes a pair.
#[test]
fn parent_child_and_excluded_pairs_do_not_collide() {
    let mut s = overlapping(true);
    run(s.as_mut(), 10);
    assert!(s.contacts().is_empty(), "contacts: {:?}", s.contacts());
    assert!(
        s.qvel().iter().all(|v| v.abs() < 1e-6),
        "bodies were pushed: {:?}",
        s.qvel()
    );
    // Without the exclude, a and c touch and push apart (b, on a's other side, does not reach c).
    let mut s = overlapping(false);
    run(s.as_mut(), 10);
    let pairs: Vec<(usize, usize)> = s
        .contacts()
        .iter()
        .map(|c| (c.geom1.min(c.geom2), c.geom1.max(c.geom2)))
        .collect();
    assert!(pairs.contains(&(0, 2)), "a–c must touch: {pairs:?}");
    assert!(!pairs.contains(&(0, 1)), "parent–child must not: {pairs:?}");
    assert!(
        s.qvel()[0] < -0.01,
        "a must be pushed away from c: {:?}",
        s.qvel()
    );
}
