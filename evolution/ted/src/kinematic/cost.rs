//! The kinematic-tree cost model ([`KinematicCost`]) over [`BodyLabel`]s.
//!
//! * delete = insert = `node + size·(length + radius) + joint·#joints`: removing a big,
//!   jointed limb costs more than a small bare one.
//! * rename = `min(del(a) + ins(b), r(a, b))` with `r` the sum of
//!   - `shape·[types differ]`,
//!   - `size·(|Δlength| + |Δradius|)`,
//!   - `direction·|u − v| / 2` for the unit limb directions u, v (0 same, 1 opposite; 1 when
//!     only one limb has a direction),
//!   - `offset·|Δattachment|`,
//!   - `joints(a, b)`: the two joint sets matched optimally (up to [`MAX_MATCHED_JOINTS`]
//!     joints; beyond, in sorted order), an unmatched joint costing `joint`, a matched pair
//!     `min(2·joint, axis·min(|u − v|, |u + v|) / √2 + range·Δrange + gear·min(1,
//!     |Δgear|/gear_ref))` for unit axes u, v (a distance between lines: 0 same line, 1
//!     perpendicular), or `2·joint` when their types differ.
//!
//! Rename is 0 for equal labels, symmetric, and never more than delete + insert. Every term is
//! a metric on its attribute (chord distances on the sphere and between lines — the
//! antipodal quotient — are metrics, capped and truncated metrics stay metrics; chords are
//! used rather than angles because they need no `acos` in the innermost loop) and
//! `|del(a) − del(b)| <= r(a, b)`, so the costs form a metric on labels plus the empty label
//! and the tree edit distance is a metric too (with up to [`MAX_MATCHED_JOINTS`] joints per
//! body).

use std::f64::consts::PI;

use super::label::{BodyLabel, JointLabel, Kind, UNIT_QUANTUM};
use crate::cost::CostModel;

/// Joint sets up to this size are matched optimally (by trying every assignment); larger
/// ones are paired in sorted order.
pub const MAX_MATCHED_JOINTS: usize = 4;

/// Weights of the kinematic-tree cost model (all in "one body" units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KinematicCost {
    /// Base cost of deleting or inserting a body (default: 1).
    pub node: f64,
    /// Per metre of limb length plus radius, in delete/insert and in rename's |Δlength| +
    /// |Δradius| (default: 1 per m). One weight for both keeps the model a metric.
    pub size: f64,
    /// Rename: the limb shapes differ (default: 0.5).
    pub shape: f64,
    /// Rename: × |u − v| / 2 between the unit limb directions (1 for opposite directions, and
    /// when only one limb has a direction) (default: 0.5).
    pub direction: f64,
    /// Rename: per metre between the attachment points (default: 0.5 per m).
    pub offset: f64,
    /// Per joint in delete/insert, and per unmatched joint in rename; a matched pair costs at
    /// most twice this (default: 0.5).
    pub joint: f64,
    /// Matched joints: × min(|u − v|, |u + v|) / √2 between the unit axes, a distance between
    /// lines (1 for perpendicular axes) (default: 0.5).
    pub axis: f64,
    /// Matched joints: × (|Δlow| + |Δhigh|) / 2π for hinges (rad) or / 2 m for slides, or × 1
    /// when only one is limited (default: 0.5).
    pub range: f64,
    /// Matched joints: × min(1, |Δgear| / `gear_ref`) (default: 0.25).
    pub gear: f64,
    /// Gear difference that counts fully (default: 100).
    pub gear_ref: f64,
}

impl Default for KinematicCost {
    fn default() -> Self {
        KinematicCost {
            node: 1.0,
            size: 1.0,
            shape: 0.5,
            direction: 0.5,
            offset: 0.5,
            joint: 0.5,
            axis: 0.5,
            range: 0.5,
            gear: 0.25,
            gear_ref: 100.0,
        }
    }
}

impl KinematicCost {
    /// Cost of deleting (or inserting) a body with this label.
    #[inline]
    pub fn body_cost(&self, a: &BodyLabel) -> f64 {
        self.node + self.size * (a.length_m() + a.radius_m()) + self.joint * a.joints.len() as f64
    }

