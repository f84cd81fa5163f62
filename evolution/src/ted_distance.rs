//! Structural distance between designs for diversity sampling and the `diversity` column of
//! `generations.csv`: the `ted` crate's normalised kinematic tree edit distance (structure and
//! limb geometry, joints and motors; sibling order ignored), in [0, 1]. Robot trees are cached
//! by design hash, so a generation's pairwise distances parse each design once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use mjcf::Model;

use crate::codec;
use crate::engine::Distance;
use crate::individual::Individual;

/// Normalised kinematic TED between designs.
#[derive(Default)]
pub struct TedDistance {
    cost: ted::KinematicCost,
    cache: Mutex<HashMap<String, Option<Arc<ted::RobotTree>>>>,
}

impl TedDistance {
    /// A distance with the default kinematic weights and an empty cache.
    pub fn new() -> Self {
        TedDistance::default()
    }

    fn tree(&self, ind: &Individual) -> Option<Arc<ted::RobotTree>> {
        if let Ok(cache) = self.cache.lock()
            && let Some(t) = cache.get(&ind.xml_hash)
        {
            return t.clone();
        }
        let t = codec::parse(&ind.xml)
            .ok()
            .and_then(|m| ted::RobotTree::from_model(&m).ok())
            .map(Arc::new);
        if let Ok(mut cache) = self.cache.lock() {
            if cache.len() > 10_000 {
                cache.clear();
            }
            cache.insert(ind.xml_hash.clone(), t.clone());
        }
        t
    }
}

impl Distance for TedDistance {
    fn distance(&self, a: &Individual, b: &Individual) -> f64 {
        if a.xml_hash == b.xml_hash {
            return 0.0;
        }
        match (self.tree(a), self.tree(b)) {
            (Some(x), Some(y)) => x.kinematic(&y, &self.cost).map_or(0.0, |n| n.normalized),
            _ => 0.0,
        }
    }
}

/// Gives the critic parsed models (cached by XML, bounded).
#[derive(Default)]
pub struct ParsedModels {
    cache: Mutex<HashMap<String, Arc<Model>>>,
}

impl crate::engine::ModelSource for ParsedModels {
    fn model(&self, xml: &str) -> Option<Arc<Model>> {
        let key = crate::validate::sha256_hex(xml);
        if let Ok(c) = self.cache.lock()
            && let Some(m) = c.get(&key)
        {
            return Some(m.clone());
        }
        let m = Arc::new(codec::parse(xml).ok()?);
        if let Ok(mut c) = self.cache.lock() {
            if c.len() > 1000 {
                c.clear();
            }
            c.insert(key, m.clone());
        }
        Some(m)
    }
}
