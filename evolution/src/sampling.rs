//! Comprehensive sampling (§4.1): the parent pool of an island is formed by elitism (the top
//! individuals by fitness), diversity (individuals that maximise tree edit distance to those
//! already chosen) and randomness (uniform over the rest), in configurable shares.

use rand::RngExt;

use crate::config::SamplingConfig;
use crate::individual::Individual;

/// Why an individual entered the parent pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Among the fittest.
    Elite,
    /// Structurally far from the others.
    Diverse,
    /// Drawn uniformly.
    Random,
}

/// How many of a pool of `k` go to each role: shares are normalised and rounded so the three
/// counts add up to `k`; elitism gets at least one whenever its share is positive.
pub fn role_counts(cfg: &SamplingConfig, k: usize) -> (usize, usize, usize) {
    let total = cfg.elite + cfg.diverse + cfg.random;
    if k == 0 || total <= 0.0 {
        return (0, 0, 0);
    }
    let mut e = (k as f64 * cfg.elite / total).round() as usize;
    if cfg.elite > 0.0 {
        e = e.max(1);
    }
    let e = e.min(k);
    let d = ((k as f64 * cfg.diverse / total).round() as usize).min(k - e);
    let r = k - e - d;
    if cfg.random <= 0.0 && r > 0 {
        // no random share: give the remainder to diversity, or to elitism
        if cfg.diverse > 0.0 {
            return (e, d + r, 0);
        }
        return (e + r, d, 0);
    }
    (e, d, r)
}

/// Picks the parent pool from `members` (sorted best first). `distance(i, j)` is the
/// structural distance between members `i` and `j`. Returns (member index, role) pairs in
/// the order chosen: elites first, then diverse picks, then random ones.
pub fn sample_pool(
    members: &[Individual],
    cfg: &SamplingConfig,
    distance: &dyn Fn(usize, usize) -> f64,
    rng: &mut impl rand::Rng,
) -> Vec<(usize, Role)> {
    let k = cfg.pool_size.min(members.len());
    let (n_elite, n_div, n_rand) = role_counts(cfg, k);
    let mut order: Vec<usize> = (0..members.len()).collect();
    order.sort_by(|&a, &b| crate::individual::best_first(&members[a], &members[b]));
    let mut pool: Vec<(usize, Role)> = order
        .iter()
        .take(n_elite)
        .map(|&i| (i, Role::Elite))
        .collect();
    let mut rest: Vec<usize> = order.iter().skip(n_elite).copied().collect();
    for _ in 0..n_div {
        if rest.is_empty() {
            break;
        }
        // farthest point: maximise the distance to the nearest already chosen individual
        // (or the mean distance to all members when nothing is chosen yet); ties keep the
        // fitter one (earlier in `rest`)
        let score = |c: usize| -> f64 {
            if pool.is_empty() {
                (0..members.len())
                    .filter(|&j| j != c)
                    .map(|j| distance(c, j))
                    .sum::<f64>()
            } else {
                pool.iter()
                    .map(|&(p, _)| distance(c, p))
                    .fold(f64::INFINITY, f64::min)
            }
        };
        let mut best = 0;
        let mut best_score = f64::NEG_INFINITY;
        for (pos, &c) in rest.iter().enumerate() {
            let s = score(c);
            if s > best_score {
                best = pos;
                best_score = s;
            }
        }
        pool.push((rest.remove(best), Role::Diverse));
    }
    for _ in 0..n_rand {
        if rest.is_empty() {
            break;
        }
        let pos = rng.random_range(0..rest.len());
        pool.push((rest.remove(pos), Role::Random));
    }
    pool
}

