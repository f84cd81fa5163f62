//! Our APTED against the `apted` crate (0.1.1, a port of the Java reference; a dev-dependency
//! used only here, as the peer to beat) on the same inputs in the same run: the whole test
//! vector file, and pairs of 200-node (six shapes) and 1000-node (two shapes) trees. Both sides start from parsed
//! trees and index them inside the timed call (as a one-off distance would); `ours_indexed`
//! additionally shows the cost with trees indexed once, as the diversity code uses them.
//!
//! Run: `cargo bench -p morphogen-ted --bench ted_vs_apted` (ratios: BENCHMARKS.md).

use std::hint::black_box;

use apted::{BracketStringInputParser, StringUnitCostModel};
use criterion::{Criterion, criterion_group, criterion_main};
use ted::{
    IndexedTree, TedOptions, Tree, TreeBuilder, UnitCost, apted_indexed, parse_bracket, to_bracket,
};

/// The test vectors, as (ours, theirs) tree pairs.
#[allow(clippy::type_complexity)]
fn vectors() -> Vec<(
    (Tree<String>, Tree<String>),
    (
        apted::Node<apted::StringNodeData>,
        apted::Node<apted::StringNodeData>,
    ),
)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/ted/ted_vectors.txt"
    );
    let text = std::fs::read_to_string(path).expect("tests/data/ted/ted_vectors.txt");
    let p = BracketStringInputParser::new();
    text.lines()
        .map(|line| {
            let mut f = line.split('\t');
            let (a, b) = (f.next().expect("tree 1"), f.next().expect("tree 2"));
            (
                (
                    parse_bracket(a).expect("tree 1 parses"),
                    parse_bracket(b).expect("tree 2 parses"),
                ),
                (p.from_string(a), p.from_string(b)),
            )
        })
        .collect()
}

/// SplitMix64, for reproducible shapes without a dependency.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// An `n`-node tree of the named shape, labels from a..e.
fn shaped(shape: &str, n: usize, seed: u64) -> Tree<String> {
    let mut rng = Mix(seed);
    let parents: Vec<usize> = (0..n)
        .map(|i| match (shape, i) {
            (_, 0) => 0,
            ("random", _) => rng.below(i),
            ("deep", _) => {
                if rng.below(8) == 0 {
                    rng.below(i)
                } else {
                    i - 1
                }
            }
            ("bushy", _) => rng.below(i.min(6)),
            ("binary", _) => (i - 1) / 2,
            // zigzag: a spine whose next node hangs alternately first and last
            ("zigzag", _) => {
                if i < 3 {
                    0
                } else {
                    i - 2 + (i % 2)
                }
            }
            // a robot-like limb tree: a torso with chains that sometimes branch
            _ => {
                if i < 7 {
                    0
                } else if rng.below(6) == 0 {
                    rng.below(i)
                } else {
                    i - 6
                }
            }
        })
        .collect();
    let labels: Vec<String> = (0..n)
        .map(|_| ((b'a' + rng.below(5) as u8) as char).to_string())
        .collect();
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 1..n {
        kids[parents[i]].push(i);
    }
    // zigzag wants the spine child alternately first and last
    if shape == "zigzag" {
        for (i, k) in kids.iter_mut().enumerate() {
            if i % 2 == 1 {
                k.reverse();
            }
        }
    }
    let mut b = TreeBuilder::with_capacity(n);
    let mut stack = vec![(0usize, 0usize)];
    b.open(labels[0].clone());
    while let Some((node, next)) = stack.last_mut() {
        if let Some(&c) = kids[*node].get(*next) {
            *next += 1;
            b.open(labels[c].clone());
            stack.push((c, 0));
        } else {
            stack.pop();
            b.close().expect("balanced");
        }
    }
    b.finish().expect("one root")
}

fn bench_vectors(c: &mut Criterion) {
    let pairs = vectors();
    let indexed: Vec<(IndexedTree<String>, IndexedTree<String>)> = pairs
        .iter()
        .map(|((a, b), _)| (IndexedTree::new(a.clone()), IndexedTree::new(b.clone())))
        .collect();
    let options = TedOptions::default();
    let mut group = c.benchmark_group("vectors");
    group.sample_size(20);
    group.bench_function("ours", |bench| {
        bench.iter(|| {
            let mut total = 0.0;
            for ((a, b), _) in &pairs {
                total += ted::apted(a, b, &UnitCost).expect("distance");
            }
            black_box(total)
        })
    });
    group.bench_function("ours_indexed", |bench| {
        bench.iter(|| {
            let mut total = 0.0;
            for (a, b) in &indexed {
                total += apted_indexed(a, b, &UnitCost, &options).expect("distance");
            }
            black_box(total)
        })
    });
    group.bench_function("apted_crate", |bench| {
        bench.iter(|| {
            let mut total = 0.0f64;
            for (_, (a, b)) in &pairs {
                total +=
                    f64::from(apted::APTED::new(StringUnitCostModel).compute_edit_distance(a, b));
            }
            black_box(total)
        })
    });
    group.finish();
}

fn bench_trees200(c: &mut Criterion) {
    bench_shapes(
        c,
        200,
        &["random", "deep", "bushy", "binary", "zigzag", "limbs"],
        20,
    );
}

fn bench_trees1000(c: &mut Criterion) {
    bench_shapes(c, 1000, &["random", "zigzag"], 10);
}

fn bench_shapes(c: &mut Criterion, n: usize, shapes: &[&str], samples: usize) {
    let p = BracketStringInputParser::new();
    for &shape in shapes {
        let (a, b) = (shaped(shape, n, 1), shaped(shape, n, 2));
        let (pa, pb) = (
            p.from_string(&to_bracket(&a)),
            p.from_string(&to_bracket(&b)),
        );
        // same answer before timing anything
        let ours = ted::apted(&a, &b, &UnitCost).expect("distance");
        let theirs = apted::APTED::new(StringUnitCostModel).compute_edit_distance(&pa, &pb);
        assert_eq!(
            ours,
            f64::from(theirs),
            "{shape}: ours {ours}, apted crate {theirs}"
        );
        let mut group = c.benchmark_group(format!("trees{n}/{shape}"));
        group.sample_size(samples);
        group.bench_function("ours", |bench| {
            bench.iter(|| black_box(ted::apted(&a, &b, &UnitCost).expect("distance")))
        });
        group.bench_function("apted_crate", |bench| {
            bench.iter(|| {
                black_box(apted::APTED::new(StringUnitCostModel).compute_edit_distance(&pa, &pb))
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench_vectors, bench_trees200, bench_trees1000);
criterion_main!(benches);
