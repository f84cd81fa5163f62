//! The semantically blind baseline: Neural Graph Evolution's graph operators
//! (`t2a.md` §5.3). Each child gets one of add node / delete subtree / perturb attributes with
//! probabilities 0.2 / 0.2 / 0.6. New nodes and perturbations are random within the design
//! bounds; nothing looks at how the parent moved. NGE has no crossover.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::builtin::finish;
use super::{Mutate, Offspring, OperatorContext, OperatorError};
use crate::bounds::DesignBounds;
use crate::codec;
use crate::critic::Critique;
use crate::design::{Design, NodePath, limb_length, primary_geom};
use crate::edits::{self, MotionPlane};
use crate::individual::Individual;
use crate::rng::normal;

/// NGE's operator mix and per-node rates.
#[derive(Debug, Clone)]
pub struct BlindOperator {
    /// Probability of "add node" (default: 0.2).
    pub add: f64,
    /// Probability of "delete subtree" (default: 0.2).
    pub delete: f64,
    /// Per-node probability of being perturbed, repeated until at least one is (default: 0.1).
    pub node_rate: f64,
    /// Probability that "add node" adds a mirrored pair (NGE's `l2-symmetry`) (default: 0.5).
    pub symmetric: f64,
}

impl Default for BlindOperator {
    fn default() -> Self {
        BlindOperator {
            add: 0.2,
            delete: 0.2,
            node_rate: 0.1,
            symmetric: 0.5,
        }
    }
}

/// Draws uniformly from a bounds interval.
pub(crate) fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

/// Adds one random limb (or a mirrored pair of random limbs on the root) somewhere legal.
pub(crate) fn add_random_node(
    d: &mut Design,
    b: &DesignBounds,
    plane: &MotionPlane,
    symmetric: bool,
    at: Option<NodePath>,
    rng: &mut ChaCha8Rng,
) -> Option<String> {
    let open: Vec<NodePath> = d
        .paths()
        .into_iter()
        .filter(|p| {
            p.len() <= b.max_depth && d.node(p).is_some_and(|n| n.children.len() < b.max_children)
        })
        .collect();
    if open.is_empty() {
        return None;
    }
    let parent = match at {
        Some(p) => p,
        None => open[rng.random_range(0..open.len())].clone(),
    };
    let angle = if plane.vertical {
        rng.random_range(-1.2..1.2)
    } else {
        rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
    };
    let dir = plane.direction(angle);
    let len = uniform(rng, [b.limb_length[0], b.limb_length[1].min(0.6)]);
    let radius = uniform(rng, b.radius);
    let half = uniform(rng, [30f64.to_radians(), 90f64.to_radians()])
        .clamp(b.joint_half_range[0], b.joint_half_range[1]);
    let gear = uniform(rng, b.gear);
    let p = edits::add_limb(d, &parent, dir, len, radius, half, gear, plane)?;
    let name = d.node(&p).map(|n| n.body.name.clone()).unwrap_or_default();
    if symmetric && parent.len() == 1 {
        let root = d.roots.first_mut()?;
        let k = *p.last()?;
        let mirrored = edits::mirror_subtree(&root.children[k], plane.mirror_axis);
        let mut m = mirrored;
        let mut taken = d.names();
        edits::rename_subtree(d, &mut m, &mut taken);
        d.roots.first_mut()?.children.push(m);
        return Some(format!("random mirrored pair `{name}` added"));
    }
    Some(format!("random limb `{name}` added"))
}

/// Removes a random child subtree of a random node that has children (never the last limb
/// of the root).
pub(crate) fn delete_random_subtree(d: &mut Design, rng: &mut ChaCha8Rng) -> Option<String> {
    let with_children: Vec<NodePath> = d
        .paths()
        .into_iter()
        .filter(|p| {
            d.node(p)
                .is_some_and(|n| n.children.len() > usize::from(p.len() == 1))
        })
        .collect();
    if with_children.is_empty() {
        return None;
    }
    let mut p = with_children[rng.random_range(0..with_children.len())].clone();
    let k = d.node(&p)?.children.len();
    p.push(rng.random_range(0..k));
    let removed = d.remove(&p)?;
    Some(format!("subtree `{}` deleted", removed.body.name))
}

