//! Random graph search (RGS, the NGE paper's second baseline): every child is a fresh random
//! design — the parent's root body (with its root joints, world and options) and a random tree
//! of 2 to 5 limbs with random attributes within the bounds. Nothing is inherited but the root.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::blind::add_random_node;
use super::builtin::finish;
use super::{Mutate, Offspring, OperatorContext, OperatorError};
use crate::critic::Critique;
use crate::design::Design;
use crate::edits::MotionPlane;
use crate::individual::Individual;

/// The RGS baseline.
#[derive(Debug, Clone)]
pub struct RgsOperator {
    /// Limbs of a random design, inclusive range (default: [2, 5]; NGE starts with 3–6 bodies).
    pub limbs: [usize; 2],
}

impl Default for RgsOperator {
    fn default() -> Self {
        RgsOperator { limbs: [2, 5] }
    }
}

impl Mutate for RgsOperator {
    fn name(&self) -> &str {
        "rgs"
    }

    fn mutate(
        &self,
        parent: &Individual,
        _critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let model = super::parse_parent(parent)?;
        let mut base = Design::from_model(&model);
        let plane = MotionPlane::for_task(ctx.task);
        let b = ctx.bounds;
        // keep one limb as the template for joints, motors and capsules, then clear the tree
        let template = base.roots.first().and_then(|r| r.children.first().cloned());
        let Some(template) = template else {
            return Err(OperatorError(
                "the parent has no limb to take materials from".into(),
            ));
        };
        if let Some(r) = base.roots.first_mut() {
            r.children = vec![template];
        }
        let mut last = String::from("no design");
        for _ in 0..16 {
            let mut d = base.clone();
            let hi = self.limbs[1].min(b.bodies[1].saturating_sub(1)).max(1);
            let lo = self.limbs[0].clamp(1, hi);
            let target = rng.random_range(lo..=hi);
            // the first random limb goes on the root and replaces the template
            if add_random_node(&mut d, b, &plane, false, Some(vec![0]), rng).is_none() {
                continue;
            }
            d.roots[0].children.remove(0);
            let mut added = 1;
            let mut tries = 0;
            while added < target && tries < 4 * target {
                tries += 1;
                if add_random_node(&mut d, b, &plane, false, None, rng).is_some() {
                    added += 1;
                }
            }
            match finish(&d, &model, b) {
                Ok((xml, _)) => {
                    return Ok(Offspring {
                        xml,
                        edit: "random_design".into(),
                        description: format!("random design with {} limbs", d.body_count() - 1),
                    });
                }
                Err(e) => last = e,
            }
        }
        Err(OperatorError(format!(
            "no valid random design in 16 attempts (last: {last})"
        )))
    }
}
