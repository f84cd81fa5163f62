//! Distances between real robots (the 19 MJCF files in `assets/robots` and `assets/seeds`,
//! 2–13 bodies): all 171 pairs under the kinematic cost model, with our APTED on pre-built
//! [`RobotTree`]s (what diversity sampling calls), our APTED from the trees, our Zhang–Shasha,
//! and the `apted` crate (0.1.1, dev-dependency, benches only) given the same cost model
//! through its trait. Run: `cargo bench -p morphogen-ted --bench robots`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ted::kinematic::BodyLabel;
use ted::{CostModel, KinematicCost, RobotTree, Tree, zhang_shasha};

fn robots() -> Vec<RobotTree> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    let mut files: Vec<std::path::PathBuf> = Vec::new();
    for dir in [
        "robots",
        "seeds/ant",
        "seeds/gap",
        "seeds/hopper",
        "seeds/swimmer",
    ] {
        let mut here: Vec<_> = std::fs::read_dir(format!("{root}/{dir}"))
            .expect("assets directory")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "xml"))
            .collect();
        here.sort();
        files.extend(here);
    }
    files
        .iter()
        .map(|p| {
            RobotTree::from_model(&mjcf::parse_file(p).expect("asset parses"))
                .expect("kinematic tree")
        })
        .collect()
}

/// Our kinematic cost model, offered to the `apted` crate.
struct Peer(KinematicCost);

impl apted::CostModel<BodyLabel> for Peer {
    fn del(&self, n: &apted::Node<BodyLabel>) -> f32 {
        self.0.del(n.node_data()) as f32
    }
    fn ins(&self, n: &apted::Node<BodyLabel>) -> f32 {
        self.0.ins(n.node_data()) as f32
    }
    fn ren(&self, a: &apted::Node<BodyLabel>, b: &apted::Node<BodyLabel>) -> f32 {
        self.0.ren(a.node_data(), b.node_data()) as f32
    }
}

/// The same tree as the `apted` crate's nodes (built from the leaves up, no recursion).
fn to_peer(t: &Tree<BodyLabel>) -> apted::Node<BodyLabel> {
    let mut built: Vec<Option<apted::Node<BodyLabel>>> = (0..t.len()).map(|_| None).collect();
    for v in (0..t.len()).rev() {
        let mut node = apted::Node::new(t.label(v).clone());
        for c in t.children(v) {
            node.add_child(built[c].take().expect("children are built first"));
        }
        built[v] = Some(node);
    }
    built[0].take().expect("root")
}

fn bench_robots(c: &mut Criterion) {
    let robots = robots();
    let cost = KinematicCost::default();
    let pairs: Vec<(usize, usize)> = (0..robots.len())
        .flat_map(|i| (i + 1..robots.len()).map(move |j| (i, j)))
        .collect();
    let peers: Vec<apted::Node<BodyLabel>> = robots.iter().map(|r| to_peer(r.tree())).collect();
    // same answers (up to the peer's f32) before timing
    for &(i, j) in &pairs {
        let ours = robots[i]
            .kinematic(&robots[j], &cost)
            .expect("distance")
            .distance;
        let zs = zhang_shasha(robots[i].tree(), robots[j].tree(), &cost).expect("distance");
        let theirs = apted::APTED::new(Peer(cost)).compute_edit_distance(&peers[i], &peers[j]);
        assert!(
            (ours - zs).abs() < 1e-9,
            "pair {i},{j}: ours {ours}, zhang-shasha {zs}"
        );
        assert!(
            (ours - f64::from(theirs)).abs() < 1e-3 * ours.max(1.0),
            "pair {i},{j}: ours {ours}, apted crate {theirs}"
        );
    }
    let mut group = c.benchmark_group("robots171");
    group.bench_function("ours_robot_tree", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for &(i, j) in &pairs {
                total += robots[i]
                    .kinematic(&robots[j], &cost)
                    .expect("distance")
                    .distance;
            }
            black_box(total)
        })
    });
    group.bench_function("ours_from_trees", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for &(i, j) in &pairs {
                total += ted::apted(robots[i].tree(), robots[j].tree(), &cost).expect("distance");
            }
            black_box(total)
        })
    });
    group.bench_function("ours_zhang_shasha", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for &(i, j) in &pairs {
                total += zhang_shasha(robots[i].tree(), robots[j].tree(), &cost).expect("distance");
            }
            black_box(total)
        })
    });
    group.bench_function("apted_crate", |b| {
        b.iter(|| {
            let mut total = 0.0f64;
            for &(i, j) in &pairs {
                total += f64::from(
                    apted::APTED::new(Peer(cost)).compute_edit_distance(&peers[i], &peers[j]),
                );
            }
            black_box(total)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_robots);
criterion_main!(benches);
