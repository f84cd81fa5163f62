//! The built-in semantic operator, the offline default: one physically meaningful edit of the
//! kinematic tree per child — scale a limb's length or radius, rotate a limb, change a joint
//! range or a motor's gear, add or remove a segment with its joint and motor, add a mirrored
//! limb pair — chosen to follow the critique when it names a change; and crossover by
//! grafting a limb of one parent onto another. Every child is recompiled and checked against
//! the bounds before it is returned, so its output is always a valid design.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::{Crossover, Mutate, Offspring, OperatorContext, OperatorError};
use crate::bounds::DesignBounds;
use crate::codec;
use crate::critic::{Critique, Focus};
use crate::design::{Design, NodePath};
use crate::edits::{self, MotionPlane};
use crate::individual::Individual;

/// Edits tried before the operator gives up on a parent.
const ATTEMPTS: usize = 16;

/// The built-in operator.
#[derive(Debug, Clone)]
pub struct BuiltinOperator {
    /// Probability of following the critique's named change when there is one (default: 0.75).
    pub follow_critique: f64,
}

impl Default for BuiltinOperator {
    fn default() -> Self {
        BuiltinOperator {
            follow_critique: 0.75,
        }
    }
}

/// The edits the operator can make (names as recorded in `individuals.jsonl`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edit {
    Lengthen,
    Shorten,
    Radius,
    Rotate,
    Range,
    Gear,
    AddSegment,
    RemoveSegment,
    MirroredPair,
}

impl Edit {
    fn name(self) -> &'static str {
        match self {
            Edit::Lengthen | Edit::Shorten => "scale_length",
            Edit::Radius => "scale_radius",
            Edit::Rotate => "rotate_limb",
            Edit::Range => "joint_range",
            Edit::Gear => "gear",
            Edit::AddSegment => "add_segment",
            Edit::RemoveSegment => "remove_segment",
            Edit::MirroredPair => "mirrored_pair",
        }
    }
}

const WEIGHTS: [(Edit, f64); 9] = [
    (Edit::Lengthen, 0.12),
    (Edit::Shorten, 0.10),
    (Edit::Radius, 0.08),
    (Edit::Rotate, 0.15),
    (Edit::Range, 0.10),
    (Edit::Gear, 0.15),
    (Edit::AddSegment, 0.12),
    (Edit::RemoveSegment, 0.10),
    (Edit::MirroredPair, 0.08),
];

fn pick_edit(rng: &mut ChaCha8Rng) -> Edit {
    let total: f64 = WEIGHTS.iter().map(|w| w.1).sum();
    let mut x = rng.random_range(0.0..total);
    for (e, w) in WEIGHTS {
        if x < w {
            return e;
        }
        x -= w;
    }
    Edit::Gear
}

fn path_of_body(d: &Design, body: &str) -> Option<NodePath> {
    d.paths()
        .into_iter()
        .find(|p| d.node(p).is_some_and(|n| n.body.name == body))
}

fn path_of_joint(d: &Design, joint: &str) -> Option<NodePath> {
    d.paths().into_iter().find(|p| {
        d.node(p)
            .is_some_and(|n| n.joints.iter().any(|j| j.name == joint))
    })
}

fn random_path(
    d: &Design,
    rng: &mut ChaCha8Rng,
    filter: impl Fn(&NodePath) -> bool,
) -> Option<NodePath> {
    let paths: Vec<NodePath> = d.paths().into_iter().filter(|p| filter(p)).collect();
    (!paths.is_empty()).then(|| paths[rng.random_range(0..paths.len())].clone())
}