/// The parent of one child, drawn from `pool` so that the sampling shares decide who is
/// varied: a role is drawn with probability proportional to its share (among the roles present
/// in the pool), then a member of that role uniformly. Returns the pool entry.
pub fn pick_parent(
    pool: &[(usize, Role)],
    cfg: &SamplingConfig,
    rng: &mut impl rand::Rng,
) -> Option<(usize, Role)> {
    let share = |role: Role| match role {
        Role::Elite => cfg.elite,
        Role::Diverse => cfg.diverse,
        Role::Random => cfg.random,
    };
    let roles: Vec<(Role, f64)> = [Role::Elite, Role::Diverse, Role::Random]
        .into_iter()
        .filter(|&r| pool.iter().any(|p| p.1 == r))
        .map(|r| (r, share(r).max(0.0)))
        .collect();
    let total: f64 = roles.iter().map(|r| r.1).sum();
    let role = if total > 0.0 {
        let mut x = rng.random_range(0.0..total);
        let mut chosen = roles.last()?.0;
        for &(r, w) in &roles {
            if x < w {
                chosen = r;
                break;
            }
            x -= w;
        }
        chosen
    } else {
        pool.first()?.1
    };
    let members: Vec<&(usize, Role)> = pool.iter().filter(|p| p.1 == role).collect();
    members.get(rng.random_range(0..members.len())).map(|p| **p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, stream};

    fn ind(id: u64, fitness: f64) -> Individual {
        Individual {
            xml_hash: format!("h{id}"),
            fitness: Some(fitness),
            ..Individual::new(id, 0, 0, vec![], crate::individual::Origin::Seed)
        }
    }

    #[test]
    fn counts_add_up_and_respect_shares() {
        let cfg = SamplingConfig::default();
        for k in 0..10 {
            let (e, d, r) = role_counts(&cfg, k);
            assert_eq!(e + d + r, k);
            if k > 0 {
                assert!(e >= 1);
            }
        }
        let only_elite = SamplingConfig {
            elite: 1.0,
            diverse: 0.0,
            random: 0.0,
            pool_size: 4,
        };
        assert_eq!(role_counts(&only_elite, 4), (4, 0, 0));
    }

    #[test]
    fn elite_diverse_random_are_chosen_as_defined() {
        // six members, fitness 6..1; member 5 (the worst) is structurally far from everyone
        let members: Vec<Individual> = (0..6).map(|i| ind(i, 6.0 - i as f64)).collect();
        let dist = |a: usize, b: usize| {
            if a == b {
                0.0
            } else if a == 5 || b == 5 {
                10.0
            } else {
                1.0
            }
        };
        let cfg = SamplingConfig {
            pool_size: 4,
            elite: 2.0,
            diverse: 1.0,
            random: 1.0,
        };
        let mut rng = stream(3, Purpose::Sampling, &[]);
        let pool = sample_pool(&members, &cfg, &dist, &mut rng);
        assert_eq!(pool.len(), 4);
        assert_eq!(pool[0], (0, Role::Elite));
        assert_eq!(pool[1], (1, Role::Elite));
        assert_eq!(pool[2], (5, Role::Diverse));
        assert_eq!(pool[3].1, Role::Random);
        assert!((2..5).contains(&pool[3].0));
        let mut seen: Vec<usize> = pool.iter().map(|p| p.0).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 4, "no member is picked twice");
    }

    #[test]
    fn every_role_is_varied_in_proportion_to_its_share() {
        // the old rule, pool[k mod |pool|] with 3 offspring and a pool of 4, never varied the
        // random pick (the pool's last member)
        let pool = vec![
            (0, Role::Elite),
            (1, Role::Elite),
            (2, Role::Diverse),
            (3, Role::Random),
        ];
        let cfg = SamplingConfig::default();
        let mut counts = [0usize; 3];
        let mut members = [0usize; 4];
        for k in 0..4000u64 {
            let mut rng = stream(5, Purpose::Operator, &[k]);
            let (m, role) = pick_parent(&pool, &cfg, &mut rng).unwrap();
            assert_eq!(pool[m].1, role);
            counts[role as usize] += 1;
            members[m] += 1;
        }
        // shares 0.5 : 0.25 : 0.25 over 4000 draws: ±4 standard deviations is ±110
        let want = [2000.0, 1000.0, 1000.0];
        for (c, w) in counts.iter().zip(want) {
            assert!((*c as f64 - w).abs() < 110.0, "{counts:?}");
        }
        assert!(members.iter().all(|&n| n > 800), "{members:?}");
        let only_elite = SamplingConfig {
            elite: 1.0,
            diverse: 0.0,
            random: 0.0,
            pool_size: 4,
        };
        let mut rng = stream(5, Purpose::Operator, &[0]);
        for _ in 0..50 {
            assert_eq!(
                pick_parent(&pool, &only_elite, &mut rng).unwrap().1,
                Role::Elite
            );
        }
    }

    #[test]
    fn small_island_gives_everyone() {
        let members: Vec<Individual> = (0..2).map(|i| ind(i, i as f64)).collect();
        let mut rng = stream(3, Purpose::Sampling, &[]);
        let pool = sample_pool(&members, &SamplingConfig::default(), &|_, _| 1.0, &mut rng);
        assert_eq!(pool.len(), 2);
        assert_eq!(pool[0], (1, Role::Elite), "the fitter one is the elite");
    }
}
