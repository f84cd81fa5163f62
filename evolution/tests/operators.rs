//! The operators on every shipped seed design: every child they return parses, passes the
//! loader's validation, lies within the task's bounds and differs from its parent; the
//! built-in operator follows the critique it is given; NGE's mix is 0.2 / 0.2 / 0.6.

use std::collections::HashMap;
use std::path::PathBuf;

use evolution::bounds::DesignBounds;
use evolution::codec;
use evolution::critic::{Critique, Focus};
use evolution::edits::check_bounds;
use evolution::individual::Individual;
use evolution::operators::blind::BlindOperator;
use evolution::operators::builtin::BuiltinOperator;
use evolution::operators::rgs::RgsOperator;
use evolution::operators::{Crossover, Mutate, OperatorContext};
use evolution::rng::{Purpose, stream};

fn individual(id: u64, xml: &str) -> Individual {
    let m = codec::parse(xml).unwrap();
    Individual {
        xml: codec::write(&m),
        xml_hash: codec::hash(&m),
        tree: codec::structure_tree(&m),
        fitness: Some(1.0),
        ..Individual::new(id, 0, 0, vec![], evolution::Origin::Seed)
    }
}

fn seeds(task: &str) -> Vec<Individual> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/seeds")
        .join(task);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .iter()
        .enumerate()
        .map(|(i, f)| individual(i as u64, &std::fs::read_to_string(f).unwrap()))
        .collect()
}

