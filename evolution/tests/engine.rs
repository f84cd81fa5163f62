//! Engine invariants on a real (if small) optimisation problem: island placement, per-island
//! generation counters, migration, seeding, determinism, resume, and survival of bad
//! evaluations.

mod common;

use std::collections::HashMap;
use std::sync::Arc;

use common::*;
use evolution::progress::NoProgress;
use evolution::{Engine, Individual};

fn run(
    seed: u64,
    generations: u32,
    dir: &std::path::Path,
    workers: usize,
) -> (Engine, Vec<Individual>) {
    let mut cfg = config(seed, generations);
    cfg.evaluation.workers = workers;
    let mut e = Engine::create(
        cfg,
        dir,
        components(Arc::new(VecEvaluator { panic_on: None })),
    )
    .unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    (e, all)
}

#[test]
fn children_land_on_their_parents_island_and_counters_advance() {
    let dir = temp_dir("islands");
    let (e, all) = run(11, 5, &dir, 2);
    let by_id: HashMap<u64, &Individual> = all.iter().map(|i| (i.id, i)).collect();
    assert_eq!(by_id.len(), all.len(), "ids are unique");
    let mut children = 0;
    for ind in all.iter().filter(|i| i.generation > 0 && !i.migrant) {
        for p in &ind.parents {
            let parent = by_id[p];
            assert_eq!(
                parent.island, ind.island,
                "child {} on island {} has parent {} from island {}",
                ind.id, ind.island, p, parent.island
            );
            assert!(parent.generation < ind.generation);
        }
        children += 1;
    }
    assert_eq!(
        children,
        5 * 3 * 3,
        "every island makes its offspring every generation"
    );
    let state = e.state().unwrap();
    for island in &state.population.islands {
        assert_eq!(island.generation, 5, "island {} counter", island.index);
        assert!(!island.members.is_empty());
        assert!(island.members.iter().all(|m| m.island == island.index));
        assert!(island.members.len() <= 4);
    }
    // every island's children exist in every generation
    for g in 1..=5 {
        for i in 0..3 {
            assert!(
                all.iter()
                    .any(|x| x.generation == g && x.island == i && !x.migrant),
                "no child on island {i} in generation {g}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn migrants_go_round_the_ring_and_never_migrate_again() {
    let dir = temp_dir("migration");
    let (_e, all) = run(5, 6, &dir, 2);
    let by_id: HashMap<u64, &Individual> = all.iter().map(|i| (i.id, i)).collect();
    let migrants: Vec<&Individual> = all
        .iter()
        .filter(|i| i.origin == evolution::Origin::Migrant)
        .collect();
    assert!(
        !migrants.is_empty(),
        "migration every 2 generations must move someone"
    );
    for m in &migrants {
        assert!(m.migrant);
        assert_eq!(
            m.generation % 2,
            0,
            "migration only on interval generations"
        );
        let src = by_id[&m.parents[0]];
        assert!(
            !src.migrant,
            "migrant {} is a copy of migrant {}",
            m.id, src.id
        );
        assert_eq!(
            m.island,
            (src.island + 1) % 3,
            "ring: {} -> {}",
            src.island,
            m.island
        );
        assert_eq!(m.xml_hash, src.xml_hash);
        assert_eq!(m.fitness, src.fitness);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn seeds_are_spread_invalid_ones_rejected_and_never_re_added() {
    let dir = temp_dir("seeds");
    let (e, _) = run(3, 2, &dir, 2);
    drop(e);
    let mut e = Engine::resume(
        &dir,
        Some(4),
        components(Arc::new(VecEvaluator { panic_on: None })),
    )
    .unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    let gen0: Vec<&Individual> = all.iter().filter(|i| i.generation == 0).collect();
    // two valid seeds over three islands → three slots: a, b, a
    assert_eq!(gen0.len(), 3, "resume re-added seeds: {gen0:?}");
    let islands: Vec<usize> = gen0.iter().map(|i| i.island).collect();
    assert_eq!(islands, vec![0, 1, 2]);
    assert_eq!(gen0[0].xml, "0.000 0.000 0.000");
    assert_eq!(gen0[1].xml, "1.000 1.000 1.000");
    assert_eq!(gen0[2].xml, gen0[0].xml);
    assert!(
        gen0[2].cached,
        "the same seed on a second island is evaluated once"
    );
    assert_eq!(e.state().unwrap().generation, 4);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn same_seed_same_run_whatever_the_thread_count() {
    let (d1, d2, d3) = (temp_dir("det1"), temp_dir("det2"), temp_dir("det3"));
    let (_, a) = run(21, 4, &d1, 1);
    let (_, b) = run(21, 4, &d2, 3);
    let (_, c) = run(22, 4, &d3, 2);
    let fa: Vec<String> = a.iter().map(fingerprint).collect();
    let fb: Vec<String> = b.iter().map(fingerprint).collect();
    let fc: Vec<String> = c.iter().map(fingerprint).collect();
    assert_eq!(fa, fb);
    assert_ne!(fa, fc, "another seed gives another run");
    for d in [d1, d2, d3] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn interrupted_run_resumes_exactly() {
    let (full, part) = (temp_dir("full"), temp_dir("part"));
    let (ef, af) = run(9, 6, &full, 2);
    // a run stopped after generation 3, whose generation-4 writes were cut off half way
    let (ep, _) = run(9, 3, &part, 2);
    drop(ep);
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(part.join("individuals.jsonl"))
        .unwrap();
    f.write_all(b"{\"id\": 99, \"generation\": 4, \"isl")
        .unwrap();
    let mut g = std::fs::OpenOptions::new()
        .append(true)
        .open(part.join("generations.csv"))
        .unwrap();
    g.write_all(b"4,0,12.5").unwrap();
    let mut er = Engine::resume(
        &part,
        Some(6),
        components(Arc::new(VecEvaluator { panic_on: None })),
    )
    .unwrap();
    er.run(&seeds(), &NoProgress).unwrap();
    let ar = er.dir().read_individuals().unwrap();
    assert_eq!(
        af.iter().map(fingerprint).collect::<Vec<_>>(),
        ar.iter().map(fingerprint).collect::<Vec<_>>()
    );
    let pf: Vec<String> = ef
        .state()
        .unwrap()
        .population
        .members()
        .map(fingerprint)
        .collect();
    let pr: Vec<String> = er
        .state()
        .unwrap()
        .population
        .members()
        .map(fingerprint)
        .collect();
    assert_eq!(pf, pr, "final populations differ");
    assert_eq!(
        std::fs::read_to_string(full.join("generations.csv")).unwrap(),
        std::fs::read_to_string(part.join("generations.csv")).unwrap()
    );
    for d in [full, part] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn panicking_evaluations_are_rejections_not_crashes() {
    let dir = temp_dir("panic");
    let mut e = Engine::create(
        config(4, 4),
        &dir,
        components(Arc::new(VecEvaluator {
            panic_on: Some(1.5),
        })),
    )
    .unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    let panicked: Vec<&Individual> = all
        .iter()
        .filter(|i| {
            i.rejection_reason
                .as_deref()
                .is_some_and(|r| r.contains("evaluation panicked"))
        })
        .collect();
    assert!(
        !panicked.is_empty(),
        "some child should have crossed 1.5 and panicked"
    );
    for p in &panicked {
        assert_eq!(p.fitness, None);
        assert!(
            p.rejection_reason
                .as_deref()
                .unwrap()
                .contains("broke the evaluator")
        );
    }
    assert!(
        e.state()
            .unwrap()
            .population
            .members()
            .all(|m| m.accepted())
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn evolution_improves_on_the_seeds_and_logs_everything() {
    let dir = temp_dir("improve");
    let (e, all) = run(2, 8, &dir, 2);
    let seed_best = all
        .iter()
        .filter(|i| i.generation == 0)
        .filter_map(|i| i.fitness)
        .fold(f64::MIN, f64::max);
    let best = e.state().unwrap().best.clone().unwrap();
    assert!(
        best.fitness.unwrap() > seed_best + 5.0,
        "best {:?} vs seeds {seed_best}",
        best.fitness
    );
    // every line has the documented fields; rejected ⇔ fitness null
    let text = std::fs::read_to_string(dir.join("individuals.jsonl")).unwrap();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        for key in [
            "id",
            "generation",
            "island",
            "parents",
            "operator",
            "xml_hash",
            "stage1",
            "stage2",
            "fitness",
            "rejection_reason",
            "critique",
            "seconds",
        ] {
            assert!(v.get(key).is_some(), "missing {key} in {line}");
        }
        assert_eq!(
            v["fitness"].is_null(),
            !v["rejection_reason"].is_null(),
            "{line}"
        );
    }
    // duplicates are rejected with the id of the original
    assert!(all.iter().any(|i| {
        i.rejection_reason
            .as_deref()
            .is_some_and(|r| r.starts_with("duplicate of individual"))
    }));
    // screened children stop after stage 1 and inherit their parent's policy
    for i in all
        .iter()
        .filter(|i| i.accepted() && i.stage2.is_none() && i.generation > 0)
    {
        assert_eq!(i.fitness, i.stage1);
    }
    // best.xml and per-generation bests exist; policies of members are on disk
    assert_eq!(
        std::fs::read_to_string(dir.join("best.xml")).unwrap(),
        best.xml
    );
    assert!(dir.join("best/gen_0008.xml").exists());
    for m in e.state().unwrap().population.members() {
        let p = dir.join(m.policy.as_ref().unwrap());
        assert!(
            p.exists(),
            "policy of member {} missing: {}",
            m.id,
            p.display()
        );
    }
    let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 9 * 3, "{csv}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_checkpointed_run_is_not_overwritten() {
    let dir = temp_dir("exists");
    let _ = run(1, 1, &dir, 1);
    let err = Engine::create(
        config(1, 1),
        &dir,
        components(Arc::new(VecEvaluator { panic_on: None })),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("--resume"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn crossover_takes_crossover_parents_distinct_pool_members() {
    let dir = temp_dir("k-parents");
    let mut cfg = config(3, 4);
    cfg.crossover_rate = 1.0;
    cfg.crossover_parents = 3;
    let mut e = Engine::create(
        cfg,
        &dir,
        components(Arc::new(VecEvaluator { panic_on: None })),
    )
    .unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    let children: Vec<&Individual> = all
        .iter()
        .filter(|i| i.generation > 0 && !i.migrant)
        .collect();
    let mut by_count: HashMap<usize, usize> = HashMap::new();
    for c in &children {
        *by_count.entry(c.parents.len()).or_default() += 1;
        let distinct: std::collections::BTreeSet<u64> = c.parents.iter().copied().collect();
        assert_eq!(distinct.len(), c.parents.len(), "{c:?}");
        assert!(c.parents.len() <= 3, "{c:?}");
    }
    assert!(by_count.get(&3).copied().unwrap_or(0) > 0, "{by_count:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Critiques of the designs evaluated so far, shared by [`GatedEvaluator`] and [`NotingCritic`].
#[derive(Default)]
struct Critiqued {
    ids: std::sync::Mutex<std::collections::HashSet<u64>>,
    changed: std::sync::Condvar,
}

struct NotingCritic(Arc<Critiqued>);
impl evolution::critic::Critic for NotingCritic {
    fn name(&self) -> &str {
        "noting"
    }
    fn critique(
        &self,
        input: &evolution::critic::CritiqueInput<'_>,
    ) -> Option<evolution::critic::Critique> {
        let k = VecCritic.critique(input);
        self.0.ids.lock().unwrap().insert(input.individual.id);
        self.0.changed.notify_all();
        k
    }
}

/// Evaluates one design at a time; before finishing one it waits (up to 20 s) for the
/// critique of the design evaluated before it, and counts the waits that ran out.
struct GatedEvaluator {
    inner: VecEvaluator,
    critiqued: Arc<Critiqued>,
    previous: std::sync::Mutex<Option<u64>>,
    ran_out: std::sync::atomic::AtomicUsize,
}
impl evolution::evaluate::Evaluator for GatedEvaluator {
    fn pretrain(
        &self,
        req: &evolution::evaluate::PretrainRequest,
    ) -> Result<std::path::PathBuf, evolution::evaluate::PretrainError> {
        self.inner.pretrain(req)
    }
    fn evaluate(&self, req: &evolution::evaluate::EvalRequest) -> evolution::evaluate::EvalResult {
        let r = self.inner.evaluate(req);
        let mut previous = self.previous.lock().unwrap();
        if let Some(p) = *previous {
            let ids = self.critiqued.ids.lock().unwrap();
            let (ids, wait) = self
                .critiqued
                .changed
                .wait_timeout_while(ids, std::time::Duration::from_secs(20), |ids| {
                    !ids.contains(&p)
                })
                .unwrap();
            drop(ids);
            if wait.timed_out() {
                self.ran_out
                    .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            }
        }
        *previous = Some(req.id);
        r
    }
}

#[test]
fn each_design_is_critiqued_while_the_next_ones_are_evaluated() {
    let dir = temp_dir("overlap");
    let critiqued = Arc::new(Critiqued::default());
    let evaluator = Arc::new(GatedEvaluator {
        inner: VecEvaluator { panic_on: None },
        critiqued: Arc::clone(&critiqued),
        previous: std::sync::Mutex::new(None),
        ran_out: Default::default(),
    });
    let mut parts = components(evaluator.clone());
    parts.critic = Some(Arc::new(NotingCritic(Arc::clone(&critiqued))));
    let mut cfg = config(4, 2);
    cfg.evaluation.workers = 1;
    let mut e = Engine::create(cfg, &dir, parts).unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    // every evaluation after the first of a batch found its predecessor critiqued already
    assert_eq!(
        evaluator.ran_out.load(std::sync::atomic::Ordering::SeqCst),
        0
    );
    let ids = critiqued.ids.lock().unwrap();
    for ind in &all {
        assert_eq!(ind.accepted(), ind.critique.is_some(), "{ind:?}");
        if ind.accepted() && !ind.migrant {
            assert!(ids.contains(&ind.id), "{ind:?}");
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}