/// Perturbs every attribute of random non-root nodes (each with `rate`, repeated until one
/// is chosen): length, radius, direction, joint range and gear, each by a Gaussian step of a
/// twelfth of its bounds' width, clipped to the bounds.
pub(crate) fn perturb(
    d: &mut Design,
    b: &DesignBounds,
    plane: &MotionPlane,
    rate: f64,
    rng: &mut ChaCha8Rng,
) -> Option<String> {
    let nodes: Vec<NodePath> = d.paths().into_iter().filter(|p| p.len() > 1).collect();
    if nodes.is_empty() {
        return None;
    }
    let mut chosen: Vec<NodePath> = Vec::new();
    while chosen.is_empty() {
        chosen = nodes
            .iter()
            .filter(|_| rng.random_bool(rate.clamp(1e-3, 1.0)))
            .cloned()
            .collect();
    }
    let step = |r: [f64; 2]| (r[1] - r[0]) / 12.0;
    for p in &chosen {
        let len = d
            .node(p)
            .and_then(|n| primary_geom(n).and_then(|g| limb_length(&n.geoms[g])));
        if let Some(l) = len
            && l > 1e-6
        {
            let target = DesignBounds::clamp(l + normal(rng) * step(b.limb_length), b.limb_length);
            edits::scale_length(d, p, target / l, b);
        }
        let r = d
            .node(p)
            .and_then(|n| primary_geom(n).map(|g| n.geoms[g].size[0]));
        if let Some(r) = r
            && r > 1e-6
        {
            let target = DesignBounds::clamp(r + normal(rng) * step(b.radius), b.radius);
            edits::scale_radius(d, p, target / r, b);
        }
        edits::rotate_limb(d, p, normal(rng) * std::f64::consts::PI / 12.0, plane);
        let h = d.node(p).and_then(|n| {
            n.joints
                .iter()
                .find(|j| j.limited)
                .map(|j| 0.5 * (j.range[1] - j.range[0]))
        });
        if let Some(h) = h
            && h > 1e-6
        {
            let target = DesignBounds::clamp(
                h + normal(rng) * step(b.joint_half_range),
                b.joint_half_range,
            );
            edits::scale_joint_range(d, p, target / h, b);
        }
        let g = d
            .node(p)
            .and_then(|n| n.actuators.first().map(|a| a.2.gear[0]));
        if let Some(g) = g
            && g.abs() > 1e-6
        {
            let target = DesignBounds::clamp(g + normal(rng) * step(b.gear), b.gear);
            edits::scale_gear(d, p, target / g, b);
        }
    }
    Some(format!("{} node(s) perturbed", chosen.len()))
}

impl Mutate for BlindOperator {
    fn name(&self) -> &str {
        "blind"
    }

    fn mutate(
        &self,
        parent: &Individual,
        _critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let model = super::parse_parent(parent)?;
        let base = Design::from_model(&model);
        let parent_hash = codec::hash(&model);
        let plane = MotionPlane::for_task(ctx.task);
        let b = ctx.bounds;
        let mut last = String::from("no operator applies");
        for _ in 0..16 {
            let mut d = base.clone();
            let x: f64 = rng.random();
            let n = d.body_count();
            // NGE's hard limits: a full design cannot grow, a two-body one cannot shrink
            let mut kind = if x < self.add {
                0
            } else if x < self.add + self.delete {
                1
            } else {
                2
            };
            if kind == 0 && n >= b.bodies[1] || kind == 1 && n <= b.bodies[0] {
                kind = 2;
            }
            let symmetric = rng.random_bool(self.symmetric.clamp(0.0, 1.0));
            let (edit, what) = match kind {
                0 => (
                    "add_node",
                    add_random_node(&mut d, b, &plane, symmetric, None, rng),
                ),
                1 => ("delete_subtree", delete_random_subtree(&mut d, rng)),
                _ => ("perturb", perturb(&mut d, b, &plane, self.node_rate, rng)),
            };
            let Some(what) = what else { continue };
            match finish(&d, &model, b) {
                Ok((xml, hash)) if hash != parent_hash => {
                    return Ok(Offspring {
                        xml,
                        edit: edit.into(),
                        description: what,
                    });
                }
                Ok(_) => last = format!("{what}: no change"),
                Err(e) => last = format!("{what}: {e}"),
            }
        }
        Err(OperatorError(format!(
            "no valid blind edit in 16 attempts (last: {last})"
        )))
    }
}