fn check_child(xml: &str, parent: &Individual, bounds: &DesignBounds, what: &str) {
    let m = codec::parse(xml).unwrap_or_else(|e| panic!("{what}: child does not parse: {e}"));
    mjcf::validate(
        &m,
        &mjcf::ValidateOptions {
            require_motors: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{what}: {e}"));
    check_bounds(&m, bounds).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_ne!(
        codec::hash(&m),
        parent.xml_hash,
        "{what}: child equals its parent"
    );
}

#[test]
fn builtin_children_are_valid_and_within_bounds() {
    let op = BuiltinOperator::default();
    for task in ["hopper", "ant", "swimmer", "gap"] {
        let bounds = DesignBounds::for_task(&task.parse().unwrap());
        let parents = seeds(task);
        let ctx = OperatorContext {
            task: &task.parse().unwrap(),
            bounds: &bounds,
            generation: 1,
            island: 0,
            child: 100,
            history: &parents,
        };
        let mut edits: HashMap<String, usize> = HashMap::new();
        for (k, p) in parents.iter().enumerate() {
            for trial in 0..12u64 {
                let mut rng = stream(7, Purpose::Operator, &[k as u64, trial]);
                let child = op
                    .mutate(p, None, &ctx, &mut rng)
                    .unwrap_or_else(|e| panic!("{task} seed {k}: {e}"));
                check_child(
                    &child.xml,
                    p,
                    &bounds,
                    &format!("{task} seed {k} trial {trial} ({})", child.edit),
                );
                *edits.entry(child.edit).or_default() += 1;
            }
            let other = &parents[(k + 1) % parents.len()];
            let mut rng = stream(7, Purpose::Operator, &[k as u64, 99]);
            let child = op
                .crossover(&[p, other], &ctx, &mut rng)
                .unwrap_or_else(|e| panic!("{task} crossover {k}: {e}"));
            check_child(&child.xml, p, &bounds, &format!("{task} crossover {k}"));
        }
        assert!(edits.len() >= 5, "{task}: only {edits:?}");
    }
}

#[test]
fn builtin_follows_the_critique() {
    let op = BuiltinOperator {
        follow_critique: 1.0,
    };
    let bounds = DesignBounds::for_task(&"hopper".parse().unwrap());
    let parent = seeds("hopper")
        .into_iter()
        .find(|s| s.xml.contains("gym_hopper"))
        .unwrap();
    let ctx = OperatorContext {
        task: &"hopper".parse().unwrap(),
        bounds: &bounds,
        generation: 1,
        island: 0,
        child: 100,
        history: &[],
    };
    let pm = codec::parse(&parent.xml).unwrap();
    let cases = [
        (
            Focus::LengthenLimb { body: "leg".into() },
            "scale_length+critique",
        ),
        (
            Focus::RaiseGear {
                joint: "thigh_joint".into(),
            },
            "gear+critique",
        ),
        (
            Focus::WidenJointRange {
                joint: "foot_joint".into(),
            },
            "joint_range+critique",
        ),
        (
            Focus::AddSegment {
                body: "foot".into(),
            },
            "add_segment+critique",
        ),
    ];
    for (focus, edit) in cases {
        let critique = Critique {
            text: "test".into(),
            focus: Some(focus.clone()),
        };
        let mut rng = stream(1, Purpose::Operator, &[]);
        let child = op.mutate(&parent, Some(&critique), &ctx, &mut rng).unwrap();
        assert_eq!(child.edit, edit, "{focus:?}");
        let cm = codec::parse(&child.xml).unwrap();
        match &focus {
            Focus::LengthenLimb { body } => {
                let t0 = mjcf::tree::KinematicTree::new(&pm);
                let t1 = mjcf::tree::KinematicTree::new(&cm);
                let b = pm.body_id(body).unwrap();
                let l0 = t0.bodies[b].limb.as_ref().unwrap().length;
                let l1 = t1.bodies[cm.body_id(body).unwrap()]
                    .limb
                    .as_ref()
                    .unwrap()
                    .length;
                assert!(l1 > l0 * 1.05, "{l0} -> {l1}");
            }
            Focus::RaiseGear { joint } => {
                let g = |m: &mjcf::Model| {
                    m.actuators
                        .iter()
                        .find(|a| m.joints[a.joint].name == *joint)
                        .unwrap()
                        .gear[0]
                };
                assert!(g(&cm) > g(&pm) * 1.1);
            }
            Focus::WidenJointRange { joint } => {
                let w = |m: &mjcf::Model| {
                    let j = &m.joints[m.joint_id(joint).unwrap()];
                    j.range[1] - j.range[0]
                };
                assert!(w(&cm) > w(&pm) * 1.1);
            }
            Focus::AddSegment { .. } => {
                assert_eq!(cm.nbody(), pm.nbody() + 1);
                assert_eq!(cm.nu, pm.nu + 1);
            }
            _ => unreachable!(),
        }
    }
}

#[test]
fn blind_children_are_valid_and_follow_nge_mix() {
    let op = BlindOperator::default();
    let mut counts: HashMap<String, usize> = HashMap::new();
    for task in ["hopper", "ant", "swimmer"] {
        let bounds = DesignBounds::for_task(&task.parse().unwrap());
        let parents = seeds(task);
        let ctx = OperatorContext {
            task: &task.parse().unwrap(),
            bounds: &bounds,
            generation: 1,
            island: 0,
            child: 100,
            history: &[],
        };
        for (k, p) in parents.iter().enumerate() {
            for trial in 0..40u64 {
                let mut rng = stream(3, Purpose::Operator, &[k as u64, trial]);
                let child = op
                    .mutate(p, None, &ctx, &mut rng)
                    .unwrap_or_else(|e| panic!("{task} seed {k}: {e}"));
                check_child(
                    &child.xml,
                    p,
                    &bounds,
                    &format!("{task} seed {k} ({})", child.edit),
                );
                *counts.entry(child.edit).or_default() += 1;
            }
        }
    }
    let n: usize = counts.values().sum();
    let share = |k: &str| *counts.get(k).unwrap_or(&0) as f64 / n as f64;
    // NGE: 0.2 add / 0.2 delete / 0.6 perturb (hard limits turn a few adds and deletes into perturbs)
    assert!((0.12..0.28).contains(&share("add_node")), "{counts:?}");
    assert!(
        (0.12..0.28).contains(&share("delete_subtree")),
        "{counts:?}"
    );
    assert!((0.5..0.72).contains(&share("perturb")), "{counts:?}");
}

#[test]
fn rgs_children_are_fresh_random_designs() {
    let op = RgsOperator::default();
    for task in ["hopper", "ant", "swimmer"] {
        let bounds = DesignBounds::for_task(&task.parse().unwrap());
        let parent = &seeds(task)[0];
        let ctx = OperatorContext {
            task: &task.parse().unwrap(),
            bounds: &bounds,
            generation: 1,
            island: 0,
            child: 100,
            history: &[],
        };
        let mut hashes = std::collections::HashSet::new();
        for trial in 0..10u64 {
            let mut rng = stream(5, Purpose::Operator, &[trial]);
            let child = op
                .mutate(parent, None, &ctx, &mut rng)
                .unwrap_or_else(|e| panic!("{task}: {e}"));
            check_child(&child.xml, parent, &bounds, &format!("{task} rgs {trial}"));
            let m = codec::parse(&child.xml).unwrap();
            assert!(
                (3..=6).contains(&(m.nbody() - 1)),
                "{task}: {} bodies",
                m.nbody() - 1
            );
            hashes.insert(codec::hash(&m));
        }
        assert!(hashes.len() >= 9, "{task}: random designs repeat");
    }
}
