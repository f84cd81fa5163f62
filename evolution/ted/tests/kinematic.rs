//! The kinematic-tree model on real robot files (`assets/`) and on random robots written as
//! MJCF: sibling-reorder invariance, metric properties of the kinematic cost, hand-checked
//! topology distances, and the diversity tables.

use proptest::prelude::*;
use ted::kinematic::{KinematicCost, RobotTree};
use ted::{Bins, diversity, kinematic_matrix, model_distance};

fn asset(rel: &str) -> mjcf::Model {
    let path = format!("{}/../../assets/{rel}", env!("CARGO_MANIFEST_DIR"));
    mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn robot(rel: &str) -> RobotTree {
    RobotTree::from_model(&asset(rel)).unwrap()
}

/// A random joint: kind (0, 1 hinge; 2 slide), axis, range (degrees or cm), gear (× 50).
type RandomJoint = (u8, (i8, i8, i8), i16, u8);

/// One body of a random robot.
#[derive(Debug, Clone)]
struct Part {
    parent: usize,
    geom: u8,
    length: u16,
    radius: u8,
    dir: (i8, i8, i8),
    pos: (i8, i8, i8),
    joints: Vec<RandomJoint>,
}

fn part(i: usize) -> impl Strategy<Value = Part> {
    let joint = (0..3u8, (-2..=2i8, -2..=2i8, -2..=2i8), 5..90i16, 0..4u8);
    (
        0..i.max(1),
        0..4u8,
        1..600u16,
        10..120u8,
        (-2..=2i8, -2..=2i8, -2..=2i8),
        (-3..=3i8, -3..=3i8, -3..=3i8),
        prop::collection::vec(joint, 0..3),
    )
        .prop_map(|(parent, geom, length, radius, dir, pos, joints)| Part {
            parent,
            geom,
            length,
            radius,
            dir,
            pos,
            joints,
        })
}

/// Random robots of 1..=12 bodies (parents precede children).
fn robot_parts() -> impl Strategy<Value = Vec<Part>> {
    (1..=12usize).prop_flat_map(|n| (0..n).map(part).collect::<Vec<_>>())
}

/// The robot as MJCF, children written in an order shuffled by `seed`.
fn to_xml(parts: &[Part], seed: u64) -> String {
    let n = parts.len();
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in parts.iter().enumerate().skip(1) {
        kids[p.parent].push(i);
    }
    let mut h = seed;
    for k in kids.iter_mut() {
        // Fisher–Yates with a simple LCG
        for i in (1..k.len()).rev() {
            h = h
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            k.swap(i, (h >> 33) as usize % (i + 1));
        }
    }
    let mut out = String::from("<mujoco model=\"r\"><compiler angle=\"degree\"/><worldbody>\n");
    let mut motors = String::new();
    // iterative emission: (node, next child position)
    let mut stack = vec![(0usize, 0usize)];
    open_body(&mut out, &mut motors, parts, 0);
    while let Some((node, next)) = stack.last_mut() {
        if let Some(&c) = kids[*node].get(*next) {
            *next += 1;
            open_body(&mut out, &mut motors, parts, c);
            stack.push((c, 0));
        } else {
            stack.pop();
            out.push_str("</body>\n");
        }
    }
    out.push_str("</worldbody><actuator>");
    out.push_str(&motors);
    out.push_str("</actuator></mujoco>\n");
    out
}

fn open_body(out: &mut String, motors: &mut String, parts: &[Part], i: usize) {
    let p = &parts[i];
    let pos = if i == 0 {
        "0 0 1".to_string()
    } else {
        format!(
            "{} {} {}",
            p.pos.0 as f64 * 0.1,
            p.pos.1 as f64 * 0.1,
            p.pos.2 as f64 * 0.1
        )
    };
    out.push_str(&format!("<body name=\"b{i}\" pos=\"{pos}\">"));
    if i == 0 {
        out.push_str("<freejoint name=\"root\"/>");
    }
    // the root has only its free joint
    let joints = if i == 0 { &[][..] } else { &p.joints[..] };
    for (k, (kind, axis, range, gear)) in joints.iter().enumerate() {
        let axis = if *axis == (0, 0, 0) { (0, 0, 1) } else { *axis };
        let name = format!("j{i}_{k}");
        let kind_s = if *kind == 2 { "slide" } else { "hinge" };
        let range_s = if *kind == 2 {
            format!("{} {}", -(*range as f64) / 100.0, *range as f64 / 100.0)
        } else {
            format!("-{range} {range}")
        };
        out.push_str(&format!(
            "<joint name=\"{name}\" type=\"{kind_s}\" axis=\"{} {} {}\" range=\"{range_s}\"/>",
            axis.0, axis.1, axis.2
        ));
        if *gear > 0 {
            motors.push_str(&format!(
                "<motor joint=\"{name}\" gear=\"{}\"/>",
                *gear as u32 * 50
            ));
        }
    }
    let (len, r) = (p.length as f64 / 1000.0, p.radius as f64 / 1000.0);
    let dir = if p.dir == (0, 0, 0) {
        (0, 0, -1)
    } else {
        p.dir
    };
    let norm = ((dir.0 as f64).powi(2) + (dir.1 as f64).powi(2) + (dir.2 as f64).powi(2)).sqrt();
    let to = [
        dir.0 as f64 * len / norm,
        dir.1 as f64 * len / norm,
        dir.2 as f64 * len / norm,
    ];
    match p.geom {
        0 => out.push_str(&format!(
            "<geom type=\"capsule\" fromto=\"0 0 0 {} {} {}\" size=\"{r}\"/>",
            to[0], to[1], to[2]
        )),
        1 => out.push_str(&format!(
            "<geom type=\"cylinder\" fromto=\"0 0 0 {} {} {}\" size=\"{r}\"/>",
            to[0], to[1], to[2]
        )),
        2 => out.push_str(&format!("<geom type=\"sphere\" size=\"{r}\"/>")),
        _ => out.push_str(&format!(
            "<geom type=\"box\" size=\"{r} {r} {}\"/>",
            len / 2.0
        )),
    }
    out.push('\n');
}

fn parse(xml: &str) -> RobotTree {
    let model =
        mjcf::parse_str(xml, ".", "<random robot>").unwrap_or_else(|e| panic!("{e}\n{xml}"));
    RobotTree::from_model(&model).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    #[test]
    fn reordering_siblings_gives_distance_zero(parts in robot_parts(), s1 in any::<u64>(), s2 in any::<u64>()) {
        let (a, b) = (parse(&to_xml(&parts, s1)), parse(&to_xml(&parts, s2)));
        let d = a.distance(&b, &KinematicCost::default()).unwrap();
        prop_assert_eq!(d.kinematic.distance, 0.0);
        prop_assert_eq!(d.topology.distance, 0.0);
        prop_assert_eq!(a.tree(), b.tree());
    }

    #[test]
    fn kinematic_distance_is_a_metric(a in robot_parts(), b in robot_parts(), c in robot_parts()) {
        let cost = KinematicCost::default();
        let (a, b, c) = (parse(&to_xml(&a, 1)), parse(&to_xml(&b, 2)), parse(&to_xml(&c, 3)));
        let ab = a.kinematic(&b, &cost).unwrap();
        let ba = b.kinematic(&a, &cost).unwrap();
        let bc = b.kinematic(&c, &cost).unwrap();
        let ac = a.kinematic(&c, &cost).unwrap();
        prop_assert!((ab.distance - ba.distance).abs() < 1e-9);
        prop_assert!(ac.distance <= ab.distance + bc.distance + 1e-9, "{} > {} + {}", ac.distance, ab.distance, bc.distance);
        prop_assert!((0.0..=1.0).contains(&ab.normalized));
        prop_assert_eq!(a.kinematic(&a, &cost).unwrap().distance, 0.0);
        // the independent oracle agrees on the kinematic cost too
        let zs = ted::zhang_shasha(a.tree(), b.tree(), &cost).unwrap();
        prop_assert!((zs - ab.distance).abs() < 1e-9, "zs {} vs apted {}", zs, ab.distance);
    }
}

#[test]
fn every_asset_is_at_distance_zero_from_itself_and_siblings_can_be_swapped() {
    let ant_xml = std::fs::read_to_string(format!(
        "{}/../../assets/robots/ant.xml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    // swap the first and third legs in the text
    let leg = |name: &str| {
        let start = ant_xml.find(&format!("<body name=\"{name}\"")).unwrap();
        let end = start + ant_xml[start..].find("</body>").unwrap() + "</body>".len();
        (start, end)
    };
    let (s1, e1) = leg("1");
    let (s3, e3) = leg("3");
    let swapped = format!(
        "{}{}{}{}{}",
        &ant_xml[..s1],
        &ant_xml[s3..e3],
        &ant_xml[e1..s3],
        &ant_xml[s1..e1],
        &ant_xml[e3..]
    );
    assert_ne!(swapped, ant_xml);
    let a = RobotTree::from_model(&mjcf::parse_str(&ant_xml, ".", "ant").unwrap()).unwrap();
    let b = RobotTree::from_model(&mjcf::parse_str(&swapped, ".", "ant swapped").unwrap()).unwrap();
    assert_eq!(
        a.kinematic(&b, &KinematicCost::default()).unwrap().distance,
        0.0
    );
    assert_eq!(a.tree(), b.tree());
    for rel in [
        "robots/hopper.xml",
        "robots/gap.xml",
        "robots/swimmer.xml",
        "seeds/ant/hexapod.xml",
        "seeds/hopper/walker2d.xml",
    ] {
        let m = asset(rel);
        let d = model_distance(&m, &m).unwrap();
        assert_eq!(
            (d.kinematic.distance, d.topology.distance),
            (0.0, 0.0),
            "{rel}"
        );
    }
}

#[test]
fn hand_checked_topology_distances() {
    let t2a_ant = robot("robots/ant.xml");
    let gym_ant = robot("seeds/ant/gym_ant.xml");
    // torso + 4 one-body legs vs torso + 4 three-body legs: 8 bodies to delete
    assert_eq!((t2a_ant.len(), gym_ant.len()), (5, 13));
    let d = t2a_ant.topology(&gym_ant).unwrap();
    assert_eq!(d.distance, 8.0);
    assert!((d.normalized - 8.0 / 18.0).abs() < 1e-12);
    assert!((d.similarity - 10.0 / 18.0).abs() < 1e-12);
    let (s3, s5) = (
        robot("seeds/swimmer/swimmer3.xml"),
        robot("seeds/swimmer/swimmer5.xml"),
    );
    assert_eq!(s3.topology(&s5).unwrap().distance, 2.0);
    // the ant's legs point four ways: each is a different label
    let labels: std::collections::BTreeSet<_> = t2a_ant.tree().labels().iter().skip(1).collect();
    assert_eq!(labels.len(), 4);
    assert_eq!(t2a_ant.names()[0], "0");
    assert_eq!(t2a_ant.limb_lengths().len(), 4);
    assert!(
        t2a_ant
            .limb_lengths()
            .iter()
            .all(|&l| (l - 0.4 * 2f64.sqrt()).abs() < 1e-9)
    );
}

#[test]
fn kinematic_distance_sees_geometry_that_topology_does_not() {
    let cost = KinematicCost::default();
    let (hopper, stick_foot) = (
        robot("robots/hopper.xml"),
        robot("seeds/hopper/stick_foot.xml"),
    );
    let (walker, cheetah) = (
        robot("seeds/hopper/walker2d.xml"),
        robot("seeds/hopper/half_cheetah.xml"),
    );
    // walker2d and half cheetah: both a torso with two 3-segment legs
    assert_eq!(walker.topology(&cheetah).unwrap().distance, 0.0);
    let k = walker.kinematic(&cheetah, &cost).unwrap();
    assert!(k.distance > 0.5 && k.normalized < 1.0, "{k:?}");
    // a longer leg plus a foot is further from the stick than the stick from itself
    assert!(hopper.kinematic(&stick_foot, &cost).unwrap().distance > 1.0);
}

#[test]
fn diversity_of_the_ant_seeds() {
    let robots: Vec<RobotTree> = [
        "robots/ant.xml",
        "seeds/ant/gym_ant.xml",
        "seeds/ant/t2a_ant_two_segment.xml",
        "seeds/ant/hexapod.xml",
    ]
    .iter()
    .map(|r| robot(r))
    .collect();
    let cost = KinematicCost::default();
    let report = diversity(&robots, &cost, &Bins::default()).unwrap();
    assert_eq!((report.robots, report.pairs), (4, 6));
    for table in [
        &report.topology,
        &report.topology_normalized,
        &report.kinematic,
        &report.kinematic_normalized,
        &report.jsd,
    ] {
        for i in 0..4 {
            assert_eq!(table.values[i][i], 0.0);
            for j in 0..4 {
                assert_eq!(table.values[i][j], table.values[j][i]);
            }
        }
    }
    for mean in [
        report.mean_topology(),
        report.mean_kinematic(),
        report.mean_jsd(),
    ] {
        assert!(mean > 0.0 && mean < 1.0, "{mean}");
    }
    assert_eq!(report.topology.values[0][1], 8.0);
    let matrix = kinematic_matrix(&robots, &cost).unwrap();
    assert_eq!(matrix, report.kinematic_normalized.values);
    assert!(matches!(
        diversity(&robots[..1], &cost, &Bins::default()),
        Err(ted::DiversityError::TooFew(1))
    ));
}
