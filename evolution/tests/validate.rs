//! The MJCF validator rejects, with a specific reason, every kind of bad candidate before it
//! costs simulation time, and accepts the shipped seeds; the heuristic critic names one
//! concrete change from real rollout statistics.

use std::path::PathBuf;
use std::sync::Arc;

use evolution::bounds::DesignBounds;
use evolution::critic::{Critic, CritiqueInput, Focus, HeuristicCritic};
use evolution::mjcf_validator::MjcfValidator;
use evolution::stats::{ActuatorStat, ContactStat, JointStat, RolloutStats, collect};
use evolution::validate::Validator;
use evolution::{Individual, codec};
use tasks::{BuiltinTask, TaskFactory};

fn validator(task: &str) -> MjcfValidator {
    MjcfValidator {
        tasks: Arc::new(BuiltinTask::new(
            task.parse().unwrap(),
            physics::Backend::Articulated,
        )),
        bounds: DesignBounds::for_task(&task.parse().unwrap()),
        stability_steps: 40,
    }
}

fn hopper() -> String {
    std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/seeds/hopper/gym_hopper.xml"),
    )
    .unwrap()
}

#[test]
fn shipped_seeds_pass_and_come_back_canonical() {
    for task in ["hopper", "ant", "swimmer", "gap"] {
        let v = validator(task);
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../assets/seeds")
            .join(task);
        for f in std::fs::read_dir(dir).unwrap() {
            let xml = std::fs::read_to_string(f.unwrap().path()).unwrap();
            let ok = v.validate(&xml).unwrap_or_else(|e| panic!("{task}: {e}"));
            assert_eq!(
                v.validate(&ok.xml).unwrap(),
                ok,
                "canonical form is a fixed point"
            );
            assert_eq!(ok.hash.len(), 64);
            assert!(!ok.tree.is_empty());
        }
    }
}

#[test]
fn bad_candidates_are_rejected_with_their_reason() {
    let v = validator("hopper");
    let good = hopper();
    let cases: Vec<(String, &str)> = vec![
        ("<mujoco><worldbody><body>".into(), "does not parse"),
        (
            "I think the robot should have longer legs.".into(),
            "does not parse",
        ),
        (
            good.replace(
                r#"<motor name="foot_joint" joint="foot_joint" gear="200"/>"#,
                "",
            ),
            "foot_joint",
        ),
        (
            good.replace(
                r#"<geom name="leg_geom" type="capsule" size="0.04 0.25""#,
                r#"<geom name="leg_geom" type="capsule" size="0.3 0.25""#,
            ),
            "radius",
        ),
        (
            good.replace(
                r#"gear="200"/>
  </actuator>"#,
                r#"gear="5000"/>
  </actuator>"#,
            ),
            "gear",
        ),
        (
            good.replace(r#"<body name="foot""#, r#"<body name="leg""#),
            "leg",
        ),
    ];
    for (xml, why) in cases {
        let err = v.validate(&xml).expect_err(why);
        assert!(err.to_string().contains(why), "expected `{why}` in: {err}");
    }
}

#[test]
fn a_design_the_task_cannot_run_is_rejected() {
    // an ant (free root) is not a hopper (planar root)
    let ant = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/seeds/ant/gym_ant.xml"),
    )
    .unwrap();
    let mut v = validator("hopper");
    v.bounds = DesignBounds::for_task(&tasks::TaskKind::Ant.into());
    let err = v.validate(&ant).unwrap_err();
    assert!(
        matches!(err, evolution::validate::ValidationError::TaskRefuses(_)),
        "{err}"
    );
    assert!(err.to_string().contains("task refuses"), "{err}");
}

fn individual(xml: &str, stats: RolloutStats) -> Individual {
    let m = codec::parse(xml).unwrap();
    Individual {
        xml: codec::write(&m),
        xml_hash: codec::hash(&m),
        stage1: Some(1.0),
        stage2: Some(1.0),
        fitness: Some(1.0),
        stats: Some(stats),
        ..Individual::new(0, 0, 0, vec![], evolution::Origin::Seed)
    }
}

