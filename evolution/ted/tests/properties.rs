//! Property tests of the distance: APTED against the independent Zhang–Shasha oracle under
//! custom (non-unit) costs, with optimal and with arbitrary decomposition paths; identity,
//! symmetry, the triangle inequality for metric costs, and the unit-cost size bounds.

use proptest::prelude::*;
use ted::apted::apted_random_paths;
use ted::{
    CostModel, IndexedTree, TedOptions, Tree, TreeBuilder, UnitCost, apted, apted_with_stats,
    zhang_shasha,
};

/// A tree from a parent array (`parents[i] < i`, node 0 the root); children keep index order.
fn from_parents(labels: &[u8], parents: &[usize]) -> Tree<u8> {
    let n = labels.len();
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 1..n {
        kids[parents[i]].push(i);
    }
    let mut b = TreeBuilder::with_capacity(n);
    let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
    b.open(labels[0]);
    while let Some((node, next)) = stack.last_mut() {
        if let Some(&c) = kids[*node].get(*next) {
            *next += 1;
            b.open(labels[c]);
            stack.push((c, 0));
        } else {
            stack.pop();
            b.close().unwrap();
        }
    }
    b.finish().unwrap()
}

/// Random trees of up to `max` nodes over `alphabet` labels, in four shapes: random
/// recursive, deep (parent is usually the previous node), bushy (parent is usually an early
/// node) and caterpillar/zigzag-like (parent is one of the last two nodes).
fn tree(max: usize, alphabet: u8) -> impl Strategy<Value = Tree<u8>> {
    (1..=max, 0..4u8).prop_flat_map(move |(n, shape)| {
        (
            prop::collection::vec(0..alphabet, n),
            prop::collection::vec(any::<u32>(), n),
        )
            .prop_map(move |(labels, draws)| {
                let parents: Vec<usize> = (0..n)
                    .map(|i| match i {
                        0 => 0,
                        _ => {
                            let d = draws[i] as usize;
                            match shape {
                                0 => d % i,
                                1 => {
                                    if d.is_multiple_of(5) {
                                        d % i
                                    } else {
                                        i - 1
                                    }
                                }
                                2 => d % i.min(3),
                                _ => i - 1 - (d % i.min(2)),
                            }
                        }
                    })
                    .collect();
                from_parents(&labels, &parents)
            })
    })
}

/// Label-dependent, asymmetric costs in multiples of 1/8, so every sum is exact in f64 and
/// the algorithms must agree bit for bit.
struct Skewed;

impl CostModel<u8> for Skewed {
    fn del(&self, a: &u8) -> f64 {
        f64::from(1 + a % 4) / 4.0
    }
    fn ins(&self, b: &u8) -> f64 {
        f64::from(1 + (b * 3) % 5) / 8.0
    }
    fn ren(&self, a: &u8, b: &u8) -> f64 {
        if a == b {
            0.0
        } else {
            f64::from(1 + (a * 7 + b * 3) % 8) / 8.0
        }
    }
}

/// `Skewed` with insertions and deletions exchanged and rename arguments swapped: the cost
/// model under which d(b, a) equals d(a, b) under `Skewed`.
struct SkewedReversed;

impl CostModel<u8> for SkewedReversed {
    fn del(&self, a: &u8) -> f64 {
        Skewed.ins(a)
    }
    fn ins(&self, b: &u8) -> f64 {
        Skewed.del(b)
    }
    fn ren(&self, a: &u8, b: &u8) -> f64 {
        Skewed.ren(b, a)
    }
}

/// A metric on labels plus the empty label: del = ins = 1, ren = min(2, |a − b| / 2).
struct Metric;

