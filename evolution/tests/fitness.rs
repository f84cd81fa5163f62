//! The proxy fitness compares candidates fairly (issue 14): one test per cause found in the
//! old behaviour — lineage bias, a tiny stage 2, π0 trained seed after seed, design features
//! normalised by one robot's pooled spread, a score that rewards falling and going backwards,
//! a cache keyed by design only, and sampling shares that did not decide who is varied. Each
//! fails on the old behaviour.

mod common;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use common::*;
use evolution::config::{FitnessConfig, ProxyKind, StartPolicy};
use evolution::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest};
use evolution::operators::{Mutate, Offspring, OperatorContext, OperatorError};
use evolution::progress::NoProgress;
use evolution::rl_evaluator::{PRETRAIN_LOG, PretrainChunk, RlEvaluator};
use evolution::sampling::Role;
use evolution::{Engine, EvolutionConfig, Individual};
use rand_chacha::ChaCha8Rng;

/// The hopper on the articulated backend, 1000-step episodes.
fn hopper_factory() -> Arc<dyn tasks::TaskFactory> {
    Arc::new(tasks::BuiltinTask::new(
        tasks::TaskKind::Hopper,
        physics::Backend::Articulated,
    ))
}

/// The PPO evaluator on [`hopper_factory`] with [`tiny_ppo`].
fn hopper_evaluator() -> RlEvaluator {
    RlEvaluator::new(tiny_ppo(), hopper_factory())
}

/// The vector problem's evaluator, recording every request it serves.
struct Recording {
    inner: VecEvaluator,
    seen: Mutex<Vec<EvalRequest>>,
}

impl Recording {
    fn new() -> Arc<Recording> {
        Arc::new(Recording {
            inner: VecEvaluator { panic_on: None },
            seen: Mutex::new(Vec::new()),
        })
    }
    fn requests(&self) -> Vec<EvalRequest> {
        self.seen.lock().unwrap().clone()
    }
}

impl Evaluator for Recording {
    fn pretrain(
        &self,
        req: &PretrainRequest,
    ) -> Result<PathBuf, evolution::evaluate::PretrainError> {
        self.inner.pretrain(req)
    }
    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        self.seen.lock().unwrap().push(req.clone());
        self.inner.evaluate(req)
    }
}

fn run_vector(cfg: EvolutionConfig, eval: Arc<Recording>, name: &str) -> (Engine, Vec<Individual>) {
    let dir = temp_dir(name);
    let mut e = Engine::create(cfg, &dir, components(eval)).unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    (e, all)
}

/// Cause 1 (lineage bias): the old engine fine-tuned the parent's already fine-tuned policy,
/// so a child of generation g carried about g × finetune_steps more training than a seed.
/// Now every candidate starts from the same π0.
#[test]
fn every_candidate_starts_from_pi0_at_equal_cost() {
    let eval = Recording::new();
    let (e, all) = run_vector(config(3, 4), eval.clone(), "equal-cost");
    let pi0 = e.dir().abs(e.state().unwrap().pi0.as_ref().unwrap());
    let reqs = eval.requests();
    assert!(reqs.len() > 20, "{} evaluations", reqs.len());
    for r in &reqs {
        assert_eq!(
            r.parent_policy.as_ref(),
            Some(&pi0),
            "individual {} starts from {:?}, not π0",
            r.id,
            r.parent_policy
        );
    }
    assert!(all.iter().any(|i| i.generation >= 3 && i.accepted()));

    // the paper's literal reading is still available, and it does start from the parents
    let mut cfg = config(3, 4);
    cfg.fitness.start = StartPolicy::Parent;
    let eval = Recording::new();
    let (e, _) = run_vector(cfg, eval.clone(), "lineage");
    let pi0 = e.dir().abs(e.state().unwrap().pi0.as_ref().unwrap());
    assert!(
        eval.requests()
            .iter()
            .any(|r| r.parent_policy.as_ref() != Some(&pi0)),
        "with start = parent some child starts from its parent's policy"
    );
}

/// Cause 2: stage 2 was 4 096 steps (two PPO updates) scored on 2 episodes.
#[test]
fn stage2_trains_for_many_updates_and_scores_over_several_episodes() {
    let f = FitnessConfig::default();
    let batch = f.ppo.batch_size() as u64;
    assert!(
        f.finetune_steps >= 10 * batch,
        "stage 2 is {} steps = {} PPO updates",
        f.finetune_steps,
        f.finetune_steps / batch
    );
    assert!(
        f.episodes >= 5,
        "stage 2 is scored over {} episodes",
        f.episodes
    );
}

fn tiny_ppo() -> rl::PpoConfig {
    rl::PpoConfig {
        num_envs: 2,
        num_steps: 32,
        num_minibatches: 2,
        update_epochs: 1,
        hidden_size: 8,
        ..Default::default()
    }
}