    /// The rename cost before capping at delete + insert.
    pub fn difference(&self, a: &BodyLabel, b: &BodyLabel) -> f64 {
        let mut r = 0.0;
        if a.shape != b.shape {
            r += self.shape;
        }
        r +=
            self.size * ((a.length_m() - b.length_m()).abs() + (a.radius_m() - b.radius_m()).abs());
        r += self.direction
            * match (a.direction == [0; 3], b.direction == [0; 3]) {
                (false, false) => {
                    (0.5 * UNIT_QUANTUM * norm_diff(&a.direction, &b.direction, 1)).min(1.0)
                }
                (true, true) => 0.0,
                _ => 1.0,
            };
        let (p, q) = (a.offset_m(), b.offset_m());
        let gap = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        r + self.offset * gap + self.joints(&a.joints, &b.joints)
    }

    /// Distance between two joints (`None` = no joint).
    fn joint_pair(&self, a: Option<&JointLabel>, b: Option<&JointLabel>) -> f64 {
        let (a, b) = match (a, b) {
            (None, None) => return 0.0,
            (Some(_), None) | (None, Some(_)) => return self.joint,
            (Some(a), Some(b)) => (a, b),
        };
        let cap = 2.0 * self.joint;
        if a.kind != b.kind {
            return cap;
        }
        if a == b {
            return 0.0;
        }
        let mut d = 0.0;
        if a.axis != [0; 3] && b.axis != [0; 3] {
            let line = norm_diff(&a.axis, &b.axis, 1).min(norm_diff(&a.axis, &b.axis, -1));
            d += self.axis * (UNIT_QUANTUM * line / std::f64::consts::SQRT_2).min(1.0);
        }
        if matches!(a.kind, Kind::Hinge | Kind::Slide) {
            let scale = if a.kind == Kind::Hinge { 2.0 * PI } else { 2.0 };
            d += self.range
                * match (a.range_value(), b.range_value()) {
                    (Some(p), Some(q)) => ((p[0] - q[0]).abs() + (p[1] - q[1]).abs()) / scale,
                    (None, None) => 0.0,
                    _ => 1.0,
                };
        }
        if self.gear_ref > 0.0 {
            d += self.gear * ((a.gear_value() - b.gear_value()).abs() / self.gear_ref).min(1.0);
        }
        d.min(cap)
    }

    /// Cheapest matching of two joint sets.
    fn joints(&self, a: &[JointLabel], b: &[JointLabel]) -> f64 {
        if a == b {
            return 0.0;
        }
        let k = a.len().max(b.len());
        if k > MAX_MATCHED_JOINTS {
            return (0..k).map(|i| self.joint_pair(a.get(i), b.get(i))).sum();
        }
        // pairwise costs, padded with "no joint"
        let mut pair = [[0.0f64; MAX_MATCHED_JOINTS]; MAX_MATCHED_JOINTS];
        for (i, row) in pair.iter_mut().enumerate().take(k) {
            for (j, cell) in row.iter_mut().enumerate().take(k) {
                *cell = self.joint_pair(a.get(i), b.get(j));
            }
        }
        let mut best = f64::INFINITY;
        let mut perm = [0usize, 1, 2, 3];
        permutations(&mut perm[..k], &mut |p| {
            let c: f64 = p.iter().enumerate().map(|(i, &j)| pair[i][j]).sum();
            best = best.min(c);
        });
        best
    }
}

/// Calls `f` on every permutation of `items` (Heap's algorithm, iterative).
fn permutations(items: &mut [usize], f: &mut impl FnMut(&[usize])) {
    let n = items.len();
    let mut c = vec![0usize; n];
    f(items);
    let mut i = 0;
    while i < n {
        if c[i] < i {
            if i % 2 == 0 {
                items.swap(0, i);
            } else {
                items.swap(c[i], i);
            }
            f(items);
            c[i] += 1;
            i = 0;
        } else {
            c[i] = 0;
            i += 1;
        }
    }
}

/// `|u − sign·v|` of two quantized vectors, in quanta. (The quantized unit vectors are unit
/// only to within a quantum; the terms using this are capped at 1, which keeps them metrics.)
#[inline]
fn norm_diff(u: &[i32; 3], v: &[i32; 3], sign: i32) -> f64 {
    let d = |i: usize| f64::from(u[i] - sign * v[i]);
    (d(0) * d(0) + d(1) * d(1) + d(2) * d(2)).sqrt()
}

impl CostModel<BodyLabel> for KinematicCost {
    fn del(&self, a: &BodyLabel) -> f64 {
        self.body_cost(a)
    }
    fn ins(&self, b: &BodyLabel) -> f64 {
        self.body_cost(b)
    }
    fn ren(&self, a: &BodyLabel, b: &BodyLabel) -> f64 {
        if a == b {
            return 0.0;
        }
        self.difference(a, b)
            .min(self.body_cost(a) + self.body_cost(b))
    }
}

