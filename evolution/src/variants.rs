//! A reproducible set of designs for calibrating a fitness: the task's seed designs plus
//! operator variants of them — chains of one to [`MAX_DEPTH`] mutations of a seed, the kind
//! of design an evolution run has to rank in its first generations. The same inputs (seeds,
//! operator, validator, seed) always give the same designs, in the same order.

use crate::engine::SeedDesign;
use crate::individual::Individual;
use crate::operators::{Mutate, OperatorContext};
use crate::rng::{Purpose, stream};
use crate::validate::Validator;

/// Longest chain of mutations a variant is made by.
pub const MAX_DEPTH: usize = 3;

/// Attempts per requested variant before the set is declared impossible.
const ATTEMPTS_PER_VARIANT: usize = 8;

/// One design of a calibration set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SetDesign {
    /// File-name-safe label: `seed-<file stem>` or `var<k>-<seed stem>`.
    pub label: String,
    /// Canonical XML.
    pub xml: String,
    /// Canonical hash.
    pub hash: String,
    /// The seed design it descends from (its own label for a seed).
    pub seed: String,
    /// The edits that made it, in order (empty for a seed).
    pub edits: Vec<String>,
}

impl SetDesign {
    /// Whether it is one of the seed designs.
    pub fn is_seed(&self) -> bool {
        self.edits.is_empty()
    }
}

/// Why a design set could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VariantError {
    /// A seed design failed validation.
    #[error("seed design {name} is invalid: {reason}")]
    InvalidSeed {
        /// File name.
        name: String,
        /// The validator's reason.
        reason: String,
    },
    /// No seed designs were given.
    #[error("no seed designs given")]
    NoSeeds,
    /// The operator could not produce enough distinct valid variants.
    #[error("only {made} of {wanted} distinct valid variants after {attempts} attempts")]
    TooFew {
        /// Variants made.
        made: usize,
        /// Variants requested.
        wanted: usize,
        /// Attempts spent.
        attempts: usize,
    },
}

fn stem(name: &str) -> String {
    let s = name.strip_suffix(".xml").unwrap_or(name);
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The seed designs (validated, in the given order) followed by `variants` distinct valid
/// variants. Variant `k` descends from seed `k mod #seeds` by a chain of
/// `1 + (k / #seeds) mod MAX_DEPTH` mutations; every step is validated and every design is
/// distinct from all earlier ones (by canonical hash). All randomness comes from
/// `stream(seed, Operator, [k, attempt, step])`.
pub fn design_set(
    seeds: &[SeedDesign],
    variants: usize,
    mutate: &dyn Mutate,
    validator: &dyn Validator,
    ctx: &OperatorContext<'_>,
    seed: u64,
) -> Result<Vec<SetDesign>, VariantError> {
    if seeds.is_empty() {
        return Err(VariantError::NoSeeds);
    }
    let mut out: Vec<SetDesign> = Vec::new();
    for s in seeds {
        let v = validator
            .validate(&s.xml)
            .map_err(|reason| VariantError::InvalidSeed {
                name: s.name.clone(),
                reason: reason.to_string(),
            })?;
        if out.iter().any(|d| d.hash == v.hash) {
            continue;
        }
        let label = format!("seed-{}", stem(&s.name));
        out.push(SetDesign {
            seed: label.clone(),
            label,
            xml: v.xml,
            hash: v.hash,
            edits: Vec::new(),
        });
    }
    let bases: Vec<SetDesign> = out.clone();
    let mut attempts = 0;
    let mut k = 0usize;
    while out.len() < bases.len() + variants {
        if attempts >= variants * ATTEMPTS_PER_VARIANT {
            return Err(VariantError::TooFew {
                made: out.len() - bases.len(),
                wanted: variants,
                attempts,
            });
        }
        let base = &bases[k % bases.len()];
        let depth = 1 + (k / bases.len()) % MAX_DEPTH;
        if let Some(d) = chain(base, depth, mutate, validator, ctx, seed, k, attempts)
            && !out.iter().any(|o| o.hash == d.hash)
        {
            let n = out.len() - bases.len();
            out.push(SetDesign {
                label: format!("var{n:02}-{}", base.seed.trim_start_matches("seed-")),
                ..d
            });
            k += 1;
        }
        attempts += 1;
    }
    Ok(out)
}

/// `depth` validated mutations of `base`, or `None` when a step fails.
#[allow(clippy::too_many_arguments)]
fn chain(
    base: &SetDesign,
    depth: usize,
    mutate: &dyn Mutate,
    validator: &dyn Validator,
    ctx: &OperatorContext<'_>,
    seed: u64,
    k: usize,
    attempt: usize,
) -> Option<SetDesign> {
    let mut xml = base.xml.clone();
    let mut hash = base.hash.clone();
    let mut edits = Vec::new();
    for step in 0..depth {
        let mut rng = stream(
            seed,
            Purpose::Operator,
            &[k as u64, attempt as u64, step as u64],
        );
        let parent = Individual {
            xml: xml.clone(),
            xml_hash: hash.clone(),
            ..Individual::new(0, 0, 0, vec![], crate::individual::Origin::Seed)
        };
        let off = mutate.mutate(&parent, None, ctx, &mut rng).ok()?;
        let v = validator.validate(&off.xml).ok()?;
        edits.push(format!("{}:{}", mutate.name(), off.edit));
        xml = v.xml;
        hash = v.hash;
    }
    Some(SetDesign {
        label: String::new(),
        xml,
        hash,
        seed: base.seed.clone(),
        edits,
    })
}
