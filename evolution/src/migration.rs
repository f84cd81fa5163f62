//! Ring migration: island `i` sends copies of its best non-migrant members to island
//! `i + 1 (mod m)`. Copies are flagged as migrants and are never sent on again; a copy is not
//! sent when the target already holds the same design.

use crate::individual::{Individual, IndividualId, Origin};
use crate::population::Population;

/// Copies the migrants of one migration step into their target islands and returns the new
/// migrant individuals (already inserted). `next_id` hands out their ids in a deterministic
/// order (source island by source island, best first). `generation` is the generation the
/// migration happens in.
pub fn migrate_ring(
    pop: &mut Population,
    rate: f64,
    generation: u32,
    next_id: &mut IndividualId,
) -> Vec<Individual> {
    let m = pop.islands.len();
    if m < 2 || rate <= 0.0 {
        return Vec::new();
    }
    // choose every island's emigrants from the state before anything moves
    let mut moves: Vec<(usize, Individual)> = Vec::new();
    for (i, island) in pop.islands.iter().enumerate() {
        let eligible: Vec<&Individual> = island.members.iter().filter(|x| !x.migrant).collect();
        if eligible.is_empty() {
            continue;
        }
        let count = ((island.members.len() as f64 * rate).ceil() as usize).clamp(1, eligible.len());
        let target = (i + 1) % m;
        for src in eligible.into_iter().take(count) {
            if pop.islands[target].contains_hash(&src.xml_hash).is_some() {
                continue;
            }
            let mut copy = src.clone();
            copy.id = *next_id;
            *next_id += 1;
            copy.parents = vec![src.id];
            copy.island = target;
            copy.generation = generation;
            copy.origin = Origin::Migrant;
            copy.migrant = true;
            copy.cached = true;
            copy.timings = Default::default();
            copy.seconds = 0.0;
            moves.push((target, copy));
        }
    }
    let out: Vec<Individual> = moves.iter().map(|(_, c)| c.clone()).collect();
    for (target, copy) in moves {
        pop.islands[target].insert([copy]);
    }
    out
}