/// Applies one edit (at `target`, or a random place) and returns a description.
fn apply(
    d: &mut Design,
    edit: Edit,
    target: Option<NodePath>,
    grow: Option<bool>,
    ctx: &OperatorContext<'_>,
    rng: &mut ChaCha8Rng,
) -> Option<String> {
    // grow: Some(true) = the critique asks for more (wider, stronger, thicker)
    let up = |rng: &mut ChaCha8Rng, p_up: f64| grow.unwrap_or_else(|| rng.random_bool(p_up));
    let b = ctx.bounds;
    let plane = MotionPlane::for_task(ctx.task);
    let non_root = |p: &NodePath| p.len() > 1;
    let body_name =
        |d: &Design, p: &NodePath| d.node(p).map(|n| n.body.name.clone()).unwrap_or_default();
    match edit {
        Edit::Lengthen | Edit::Shorten => {
            let p = target.or_else(|| random_path(d, rng, |_| true))?;
            let f = if edit == Edit::Lengthen {
                rng.random_range(1.1..1.35)
            } else {
                rng.random_range(0.7..0.9)
            };
            let l = edits::scale_length(d, &p, f, b)?;
            Some(format!(
                "limb of `{}` scaled by {f:.2} to {l:.3} m",
                body_name(d, &p)
            ))
        }
        Edit::Radius => {
            let p = target.or_else(|| random_path(d, rng, |_| true))?;
            let f = if up(rng, 0.5) {
                rng.random_range(1.1..1.4)
            } else {
                rng.random_range(0.7..0.9)
            };
            let r = edits::scale_radius(d, &p, f, b)?;
            Some(format!(
                "radius of `{}` scaled by {f:.2} to {r:.3} m",
                body_name(d, &p)
            ))
        }
        Edit::Rotate => {
            let p = target
                .filter(non_root)
                .or_else(|| random_path(d, rng, non_root))?;
            let a = rng.random_range(0.1..0.45) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            edits::rotate_limb(d, &p, a, &plane)?;
            Some(format!(
                "limb `{}` rotated by {:.0}°",
                body_name(d, &p),
                a.to_degrees()
            ))
        }
        Edit::Range => {
            let p = target.or_else(|| random_path(d, rng, non_root))?;
            let f = if up(rng, 0.6) {
                rng.random_range(1.15..1.5)
            } else {
                rng.random_range(0.7..0.9)
            };
            edits::scale_joint_range(d, &p, f, b)?;
            Some(format!(
                "joint range of `{}` scaled by {f:.2}",
                body_name(d, &p)
            ))
        }
        Edit::Gear => {
            let p = target.or_else(|| random_path(d, rng, |p| p.len() > 1))?;
            let f = if up(rng, 0.6) {
                rng.random_range(1.15..1.45)
            } else {
                rng.random_range(0.7..0.9)
            };
            edits::scale_gear(d, &p, f, b)?;
            Some(format!("gear of `{}` scaled by {f:.2}", body_name(d, &p)))
        }
        Edit::AddSegment => {
            let max_depth = b.max_depth;
            let max_children = b.max_children;
            let fits = |d: &Design, p: &NodePath| {
                p.len() <= max_depth && d.node(p).is_some_and(|n| n.children.len() < max_children)
            };
            let p = target.filter(|p| fits(d, p)).or_else(|| {
                let dd = &*d;
                random_path(dd, rng, |p| {
                    p.len() > 1 && fits(dd, p) && dd.node(p).is_some_and(|n| n.children.is_empty())
                })
            })?;
            let new = edits::add_segment(d, &p)?;
            Some(format!(
                "segment `{}` added below `{}`",
                body_name(d, &new),
                body_name(d, &p)
            ))
        }
        Edit::RemoveSegment => {
            let removable = |d: &Design, p: &NodePath| {
                p.len() > 1
                    && d.node(p).is_some_and(|n| n.children.is_empty())
                    && (p.len() > 2 || d.roots[p[0]].children.len() > 1)
            };
            let p = target.filter(|p| removable(d, p)).or_else(|| {
                let dd = &*d;
                random_path(dd, rng, |p| removable(dd, p))
            })?;
            let name = body_name(d, &p);
            d.remove(&p)?;
            Some(format!("segment `{name}` removed with its joint and motor"))
        }
        Edit::MirroredPair => {
            let n = d.roots.first()?.children.len();
            if n == 0 || n + 2 > b.max_children {
                return None;
            }
            let limb = rng.random_range(0..n);
            let a = rng.random_range(-0.6..0.6);
            let [pa, _] = edits::add_mirrored_pair(d, limb, a, &plane)?;
            Some(format!(
                "mirrored pair `{}` added to the torso",
                body_name(d, &pa)
            ))
        }
    }
}

fn focus_edit(d: &Design, focus: &Focus) -> Option<(Edit, Option<NodePath>)> {
    Some(match focus {
        Focus::LengthenLimb { body } => (Edit::Lengthen, Some(path_of_body(d, body)?)),
        Focus::ShortenLimb { body } => (Edit::Shorten, Some(path_of_body(d, body)?)),
        Focus::ThickenLimb { body } => (Edit::Radius, Some(path_of_body(d, body)?)),
        Focus::WidenJointRange { joint } => (Edit::Range, Some(path_of_joint(d, joint)?)),
        Focus::RaiseGear { joint } => (Edit::Gear, Some(path_of_joint(d, joint)?)),
        Focus::AddSegment { body } => (Edit::AddSegment, Some(path_of_body(d, body)?)),
        Focus::RemoveSegment { body } => (Edit::RemoveSegment, Some(path_of_body(d, body)?)),
        Focus::AddMirroredPair => (Edit::MirroredPair, None),
    })
}

