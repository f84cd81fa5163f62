//! Islands and the population (§4.1): `m` islands of up to `n` individuals each, with a
//! per-island generation counter. Children are inserted into the island their parents were
//! sampled from; survivor selection keeps the best `n`.

use crate::individual::{Individual, IndividualId, best_first};

/// One island: a collection of up to `capacity` accepted individuals.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Island {
    /// Index in the population.
    pub index: usize,
    /// Generations this island has completed (advanced by [`Island::advance`]).
    pub generation: u32,
    /// Current members, best first.
    pub members: Vec<Individual>,
    /// Maximum members kept.
    pub capacity: usize,
}

impl Island {
    /// An empty island.
    pub fn new(index: usize, capacity: usize) -> Island {
        Island {
            index,
            generation: 0,
            members: Vec::new(),
            capacity,
        }
    }

    /// Adds accepted individuals, then keeps the best `capacity` (ties by id). Panics in
    /// debug builds if an individual belongs to another island: that is an engine bug.
    pub fn insert(&mut self, individuals: impl IntoIterator<Item = Individual>) {
        for ind in individuals {
            debug_assert_eq!(
                ind.island, self.index,
                "individual {} placed on the wrong island",
                ind.id
            );
            if ind.accepted() {
                self.members.push(ind);
            }
        }
        self.members.sort_by(best_first);
        self.members.truncate(self.capacity);
    }

    /// Marks one more generation done on this island.
    pub fn advance(&mut self) {
        self.generation += 1;
    }

    /// The best member.
    pub fn best(&self) -> Option<&Individual> {
        self.members.first()
    }

    /// Mean fitness of the members (`None` when empty).
    pub fn mean_fitness(&self) -> Option<f64> {
        let f: Vec<f64> = self.members.iter().filter_map(|m| m.fitness).collect();
        (!f.is_empty()).then(|| f.iter().sum::<f64>() / f.len() as f64)
    }

    /// Whether a design with this hash is already a member.
    pub fn contains_hash(&self, hash: &str) -> Option<IndividualId> {
        self.members
            .iter()
            .find(|m| m.xml_hash == hash)
            .map(|m| m.id)
    }
}

/// All islands.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Population {
    /// The islands, index = position.
    pub islands: Vec<Island>,
}

impl Population {
    /// `m` empty islands of capacity `n`.
    pub fn new(m: usize, n: usize) -> Population {
        Population {
            islands: (0..m).map(|i| Island::new(i, n)).collect(),
        }
    }

    /// The best individual of the whole population.
    pub fn best(&self) -> Option<&Individual> {
        self.islands
            .iter()
            .filter_map(Island::best)
            .min_by(|a, b| best_first(a, b))
    }

    /// Every member of every island.
    pub fn members(&self) -> impl Iterator<Item = &Individual> {
        self.islands.iter().flat_map(|i| i.members.iter())
    }

    /// Total number of members.
    pub fn len(&self) -> usize {
        self.islands.iter().map(|i| i.members.len()).sum()
    }

    /// Whether no island has a member.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