impl CostModel<u8> for Metric {
    fn del(&self, _: &u8) -> f64 {
        1.0
    }
    fn ins(&self, _: &u8) -> f64 {
        1.0
    }
    fn ren(&self, a: &u8, b: &u8) -> f64 {
        (f64::from(a.abs_diff(*b)) / 2.0).min(2.0)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn apted_agrees_with_zhang_shasha_under_custom_costs(a in tree(40, 5), b in tree(40, 5)) {
        let oracle = zhang_shasha(&a, &b, &Skewed).unwrap();
        prop_assert_eq!(apted(&a, &b, &Skewed).unwrap(), oracle);
        prop_assert_eq!(apted(&a, &b, &UnitCost).unwrap(), zhang_shasha(&a, &b, &UnitCost).unwrap());
    }

    #[test]
    fn any_decomposition_path_gives_the_same_distance(a in tree(30, 4), b in tree(30, 4), seed in any::<u64>()) {
        let oracle = zhang_shasha(&a, &b, &Skewed).unwrap();
        let (d, _) = apted_random_paths(&a, &b, &Skewed, seed).unwrap();
        prop_assert_eq!(d, oracle);
    }

    #[test]
    fn distance_to_itself_is_zero(a in tree(60, 5)) {
        prop_assert_eq!(apted(&a, &a, &UnitCost).unwrap(), 0.0);
        prop_assert_eq!(apted(&a, &a, &Skewed).unwrap(), 0.0);
        prop_assert_eq!(zhang_shasha(&a, &a, &Skewed).unwrap(), 0.0);
    }

    #[test]
    fn distance_is_symmetric(a in tree(40, 4), b in tree(40, 4)) {
        prop_assert_eq!(apted(&a, &b, &UnitCost).unwrap(), apted(&b, &a, &UnitCost).unwrap());
        prop_assert_eq!(apted(&a, &b, &Metric).unwrap(), apted(&b, &a, &Metric).unwrap());
        // asymmetric costs: swapping the trees is swapping the roles of del and ins
        prop_assert_eq!(apted(&a, &b, &Skewed).unwrap(), apted(&b, &a, &SkewedReversed).unwrap());
    }

    #[test]
    fn triangle_inequality_for_metric_costs(a in tree(25, 6), b in tree(25, 6), c in tree(25, 6)) {
        let ab = apted(&a, &b, &Metric).unwrap();
        let bc = apted(&b, &c, &Metric).unwrap();
        let ac = apted(&a, &c, &Metric).unwrap();
        prop_assert!(ac <= ab + bc + 1e-9, "d(a,c) = {ac} > d(a,b) + d(b,c) = {ab} + {bc}");
        let ab = apted(&a, &b, &UnitCost).unwrap();
        let bc = apted(&b, &c, &UnitCost).unwrap();
        let ac = apted(&a, &c, &UnitCost).unwrap();
        prop_assert!(ac <= ab + bc);
    }

    #[test]
    fn unit_cost_distance_lies_between_the_size_bounds(a in tree(60, 3), b in tree(60, 3)) {
        let d = apted(&a, &b, &UnitCost).unwrap();
        let (n, m) = (a.len() as f64, b.len() as f64);
        prop_assert!((n - m).abs() <= d && d <= n + m, "d = {d}, sizes {n} and {m}");
        prop_assert_eq!(d.fract(), 0.0);
    }
}

/// A chain (each node the only child of the previous) of `n` nodes labelled by `label(i)`.
fn chain(n: usize, label: impl Fn(usize) -> u8) -> Tree<u8> {
    let mut b = TreeBuilder::with_capacity(n);
    for i in 0..n {
        b.open(label(i));
    }
    for _ in 0..n {
        b.close().unwrap();
    }
    b.finish().unwrap()
}

#[test]
fn ten_thousand_deep_chain_needs_no_recursion() {
    let deep = chain(10_000, |i| (i % 3) as u8);
    let small = chain(200, |i| (i % 2) as u8);
    let d = apted(&deep, &small, &UnitCost).unwrap();
    assert_eq!(d, zhang_shasha(&deep, &small, &UnitCost).unwrap());
    // at most 200 nodes map, and the map along a chain keeps order: d ≥ 9800
    assert!((9800.0..=10_200.0).contains(&d), "{d}");
    // 10⁴ × 10⁴ exceeds the default table limit: a clear error, not an allocation failure
    assert!(matches!(
        apted(&deep, &deep, &UnitCost),
        Err(ted::TedError::TooLarge { .. })
    ));
}

#[test]
fn two_hundred_deep_trees_of_every_kind() {
    let c = chain(200, |i| (i % 4) as u8);
    let star = ted::Tree::node(0u8, (0..199).map(|i| Tree::leaf((i % 4) as u8)));
    for (a, b) in [(&c, &star), (&star, &c), (&c, &c)] {
        assert_eq!(
            apted(a, b, &Skewed).unwrap(),
            zhang_shasha(a, b, &Skewed).unwrap()
        );
    }
}

#[test]
fn all_four_single_path_functions_run_and_agree() {
    // zigzag and comb shapes make the optimal strategy use inner paths
    let zigzag = {
        let mut parents = vec![0usize];
        for i in 1..60 {
            parents.push(if i < 3 { 0 } else { i - 2 + (i % 2) });
        }
        from_parents(
            &(0..60).map(|i| (i % 3) as u8).collect::<Vec<_>>(),
            &parents,
        )
    };
    let bushy = from_parents(
        &(0..60).map(|i| (i % 4) as u8).collect::<Vec<_>>(),
        &(0..60)
            .map(|i| if i == 0 { 0 } else { (i - 1) / 2 })
            .collect::<Vec<_>>(),
    );
    let (a, b) = (IndexedTree::new(zigzag), IndexedTree::new(bushy));
    let (d, stats) = apted_with_stats(&a, &b, &Skewed, &TedOptions::default()).unwrap();
    assert_eq!(d, zhang_shasha(a.tree(), b.tree(), &Skewed).unwrap());
    assert!(
        stats.spf1 > 0 && stats.spf_left + stats.spf_right > 0,
        "{stats:?}"
    );
    // random paths exercise the all-path function heavily
    let (d2, stats) = apted_random_paths(a.tree(), b.tree(), &Skewed, 7).unwrap();
    assert_eq!(d2, d);
    assert!(stats.spf_all > 10, "{stats:?}");
}