#[test]
fn the_critic_reads_a_real_rollout() {
    let xml = hopper();
    let model = Arc::new(codec::parse(&xml).unwrap());
    let tasks = BuiltinTask::new(tasks::TaskKind::Hopper, physics::Backend::Articulated);
    let mut task = tasks.make(Arc::clone(&model)).unwrap();
    // full positive torque on every motor: joints end at a limit, motors saturate, it falls
    let mut act = |_: &tasks::Observation| vec![1.0f32; 3];
    let stats = collect(task.as_mut(), &mut act, 3, 1000).unwrap();
    assert!(stats.steps > 0 && stats.steps <= 1000);
    assert_eq!(stats.actuators.len(), 3);
    assert!(
        stats.actuators.iter().all(|a| a.saturated > 0.99),
        "{stats:?}"
    );
    assert_eq!(stats.contacts.len(), 4);
    let ind = individual(&xml, stats.clone());
    let c = HeuristicCritic
        .critique(&CritiqueInput {
            individual: &ind,
            model: Some(&model),
            task: &"hopper".parse().unwrap(),
        })
        .unwrap();
    assert!(c.focus.is_some(), "{c:?}");
    assert!(c.text.len() > 20);
    if stats.terminated && stats.steps < 500 {
        assert!(c.text.contains("falls"), "{}", c.text);
    }
}

#[test]
fn the_critic_names_the_most_severe_problem() {
    let xml = hopper();
    let model = codec::parse(&xml).unwrap();
    let base = RolloutStats {
        steps: 1000,
        horizon: 1000,
        terminated: false,
        episode_return: 1000.0,
        distance: 2.0,
        forward: 2.0,
        lateral: 0.0,
        joints: vec![JointStat {
            name: "thigh_joint".into(),
            body: "thigh".into(),
            at_limit: 0.0,
        }],
        actuators: vec![ActuatorStat {
            name: "thigh_joint".into(),
            joint: "thigh_joint".into(),
            saturated: 0.0,
        }],
        contacts: vec![
            ContactStat {
                body: "torso".into(),
                share: 0.0,
            },
            ContactStat {
                body: "foot".into(),
                share: 0.9,
            },
            ContactStat {
                body: "leg".into(),
                share: 0.1,
            },
            ContactStat {
                body: "thigh".into(),
                share: 0.05,
            },
        ],
    };
    let ask = |s: RolloutStats| {
        HeuristicCritic
            .critique(&CritiqueInput {
                individual: &individual(&xml, s),
                model: Some(&model),
                task: &"hopper".parse().unwrap(),
            })
            .unwrap()
    };
    let mut s = base.clone();
    s.actuators[0].saturated = 0.8;
    let c = ask(s);
    assert_eq!(
        c.focus,
        Some(Focus::RaiseGear {
            joint: "thigh_joint".into()
        })
    );
    assert!(
        c.text.contains("200") && c.text.contains("260"),
        "{}",
        c.text
    );
    let mut s = base.clone();
    s.joints[0].at_limit = 0.6;
    assert_eq!(
        ask(s).focus,
        Some(Focus::WidenJointRange {
            joint: "thigh_joint".into()
        })
    );
    let mut s = base.clone();
    s.terminated = true;
    s.steps = 120;
    s.contacts[0].share = 0.5;
    assert_eq!(
        ask(s).focus,
        Some(Focus::LengthenLimb {
            body: "foot".into()
        })
    );
    let mut s = base.clone();
    s.lateral = 1.5;
    assert_eq!(ask(s).focus, Some(Focus::AddMirroredPair));
    assert_eq!(
        ask(base).focus,
        Some(Focus::LengthenLimb {
            body: "foot".into()
        })
    );
}