/// Unit costs on the tree shape alone (every label equal): the paper's structural TED.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TopologyCost;

impl CostModel<()> for TopologyCost {
    fn del(&self, _: &()) -> f64 {
        1.0
    }
    fn ins(&self, _: &()) -> f64 {
        1.0
    }
    fn ren(&self, _: &(), _: &()) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematic::Shape;

    fn capsule(length: i64, joints: Vec<JointLabel>) -> BodyLabel {
        BodyLabel {
            shape: Shape::Capsule,
            joints,
            length,
            radius: 50,
            direction: [0, 0, -1000],
            offset: [0; 3],
        }
    }

    fn hinge(axis: [i32; 3], range: Option<[i64; 2]>, gear: i64) -> JointLabel {
        JointLabel {
            kind: Kind::Hinge,
            axis,
            range,
            gear,
        }
    }

    #[test]
    fn rename_is_zero_for_equal_labels_and_capped_by_delete_plus_insert() {
        let c = KinematicCost::default();
        let a = capsule(400, vec![hinge([0, 1000, 0], Some([-500, 500]), 2000)]);
        assert_eq!(c.ren(&a, &a.clone()), 0.0);
        let big = BodyLabel {
            shape: Shape::Box,
            joints: vec![],
            length: 5000,
            radius: 2000,
            direction: [1000, 0, 0],
            offset: [100, 0, 0],
        };
        assert!(c.ren(&a, &big) <= c.del(&a) + c.ins(&big));
        assert_eq!(c.ren(&a, &big), c.ren(&big, &a));
    }

    #[test]
    fn delete_grows_with_limb_size_and_joints() {
        let c = KinematicCost::default();
        let short = capsule(100, vec![]);
        let long = capsule(900, vec![]);
        let jointed = capsule(900, vec![hinge([1000, 0, 0], None, 0)]);
        assert!(c.del(&short) < c.del(&long) && c.del(&long) < c.del(&jointed));
        assert!((c.del(&long) - (1.0 + 0.9 + 0.05)).abs() < 1e-12);
    }

    #[test]
    fn joint_matching_ignores_joint_order_and_axis_sign_conventions() {
        let c = KinematicCost::default();
        let x = hinge([1000, 0, 0], Some([-500, 500]), 0);
        let y = hinge([0, 1000, 0], Some([-500, 500]), 0);
        // optimal matching: {x, y} vs {y, x'} pairs x with x'
        let x2 = hinge([1000, 0, 0], Some([-400, 500]), 0);
        let d = c.joints(&[x, y], &[y, x2]);
        assert!((d - 0.5 * 0.1 / (2.0 * PI)).abs() < 1e-12, "{d}");
        // perpendicular axes cost the full axis weight, opposite axes nothing (same line)
        assert!((c.joint_pair(Some(&x), Some(&y)) - 0.5).abs() < 1e-12);
        let flipped = hinge([-1000, 0, 0], Some([-500, 500]), 0);
        assert!(c.joint_pair(Some(&x), Some(&flipped)).abs() < 1e-12);
        // a missing joint costs `joint`; different kinds the cap
        assert_eq!(c.joints(&[x], &[]), 0.5);
        let ball = JointLabel {
            kind: Kind::Ball,
            axis: [0; 3],
            range: None,
            gear: 0,
        };
        assert_eq!(c.joint_pair(Some(&x), Some(&ball)), 1.0);
    }

    #[test]
    fn directions_use_the_chord_distance() {
        let c = KinematicCost::default();
        let along = |d: [i32; 3]| BodyLabel {
            direction: d,
            ..capsule(300, vec![])
        };
        let (down, up, side) = (
            along([0, 0, -1000]),
            along([0, 0, 1000]),
            along([1000, 0, 0]),
        );
        assert!((c.difference(&down, &up) - 0.5).abs() < 1e-12);
        assert!((c.difference(&down, &side) - 0.5 * 2f64.sqrt() / 2.0).abs() < 1e-12);
        let ball = BodyLabel {
            shape: Shape::Sphere,
            direction: [0; 3],
            ..capsule(300, vec![])
        };
        // shape differs (0.5) and only one has a direction (0.5)
        assert!((c.difference(&down, &ball) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn heaps_algorithm_visits_every_permutation_once() {
        for n in 0..=5 {
            let mut items: Vec<usize> = (0..n).collect();
            let mut seen = std::collections::BTreeSet::new();
            permutations(&mut items, &mut |p| {
                seen.insert(p.to_vec());
            });
            assert_eq!(seen.len(), (1..=n).product::<usize>().max(1));
        }
    }
}