/// Recompiles an edited design and checks it: bounds, and no limb pushed further into the
/// floor than the parent's. Returns the canonical XML and hash.
pub(crate) fn finish(
    d: &Design,
    parent: &mjcf::Model,
    bounds: &DesignBounds,
) -> Result<(String, String), String> {
    let mut m = codec::recompile(&d.to_model())?;
    edits::check_bounds(&m, bounds)?;
    if let (Some(c_child), Some(c_parent)) = (edits::clearance(&m), edits::clearance(parent)) {
        // an edit must not push the robot further into the floor than its parent was: lift it
        // so its lowest point is where the parent's was (or on the floor)
        let target = c_parent.min(0.0);
        if c_child < target - 1e-6 {
            let mut lifted = d.clone();
            edits::lift(&mut lifted, target - c_child);
            m = codec::recompile(&lifted.to_model())?;
            match edits::clearance(&m) {
                Some(c) if c >= target - 1e-6 => {}
                _ => {
                    return Err(format!(
                        "a limb would start {:.3} m inside the floor",
                        -c_child
                    ));
                }
            }
        }
    }
    Ok((codec::write(&m), codec::hash(&m)))
}

impl Mutate for BuiltinOperator {
    fn name(&self) -> &str {
        "builtin"
    }

    fn mutate(
        &self,
        parent: &Individual,
        critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let model = super::parse_parent(parent)?;
        let base = Design::from_model(&model);
        let parent_hash = codec::hash(&model);
        let mut last = String::from("no edit applies to this design");
        let focus = critique.and_then(|c| c.focus.as_ref());
        let follow = focus.is_some() && rng.random_bool(self.follow_critique.clamp(0.0, 1.0));
        for attempt in 0..ATTEMPTS {
            let (edit, target, grow) =
                match (attempt, follow, focus.and_then(|f| focus_edit(&base, f))) {
                    (0, true, Some((e, t))) => (e, t, Some(true)),
                    _ => (pick_edit(rng), None, None),
                };
            let mut d = base.clone();
            let Some(what) = apply(&mut d, edit, target, grow, ctx, rng) else {
                continue;
            };
            match finish(&d, &model, ctx.bounds) {
                Ok((xml, hash)) if hash != parent_hash => {
                    let guided = attempt == 0 && follow;
                    return Ok(Offspring {
                        xml,
                        edit: format!("{}{}", edit.name(), if guided { "+critique" } else { "" }),
                        description: what,
                    });
                }
                Ok(_) => last = format!("{what}: no change"),
                Err(e) => last = format!("{what}: {e}"),
            }
        }
        Err(OperatorError(format!(
            "no valid edit in {ATTEMPTS} attempts (last: {last})"
        )))
    }
}

impl Crossover for BuiltinOperator {
    fn name(&self) -> &str {
        "builtin"
    }

    fn crossover(
        &self,
        parents: &[&Individual],
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let [a, b, ..] = parents else {
            return Err(OperatorError("crossover needs two parents".into()));
        };
        let ma = super::parse_parent(a)?;
        let mb = super::parse_parent(b)?;
        let (da, db) = (Design::from_model(&ma), Design::from_model(&mb));
        let donors = db.roots.first().map_or(0, |r| r.children.len());
        let slots = da.roots.first().map_or(0, |r| r.children.len());
        if donors == 0 {
            return Err(OperatorError(format!(
                "parent {} has no limb to graft",
                b.id
            )));
        }
        let hash_a = codec::hash(&ma);
        let mut last = String::new();
        // every (donor limb, target slot) pair in a random order; `None` appends
        let mut pairs: Vec<(usize, Option<usize>)> = Vec::new();
        for dn in 0..donors {
            for t in 0..slots {
                pairs.push((dn, Some(t)));
            }
            if slots < ctx.bounds.max_children {
                pairs.push((dn, None));
            }
        }
        for i in (1..pairs.len()).rev() {
            pairs.swap(i, rng.random_range(0..=i));
        }
        for (dn, target) in pairs.into_iter().take(4 * ATTEMPTS) {
            let mut donor = db.roots[0].children[dn].clone();
            if let Some(t) = target {
                // the grafted limb takes the place of the limb it replaces
                donor.body.pos = da.roots[0].children[t].body.pos;
            }
            let mut d = da.clone();
            if edits::graft(&mut d, &donor, target).is_none() {
                continue;
            }
            match finish(&d, &ma, ctx.bounds) {
                Ok((xml, hash)) if hash != hash_a => {
                    return Ok(Offspring {
                        xml,
                        edit: if target.is_none() {
                            "graft_add".into()
                        } else {
                            "graft_replace".into()
                        },
                        description: format!(
                            "limb `{}` of {} grafted onto {}",
                            donor.body.name, b.id, a.id
                        ),
                    });
                }
                Ok(_) => last = "graft changed nothing".into(),
                Err(e) => last = e,
            }
        }
        Err(OperatorError(format!(
            "no valid graft in {ATTEMPTS} attempts (last: {last})"
        )))
    }
}