fn seed_xml(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/seeds/hopper")
        .join(name);
    std::fs::read_to_string(&path).unwrap()
}

/// Cause 3: π0 was trained on one seed design after another, each with its own learning-rate
/// schedule (and fresh Adam moments), so it leaned to the last file in name order. Now the
/// seed designs take turns in short chunks under one schedule.
#[test]
fn pi0_is_trained_on_all_seed_designs_interleaved() {
    let dir = temp_dir("pi0-interleaved");
    std::fs::create_dir_all(&dir).unwrap();
    let ev = hopper_evaluator();
    let req = PretrainRequest {
        task: tasks::TaskKind::Hopper.into(),
        seeds: ["gym_hopper.xml", "walker2d.xml", "stick_foot.xml"]
            .map(seed_xml)
            .to_vec(),
        steps: 64 * 12,
        seed: 7,
        out: dir.join("pi0"),
    };
    let out = ev.pretrain(&req).unwrap();
    let log: Vec<PretrainChunk> =
        serde_json::from_str(&std::fs::read_to_string(out.join(PRETRAIN_LOG)).unwrap()).unwrap();
    let order: Vec<usize> = log.iter().map(|c| c.seed_design).collect();
    assert_eq!(order, vec![0, 1, 2, 0, 1, 2], "chunks take turns");
    for w in log.windows(2) {
        assert!(
            w[1].learning_rate < w[0].learning_rate,
            "one schedule over the whole run: {:?}",
            log.iter().map(|c| c.learning_rate).collect::<Vec<_>>()
        );
        assert!(w[1].policy_steps > w[0].policy_steps);
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Cause 4: the graph policy normalised design features (radius, limb vector, gear) by a
/// standard deviation pooled over one robot's nodes; the gym hopper's radii 0.05, 0.05, 0.04,
/// 0.06 m have a spread of 0.007 m, so a child whose leg is 0.02 m thicker saw that feature
/// move by ~3 standard deviations. Design features now have physical scales.
#[test]
fn a_small_design_change_is_a_small_change_of_the_normalised_features() {
    let parent_xml = seed_xml("gym_hopper.xml");
    let child_xml = parent_xml.replace(
        r#"<geom name="leg_geom" type="capsule" size="0.04 0.25""#,
        r#"<geom name="leg_geom" type="capsule" size="0.06 0.25""#,
    );
    assert_ne!(parent_xml, child_xml);
    let robot = |xml: &str| {
        let model = evolution::codec::parse(xml).unwrap();
        rl::RobotSetup::new(hopper_factory(), Arc::new(model))
    };
    let (parent, child) = (robot(&parent_xml), robot(&child_xml));
    let (policy, _) = rl::train_new(
        &parent,
        rl::PolicyKind::Graph,
        &tiny_ppo(),
        128,
        3,
        &mut |_, _| Ok(rl::Flow::Continue),
    )
    .unwrap();
    let features = |r: &rl::RobotSetup| {
        let mut tasks = r.tasks(1).unwrap();
        tasks[0].reset(1).unwrap();
        let bound = policy.rebind(tasks[0].spec()).unwrap();
        let mut out = Vec::new();
        bound
            .inference()
            .push_features(tasks[0].observation(), &mut out)
            .unwrap();
        (out, tasks[0].spec().graph.node_dim)
    };
    let ((a, nd), (b, _)) = (features(&parent), features(&child));
    // node row offset 12 + R is the limb radius (R = 5, the planar root block); node 2 is the leg
    let radius = 12 + 5;
    let shift = (b[2 * nd + radius] - a[2 * nd + radius]).abs();
    assert!(
        shift < 1.0,
        "a 0.02 m thicker leg moves its normalised radius by {shift:.2}"
    );
    assert!(shift > 0.1, "the change is still visible ({shift:.3})");
}

/// Cause 5: the score was the Euclidean ground distance at the episode's end, which rewards
/// falling, diving and going backwards. It is now the signed forward displacement. The test
/// robot is the gym hopper with its leg swung 20° backwards and motors too weak to matter
/// (gear 1): it falls backwards (≈ 0.3 m) whatever the policy does, which now scores below zero.
#[test]
fn a_robot_that_falls_backwards_scores_below_zero() {
    let dir = temp_dir("signed-score");
    std::fs::create_dir_all(&dir).unwrap();
    let ev = hopper_evaluator();
    let xml = seed_xml("gym_hopper.xml")
        .replace(
            r#"<body name="thigh" pos="0 0 -0.2">"#,
            r#"<body name="thigh" pos="0 0 -0.2" euler="0 -20 0">"#,
        )
        .replace(r#"gear="200""#, r#"gear="1""#);
    let pi0 = ev
        .pretrain(&PretrainRequest {
            task: tasks::TaskKind::Hopper.into(),
            seeds: vec![xml.clone()],
            steps: 64,
            seed: 1,
            out: dir.join("pi0"),
        })
        .unwrap();
    let req = EvalRequest {
        id: 1,
        task: tasks::TaskKind::Hopper.into(),
        xml,
        proxy: ProxyKind::Reuse,
        parent_policy: Some(pi0),
        parent_fitness: None,
        stage1_threshold: 0.3,
        finetune_steps: 64,
        episodes: 2,
        stage1_episodes: 2,
        policy_out: dir.join("child"),
        seed: 5,
    };
    let r = ev.evaluate(&req);
    assert!(r.error.is_none(), "{:?}", r.error);
    let stats = r.stats.unwrap();
    assert!(stats.distance > 0.2, "it moved {:.3} m", stats.distance);
    assert!(
        r.stage1.unwrap() < -0.2 && r.fitness.unwrap() < -0.2,
        "falling backwards scores {:?} / {:?}",
        r.stage1,
        r.fitness
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Always proposes the same design, whoever the parent is.
struct Constant;
impl Mutate for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn mutate(
        &self,
        _parent: &Individual,
        _critique: Option<&evolution::critic::Critique>,
        _ctx: &OperatorContext<'_>,
        _rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        Ok(Offspring {
            xml: "2 2 2".into(),
            edit: "constant".into(),
            description: "always 2 2 2".into(),
        })
    }
}

fn constant_run(start: StartPolicy, name: &str) -> (Vec<EvalRequest>, Vec<Individual>) {
    let mut cfg = config(9, 1);
    cfg.fitness.start = start;
    cfg.crossover_rate = 0.0;
    let eval = Recording::new();
    let mut parts = components(eval.clone());
    parts.mutate = Arc::new(Constant);
    let dir = temp_dir(name);
    let mut e = Engine::create(cfg, &dir, parts).unwrap();
    e.run(&seeds(), &NoProgress).unwrap();
    let all = e.dir().read_individuals().unwrap();
    let _ = std::fs::remove_dir_all(dir);
    let same: Vec<EvalRequest> = eval
        .requests()
        .into_iter()
        .filter(|r| r.xml == "2.000 2.000 2.000")
        .collect();
    (same, all)
}

/// Cause 6: the fitness cache was keyed by the design only, so a design reached from another
/// parent reused the score another lineage's policy had earned. The key is now the design and
/// the policy its evaluation starts from.
#[test]
fn the_cache_is_keyed_by_design_and_start_policy() {
    // one child "2 2 2" per island (dedupe is per island), each from a different parent
    let (reqs, all) = constant_run(StartPolicy::Parent, "cache-parent");
    let starts: std::collections::BTreeSet<_> =
        reqs.iter().map(|r| r.parent_policy.clone()).collect();
    assert_eq!(
        reqs.len(),
        starts.len(),
        "each (design, start) is evaluated once"
    );
    assert!(
        reqs.len() >= 2,
        "the design was evaluated from {} starts",
        reqs.len()
    );
    let accepted: Vec<&Individual> = all
        .iter()
        .filter(|i| i.xml == "2.000 2.000 2.000" && i.accepted())
        .collect();
    assert_eq!(accepted.len(), 3, "one per island");
    let cached = accepted.iter().filter(|i| i.cached).count();
    assert_eq!(cached, accepted.len() - reqs.len());

    // from the shared π0 the start is the same for every lineage: evaluated once, then cached
    let (reqs, all) = constant_run(StartPolicy::Pi0, "cache-pi0");
    assert_eq!(reqs.len(), 1);
    let cached = all
        .iter()
        .filter(|i| i.xml == "2.000 2.000 2.000" && i.accepted() && i.cached)
        .count();
    assert_eq!(cached, 2);
}

/// Cause 7: child k took pool member `k mod |pool|` as its parent, so with 3 offspring and a
/// pool of 4 (elite, elite, diverse, random) the random pick was never varied. Every child now
/// records its parents' roles, and every role is varied about as often as its share.
#[test]
fn sampling_shares_decide_who_is_varied() {
    let mut cfg = config(21, 8);
    cfg.crossover_rate = 0.0;
    let (_, all) = run_vector(cfg, Recording::new(), "shares");
    let children: Vec<&Individual> = all
        .iter()
        .filter(|i| i.generation > 0 && !i.migrant)
        .collect();
    assert_eq!(children.len(), 8 * 3 * 3);
    let mut counts = [0usize; 3];
    for c in &children {
        assert_eq!(c.parent_roles.len(), c.parents.len(), "child {}", c.id);
        counts[c.parent_roles[0] as usize] += 1;
    }
    // shares 0.5 : 0.25 : 0.25 of 72 children: 36 : 18 : 18 expected
    assert!(counts[Role::Random as usize] >= 8, "{counts:?}");
    assert!(counts[Role::Diverse as usize] >= 8, "{counts:?}");
    assert!(counts[Role::Elite as usize] >= 24, "{counts:?}");
}
