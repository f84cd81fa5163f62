//! Which robots a task accepts, what it says about the ones it rejects, and the graph layout it
//! derives from a robot.

use std::path::PathBuf;
use std::sync::Arc;

use physics::Backend;
use tasks::{Setup, TaskError, TaskKind, TaskOptions};

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(rel);
    Arc::new(mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn parse(xml: &str) -> Arc<mjcf::Model> {
    Arc::new(mjcf::parse_str(xml, ".", "<test>").unwrap_or_else(|e| panic!("{e}")))
}

fn rejection(kind: TaskKind, model: Arc<mjcf::Model>) -> String {
    match tasks::make(kind, model, Backend::Articulated, &TaskOptions::default()) {
        Ok(_) => panic!("{kind} accepted a robot it should reject"),
        Err(TaskError::UnsupportedRobot { task, reason }) => {
            assert_eq!(task, kind);
            reason
        }
        Err(other) => panic!("{kind}: expected UnsupportedRobot, got {other}"),
    }
}

/// A planar x–z robot with a custom body below the root.
fn planar(extra_body: &str, actuators: &str) -> String {
    format!(
        r#"<mujoco><compiler angle="degree"/><worldbody><geom type="plane" size="5 5 .1"/>
        <body name="torso" pos="0 0 1">
          <joint name="rootx" type="slide" axis="1 0 0"/><joint name="rootz" type="slide" axis="0 0 1"/>
          <joint name="rooty" type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05"/>
          {extra_body}
        </body></worldbody><actuator>{actuators}</actuator></mujoco>"#
    )
}

const LEG: &str = r#"<body name="leg" pos="0 0 -0.5"><joint name="knee" type="hinge" axis="0 -1 0" range="-90 90"/>
    <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04"/></body>"#;
const KNEE_MOTOR: &str = r#"<motor name="knee" joint="knee" gear="100"/>"#;

#[test]
fn the_ant_task_rejects_a_planar_robot_and_the_planar_tasks_reject_the_ant() {
    let r = rejection(TaskKind::Ant, load("robots/hopper.xml"));
    assert!(
        r.contains("free-jointed root") && r.contains("rootx"),
        "{r}"
    );
    let r = rejection(TaskKind::Hopper, load("robots/ant.xml"));
    assert!(r.contains("planar x–z root") && r.contains("free"), "{r}");
    let r = rejection(TaskKind::Gap, load("seeds/ant/gym_ant.xml"));
    assert!(r.contains("planar x–z root"), "{r}");
    // The swimmer moves in x–y: a hopper's x–z root does not fit, nor the other way round.
    let r = rejection(TaskKind::Swimmer, load("seeds/hopper/gym_hopper.xml"));
    assert!(r.contains("planar x–y root"), "{r}");
    let r = rejection(TaskKind::Hopper, load("robots/swimmer.xml"));
    assert!(r.contains("planar x–z root"), "{r}");
}

#[test]
fn unsupported_structures_are_named() {
    let ok = parse(&planar(LEG, KNEE_MOTOR));
    tasks::make(
        TaskKind::Hopper,
        ok,
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();

    let ball = r#"<body name="leg" pos="0 0 -0.5"><joint name="hip" type="ball"/><geom type="sphere" size="0.05"/></body>"#;
    let r = rejection(TaskKind::Hopper, parse(&planar(ball, "")));
    assert!(r.contains("`hip`") && r.contains("ball"), "{r}");

    let r = rejection(TaskKind::Hopper, parse(&planar(LEG, "")));
    assert!(r.contains("no actuators"), "{r}");

    let r = rejection(
        TaskKind::Hopper,
        parse(&planar(LEG, r#"<motor joint="rootx" gear="10"/>"#)),
    );
    assert!(r.contains("root joint `rootx`"), "{r}");

    let four = r#"<body name="leg" pos="0 0 -0.5">
        <joint name="a" axis="0 1 0"/><joint name="b" axis="1 0 0"/><joint name="c" axis="0 0 1"/><joint name="d" type="slide" axis="0 0 1"/>
        <geom type="sphere" size="0.05"/></body>"#;
    let r = rejection(
        TaskKind::Hopper,
        parse(&planar(four, r#"<motor joint="a"/>"#)),
    );
    assert!(
        r.contains("`leg`") && r.contains("more than 3 joints"),
        "{r}"
    );

    let two_motors = format!("{KNEE_MOTOR}<motor name=\"knee2\" joint=\"knee\"/>");
    let r = rejection(TaskKind::Hopper, parse(&planar(LEG, &two_motors)));
    assert!(r.contains("`knee` has more than one actuator"), "{r}");

    let two_roots = planar(LEG, KNEE_MOTOR).replace(
        "</worldbody>",
        r#"<body name="crate" pos="3 0 0.2"><geom type="box" size="0.2 0.2 0.2"/></body></worldbody>"#,
    );
    let r = rejection(TaskKind::Hopper, parse(&two_roots));
    assert!(
        r.contains("exactly one body attached to the world") && r.contains("crate"),
        "{r}"
    );

    let hinge_first = planar(LEG, KNEE_MOTOR).replace(
        r#"<joint name="rootx" type="slide" axis="1 0 0"/><joint name="rootz" type="slide" axis="0 0 1"/>
          <joint name="rooty" type="hinge" axis="0 1 0"/>"#,
        r#"<joint name="rooty" type="hinge" axis="0 1 0"/><joint name="rootx" type="slide" axis="1 0 0"/>
          <joint name="rootz" type="slide" axis="0 0 1"/>"#,
    );
    let r = rejection(TaskKind::Hopper, parse(&hinge_first));
    assert!(r.contains("slides must come before the hinge"), "{r}");

    let no_collision = planar(LEG, KNEE_MOTOR).replace(
        "<geom type=\"capsule\"",
        "<geom contype=\"0\" conaffinity=\"0\" type=\"capsule\"",
    );
    let r = rejection(TaskKind::Hopper, parse(&no_collision));
    assert!(r.contains("no robot geom can collide"), "{r}");
}

#[test]
fn bad_options_are_rejected() {
    let bad = [
        TaskOptions {
            frame_skip: 0,
            ..TaskOptions::default()
        },
        TaskOptions {
            horizon: 0,
            ..TaskOptions::default()
        },
        TaskOptions {
            reset_noise: Some(-1.0),
            ..TaskOptions::default()
        },
        TaskOptions {
            max_tilt_deg: Some(f64::NAN),
            ..TaskOptions::default()
        },
        TaskOptions {
            height_bounds: Some(tasks::HeightBounds::Relative {
                min_frac: 2.0,
                max_frac: 1.0,
            }),
            ..TaskOptions::default()
        },
    ];
    for opts in bad {
        let r = tasks::make(
            TaskKind::Hopper,
            load("robots/hopper.xml"),
            Backend::Articulated,
            &opts,
        );
        assert!(matches!(r, Err(TaskError::BadOptions(_))), "{opts:?}");
    }
}

#[test]
fn graph_layout_of_the_gym_ant() {
    let (s, _) = Setup::new(
        TaskKind::Ant,
        load("seeds/ant/gym_ant.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    let g = &s.spec.graph;
    // torso + 4 × (aux, hip, ankle)
    assert_eq!(g.n_nodes, 13);
    assert_eq!(g.parent[0], None);
    assert_eq!(g.depth, vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3]);
    assert_eq!(g.parent[1..4], [Some(0), Some(1), Some(2)]);
    assert_eq!(g.max_actuators_per_node, 1);
    // Actuators in document order: each on its body's only slot; aux bodies have no joint.
    assert_eq!(
        g.actuator_slot,
        vec![
            (2, 0),
            (3, 0),
            (5, 0),
            (6, 0),
            (8, 0),
            (9, 0),
            (11, 0),
            (12, 0)
        ]
    );
    assert!(s.robot.slots[1].is_empty());
    assert_eq!(g.node_dim, 55);
    assert_eq!(s.spec.flat_dim, 11 + 2 * 8);
    assert_eq!(s.spec.action_dim, 8);
    assert!((s.spec.control_dt - 0.04).abs() < 1e-12);
}

#[test]
fn graph_observation_rows_carry_depth_root_block_and_slots() {
    let mut task = tasks::make(
        TaskKind::Hopper,
        load("seeds/hopper/gym_hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    task.reset(0).unwrap();
    let spec = task.spec().clone();
    let nd = spec.graph.node_dim;
    assert_eq!(nd, 49);
    assert!((spec.control_dt - 0.008).abs() < 1e-12);
    let obs = task.observation();
    let rows: Vec<&[f32]> = obs.nodes.chunks(nd).collect();
    assert_eq!(rows.len(), 4);
    for (i, row) in rows.iter().enumerate() {
        // depth one-hot
        for d in 0..5 {
            assert_eq!(row[d], if d == i { 1.0 } else { 0.0 }, "node {i}");
        }
        // the root block (5 wide) is only on the root
        let root_block = &row[5..10];
        if i == 0 {
            assert!(
                (root_block[0] - 1.25).abs() < 0.01,
                "root height {}",
                root_block[0]
            );
        } else {
            assert!(root_block.iter().all(|&v| v == 0.0));
        }
        // slot 0 is present on every non-root body (one hinge each), gear 200 → 2.0
        let slot0 = &row[19..29];
        assert_eq!(slot0[0], if i == 0 { 0.0 } else { 1.0 });
        if i > 0 {
            assert_eq!(slot0[3], 2.0);
            assert_eq!(&slot0[4..7], &[0.0, -1.0, 0.0]);
            assert_eq!(slot0[7], 1.0);
        }
        // slots 1 and 2 are empty
        assert!(row[29..49].iter().all(|&v| v == 0.0));
    }
    // Flat: root block, 3 joint angles, 3 joint velocities.
    assert_eq!(obs.flat.len(), 11);
    assert_eq!(obs.flat[..5], rows[0][5..10]);
    assert_eq!(obs.flat[5], rows[1][20]);
    assert_eq!(obs.flat[8], rows[1][21]);
}

#[test]
fn worlds_the_tasks_build() {
    // Gap: every world geom of the file is replaced by the 60 terrain boxes.
    let (s, _) = Setup::new(
        TaskKind::Gap,
        load("seeds/hopper/gym_hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    let world: Vec<_> = s.model.geoms.iter().filter(|g| g.body == 0).collect();
    assert_eq!(world.len(), 60);
    assert!(world.iter().all(|g| g.kind == mjcf::GeomKind::Box));
    // Robot geoms keep their bodies.
    assert_eq!(s.model.geoms.len(), 60 + 4);
    for (b, body) in s.model.bodies.iter().enumerate() {
        assert!(body.geoms.iter().all(|&g| s.model.geoms[g].body == b));
    }
    // Hopper on a robot without a floor: a floor plane is added at z = 0.
    let floorless = planar(LEG, KNEE_MOTOR).replace(r#"<geom type="plane" size="5 5 .1"/>"#, "");
    let (s, _) = Setup::new(
        TaskKind::Hopper,
        parse(&floorless),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    let floor: Vec<_> = s.model.geoms.iter().filter(|g| g.body == 0).collect();
    assert_eq!(floor.len(), 1);
    assert_eq!(floor[0].kind, mjcf::GeomKind::Plane);
    assert_eq!(s.ground_ref, 0.0);
    // The task's world physics override the file's.
    let (s, _) = Setup::new(
        TaskKind::Swimmer,
        load("seeds/swimmer/swimmer4.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    assert_eq!(
        (
            s.model.option.timestep,
            s.model.option.density,
            s.model.option.viscosity
        ),
        (0.01, 4000.0, 0.1)
    );
    let keep = TaskOptions {
        task_physics: false,
        ..TaskOptions::default()
    };
    let (s, _) = Setup::new(
        TaskKind::Hopper,
        parse(&floorless),
        Backend::Articulated,
        &keep,
    )
    .unwrap();
    assert_eq!(s.model.option.timestep, 0.002);
}
