//! MuJoCo's contact rules as rapier physics hooks.
//!
//! * Filtering (per geom pair, precomputed): `(contype1 & conaffinity2) || (contype2 &
//!   conaffinity1)`; never two geoms of one weld body (rapier already skips colliders of one
//!   rigid body); never a body and its parent unless the parent is the world (MuJoCo's
//!   `filterparent`, applied to weld bodies); never a pair named in `<contact><exclude>`.
//! * Per pair: friction = max of the two sliding frictions (0 when the pair's condim, the max of
//!   the two, is 1); margin = the SUM of the two margins (what MuJoCo 4.0.1 puts in
//!   `contact.includemargin`, checked: geom margins 0.03 + 0.02 give 0.05, and a sphere comes
//!   to rest 0.0496 above the plane whatever the gaps). The solver sees `dist − margin`, so a
//!   resting geom floats at the margin as in MuJoCo; `gap` does not change that rest distance
//!   in MuJoCo either and is not used.

use rapier3d::geometry::{ColliderHandle, SolverFlags};
use rapier3d::pipeline::{
    ContactModificationContext, ModifiableContacts, PairFilterContext, PhysicsHooks,
};

use mjcf::Model;

/// What one geom pair does on contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairRule {
    /// Whether the pair may collide at all.
    pub allowed: bool,
    /// Combined sliding friction.
    pub friction: f32,
    /// MuJoCo margin of the pair: a contact is reported when `dist < margin` (m).
    pub margin: f32,
    /// The distance the solver keeps between the surfaces (m) (equal to `margin`).
    pub include_margin: f32,
}

/// The precomputed pair table.
#[derive(Debug, Clone)]
pub(crate) struct ContactRules {
    ngeom: usize,
    rules: Vec<PairRule>,
}

impl ContactRules {
    /// Builds the table. `weld[g]` is the weld-body (link) identity of geom g's body and
    /// `weld_parent[g]` the weld identity of that body's parent (`usize::MAX` for the world).
    pub(crate) fn new(model: &Model, weld_of_body: &[usize]) -> Self {
        let ngeom = model.geoms.len();
        let mut rules = vec![
            PairRule {
                allowed: false,
                friction: 0.0,
                margin: 0.0,
                include_margin: 0.0,
            };
            ngeom * ngeom
        ];
        // Weld body of each body's parent weld body (MuJoCo: body_weldid[body_parentid[weld]]).
        let weld_parent = |w: usize| -> usize { weld_of_body[model.bodies[w].parent] };
        let excluded = |b1: usize, b2: usize| {
            model
                .contact_excludes
                .iter()
                .any(|&(x, y)| (x == b1 && y == b2) || (x == b2 && y == b1))
        };
        for g1 in 0..ngeom {
            for g2 in 0..ngeom {
                if g1 == g2 {
                    continue;
                }
                let a = &model.geoms[g1];
                let b = &model.geoms[g2];
                let w1 = weld_of_body[a.body];
                let w2 = weld_of_body[b.body];
                let bits = (a.contype & b.conaffinity) != 0 || (b.contype & a.conaffinity) != 0;
                let same = w1 == w2;
                let parent_child =
                    (w1 != 0 && w2 != 0) && (weld_parent(w1) == w2 || weld_parent(w2) == w1);
                let allowed = bits && !same && !parent_child && !excluded(a.body, b.body);
                let condim = a.condim.max(b.condim);
                let friction = if condim <= 1 {
                    0.0
                } else {
                    a.friction[0].max(b.friction[0])
                };
                let margin = a.margin + b.margin;
                rules[g1 * ngeom + g2] = PairRule {
                    allowed,
                    friction: friction as f32,
                    margin: margin as f32,
                    include_margin: margin as f32,
                };
            }
        }
        ContactRules { ngeom, rules }
    }

    /// The rule of a geom pair (symmetric).
    pub(crate) fn rule(&self, g1: usize, g2: usize) -> PairRule {
        self.rules[g1 * self.ngeom + g2]
    }

    /// Whether geom `g` can collide with anything.
    pub(crate) fn geom_collides(&self, g: usize) -> bool {
        (0..self.ngeom).any(|o| self.rule(g, o).allowed)
    }

    /// Largest margin of any allowed pair (m).
    pub(crate) fn max_margin(&self) -> f32 {
        self.rules
            .iter()
            .filter(|r| r.allowed)
            .map(|r| r.margin.max(r.include_margin))
            .fold(0.0, f32::max)
    }
}

/// The hooks object handed to the rapier pipeline. Colliders carry their geom index in
/// `user_data`.
pub(crate) struct MujocoHooks {
    /// Pair table.
    pub rules: ContactRules,
}

fn geom_of(colliders: &rapier3d::geometry::ColliderSet, h: ColliderHandle) -> Option<usize> {
    colliders.get(h).map(|c| c.user_data as usize)
}

impl PhysicsHooks for MujocoHooks {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let g1 = geom_of(context.colliders, context.collider1)?;
        let g2 = geom_of(context.colliders, context.collider2)?;
        if g1 < self.rules.ngeom && g2 < self.rules.ngeom && self.rules.rule(g1, g2).allowed {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        } else {
            None
        }
    }

    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (Some(g1), Some(g2)) = (
            geom_of(context.colliders, context.collider1),
            geom_of(context.colliders, context.collider2),
        ) else {
            return;
        };
        if g1 >= self.rules.ngeom || g2 >= self.rules.ngeom {
            return;
        }
        let rule = self.rules.rule(g1, g2);
        if let ModifiableContacts::Rigid(m) = &mut context.contacts {
            *m.friction = rule.friction;
            *m.restitution = 0.0;
            if rule.include_margin != 0.0 {
                for sc in m.solver_contacts.iter_mut() {
                    sc.dist -= rule.include_margin;
                }
            }
        }
    }
}
