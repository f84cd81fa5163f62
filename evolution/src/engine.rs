//! The evolution engine (§4): seeds the islands (structure pretraining), trains or loads π0,
//! then runs generations — comprehensive sampling per island, mutation and crossover,
//! validation and dedupe, two-stage proxy fitness in parallel, critique, survivor selection,
//! ring migration — and checkpoints the run directory after every generation.
//!
//! Every component is a trait object ([`Components`]), so a program embedding the engine can
//! bring its own operator, critic, evaluator, validator or distance.

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use rand::RngExt;
use rayon::prelude::*;

use crate::config::EvolutionConfig;
use crate::critic::{Critic, CritiqueInput};
use crate::error::{EvolutionError, Result};
use crate::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest};
use crate::individual::{Individual, IndividualId, Origin, Timings, best_first};
use crate::migration::migrate_ring;
use crate::operators::{Crossover, Mutate, OperatorContext};
use crate::population::Population;
use crate::progress::Progress;
use crate::rng::{Purpose, derive_seed, stream};
use crate::rundir::{GenerationRow, RunDir, RunState, STATE_VERSION};
use crate::sampling::sample_pool;
use crate::validate::{Validated, Validator};

/// Structural distance between two individuals (normalised tree edit distance for MJCF).
pub trait Distance: Send + Sync {
    /// Distance in [0, 1] (or any non-negative scale used consistently).
    fn distance(&self, a: &Individual, b: &Individual) -> f64;
}

/// Gives a critic the compiled model of an individual (the engine itself never parses).
pub trait ModelSource: Send + Sync {
    /// The model of a canonical XML, when it parses.
    fn model(&self, xml: &str) -> Option<Arc<mjcf::Model>>;
}

/// The pluggable parts of a run.
#[derive(Clone)]
pub struct Components {
    /// Checks candidates and canonicalises them.
    pub validator: Arc<dyn Validator>,
    /// Mutation operator.
    pub mutate: Arc<dyn Mutate>,
    /// Crossover operator (`None`: mutation only).
    pub crossover: Option<Arc<dyn Crossover>>,
    /// Critic (`None`: no guidance).
    pub critic: Option<Arc<dyn Critic>>,
    /// Scores candidates.
    pub evaluator: Arc<dyn Evaluator>,
    /// Structural distance for diversity sampling and statistics.
    pub distance: Arc<dyn Distance>,
    /// Models for the critic (`None`: the critic sees no model).
    pub models: Option<Arc<dyn ModelSource>>,
}

/// A seed design as loaded from disk.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedDesign {
    /// Where it came from (file name), for messages.
    pub name: String,
    /// Its XML.
    pub xml: String,
}

/// What one generation did.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationReport {
    /// The generation number.
    pub generation: u32,
    /// Every candidate of this generation (seeds for generation 0), migrants last.
    pub individuals: Vec<Individual>,
    /// Per-island rows (as written to `generations.csv`).
    pub rows: Vec<GenerationRow>,
    /// The best individual seen so far.
    pub best: Option<Individual>,
}

/// A run in progress.
pub struct Engine {
    config: EvolutionConfig,
    dir: RunDir,
    parts: Components,
    state: Option<RunState>,
}

/// One child to make: its island, its slot on the island and its parents (one for a
/// mutation, two for a crossover).
struct Plan {
    island: usize,
    slot: usize,
    parents: Vec<Individual>,
}

/// A candidate between creation and evaluation.
struct Candidate {
    ind: Individual,
    /// The policy and fitness stage 1 uses (the first parent's).
    parent_policy: Option<PathBuf>,
    parent_fitness: Option<f64>,
}

impl Engine {
    /// Starts a new run in `dir` (which must not hold a checkpointed run).
    pub fn create(
        config: EvolutionConfig,
        dir: &std::path::Path,
        parts: Components,
    ) -> Result<Engine> {
        config.validate()?;
        let dir = RunDir::create(dir, &config)?;
        Ok(Engine {
            config,
            dir,
            parts,
            state: None,
        })
    }

    /// Reopens a run for resuming. The stored configuration is used; `generations` may be
    /// raised to continue further.
    pub fn resume(
        dir: &std::path::Path,
        generations: Option<u32>,
        parts: Components,
    ) -> Result<Engine> {
        let (dir, mut config, state) = RunDir::open(dir)?;
        if let Some(g) = generations {
            config.generations = g;
        }
        config.validate()?;
        Ok(Engine {
            config,
            dir,
            parts,
            state,
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &EvolutionConfig {
        &self.config
    }

    /// The run directory.
    pub fn dir(&self) -> &RunDir {
        &self.dir
    }

    /// The last checkpoint (`None` before the seed generation is done).
    pub fn state(&self) -> Option<&RunState> {
        self.state.as_ref()
    }

    /// Whether the seed generation has been done (it is never redone on resume).
    pub fn initialized(&self) -> bool {
        self.state.is_some()
    }

    /// Runs until `config.generations` generations are complete (seeding first if needed),
    /// checkpointing after each. `seeds` are used only if the run has not been seeded yet.
    pub fn run(&mut self, seeds: &[SeedDesign], progress: &dyn Progress) -> Result<&RunState> {
        if self.state.is_none() {
            self.seed_generation(seeds, progress)?;
        }
        while self
            .state
            .as_ref()
            .is_some_and(|s| s.generation < self.config.generations)
        {
            self.step(progress)?;
        }
        self.state
            .as_ref()
            .ok_or_else(|| EvolutionError::Seeds("the run has no seed generation".into()))
    }

    fn eval_request(
        &self,
        ind: &Individual,
        parent_policy: Option<PathBuf>,
        parent_fitness: Option<f64>,
    ) -> EvalRequest {
        let f = &self.config.fitness;
        EvalRequest {
            id: ind.id,
            task: self.config.task.clone(),
            xml: ind.xml.clone(),
            parent_policy: parent_policy.map(|p| self.dir.abs(&p)),
            parent_fitness,
            stage1_threshold: f.stage1_threshold,
            finetune_steps: f.finetune_steps,
            episodes: f.episodes,
            policy_out: self
                .dir
                .abs(&self.dir.policy_rel(&format!("{}.ckpt", ind.id))),
            seed: derive_seed(self.config.seed, Purpose::Evaluation, &[ind.id]),
        }
    }

    /// Generation 0: validates the seed designs, spreads them over the islands, trains (or
    /// loads) π0 and evaluates the seeds with it.
    pub fn seed_generation(&mut self, seeds: &[SeedDesign], progress: &dyn Progress) -> Result<()> {
        if self.state.is_some() {
            return Ok(()); // resume never re-adds seeds
        }
        let valid = self.validate_seeds(seeds)?;
        progress.phase("base controller π0");
        let pi0 = self.base_controller(&valid)?;
        let mut cands = self.spread_seeds(&valid, &pi0);
        let m = self.config.islands;
        let mut state = RunState {
            version: STATE_VERSION,
            generation: 0,
            next_id: cands.len() as IndividualId,
            population: Population::new(m, self.config.island_size),
            pi0: Some(pi0),
            cache: Default::default(),
            evaluations: 0,
            rejected: 0,
            best: None,
            individuals_bytes: 0,
            generations_bytes: 0,
        };
        progress.phase("evaluating seed designs");
        progress.generation_started(0, self.config.generations, cands.len());
        let done = self.evaluate_candidates(&mut state, &mut cands, progress);
        self.finish_generation(state, 0, done, progress)
    }

    /// The seed designs that pass validation (an error when none does).
    fn validate_seeds<'s>(
        &self,
        seeds: &'s [SeedDesign],
    ) -> Result<Vec<(&'s SeedDesign, Validated)>> {
        let mut valid = Vec::new();
        let mut rejected_seeds = Vec::new();
        for s in seeds {
            match self.parts.validator.validate(&s.xml) {
                Ok(v) => valid.push((s, v)),
                Err(reason) => rejected_seeds.push(format!("{}: {reason}", s.name)),
            }
        }
        if valid.is_empty() {
            return Err(EvolutionError::Seeds(if seeds.is_empty() {
                "no seed designs given".into()
            } else {
                format!("no seed design is valid: {}", rejected_seeds.join("; "))
            }));
        }
        Ok(valid)
    }

    /// π0: the configured checkpoint, or one pretrained on the valid seeds (run-relative).
    fn base_controller(&self, valid: &[(&SeedDesign, Validated)]) -> Result<PathBuf> {
        if let Some(p) = &self.config.fitness.pi0 {
            return Ok(p.clone());
        }
        let pi0_rel = self.dir.policy_rel("pi0.ckpt");
        let req = PretrainRequest {
            task: self.config.task.clone(),
            seeds: valid.iter().map(|(_, v)| v.xml.clone()).collect(),
            steps: self.config.fitness.pretrain_steps,
            seed: derive_seed(self.config.seed, Purpose::Pretrain, &[]),
            out: self.dir.abs(&pi0_rel),
        };
        self.parts
            .evaluator
            .pretrain(&req)
            .map_err(EvolutionError::Pretrain)?;
        Ok(pi0_rel)
    }

    /// Spreads the seeds over the islands: slot k takes seed k mod s and island k mod m, for
    /// max(m, s) slots; ids are the slot numbers.
    fn spread_seeds(
        &self,
        valid: &[(&SeedDesign, Validated)],
        pi0: &std::path::Path,
    ) -> Vec<Candidate> {
        let m = self.config.islands;
        let slots = m.max(valid.len());
        (0..slots)
            .map(|k| {
                let (s, v) = &valid[k % valid.len()];
                let ind = Individual {
                    xml: v.xml.clone(),
                    xml_hash: v.hash.clone(),
                    tree: v.tree.clone(),
                    change: Some(format!("seed design {}", s.name)),
                    ..Individual::new(k as IndividualId, 0, k % m, vec![], Origin::Seed)
                };
                Candidate {
                    ind,
                    parent_policy: Some(pi0.to_path_buf()),
                    parent_fitness: None,
                }
            })
            .collect()
    }

    /// Evaluates candidates that passed validation and dedupe (those without a rejection),
    /// using the cache; fills in scores, policy, stats and critique.
    fn evaluate_candidates(
        &self,
        state: &mut RunState,
        cands: &mut [Candidate],
        progress: &dyn Progress,
    ) -> Vec<Individual> {
        let (to_run, first_of) = Self::fresh_designs(state, cands);
        let fresh = self.run_evaluations(state, cands, &to_run, progress);
        for (idx, c) in cands.iter_mut().enumerate() {
            if c.ind.rejection_reason.is_some() {
                continue;
            }
            let hash = &c.ind.xml_hash;
            let (r, cached) = if let Some(r) = fresh.get(hash) {
                (r.clone(), first_of.get(hash) != Some(&idx))
            } else if let Some(r) = state.cache.get(hash) {
                (r.clone(), true)
            } else {
                (EvalResult::failed("no evaluation result"), false)
            };
            apply_result(c, &r, cached);
        }
        // remember fresh results (successful ones) for later identical designs
        for (hash, r) in fresh {
            if r.error.is_none() && r.fitness.is_some() {
                state.cache.insert(hash, r);
            }
        }
        self.critique_accepted(cands);
        cands
            .iter_mut()
            .map(|c| {
                c.ind.seconds = c.ind.timings.total();
                c.ind.clone()
            })
            .collect()
    }

    /// The candidates to evaluate: unrejected, not in the cache, and the first of each hash in
    /// this batch. Returns their indices and the first index of each such hash.
    fn fresh_designs(
        state: &RunState,
        cands: &[Candidate],
    ) -> (Vec<usize>, HashMap<String, usize>) {
        let mut first_of: HashMap<String, usize> = HashMap::new();
        let mut to_run: Vec<usize> = Vec::new();
        for (i, c) in cands.iter().enumerate() {
            if c.ind.rejection_reason.is_some() || state.cache.contains_key(&c.ind.xml_hash) {
                continue;
            }
            if !first_of.contains_key(&c.ind.xml_hash) {
                first_of.insert(c.ind.xml_hash.clone(), i);
                to_run.push(i);
            }
        }
        (to_run, first_of)
    }

    /// Runs the evaluator on `cands[to_run]` in one batch; results by hash, policy paths made
    /// relative to the run directory.
    fn run_evaluations(
        &self,
        state: &mut RunState,
        cands: &[Candidate],
        to_run: &[usize],
        progress: &dyn Progress,
    ) -> HashMap<String, EvalResult> {
        let requests: Vec<EvalRequest> = to_run
            .iter()
            .map(|&i| {
                self.eval_request(
                    &cands[i].ind,
                    cands[i].parent_policy.clone(),
                    cands[i].parent_fitness,
                )
            })
            .collect();
        let results =
            self.parts
                .evaluator
                .evaluate_batch(&requests, self.config.evaluation.workers, &|| {
                    progress.evaluation_done()
                });
        state.evaluations += requests.len() as u64;
        let root = self.dir.root().to_path_buf();
        let rel = |p: Option<PathBuf>| {
            p.map(|p| p.strip_prefix(&root).map(|r| r.to_path_buf()).unwrap_or(p))
        };
        let mut fresh: HashMap<String, EvalResult> = HashMap::new();
        for (&i, mut r) in to_run.iter().zip(results) {
            r.policy = rel(r.policy.take());
            fresh.insert(cands[i].ind.xml_hash.clone(), r);
        }
        fresh
    }

    /// Critiques accepted individuals (in parallel: an LLM critic is slow).
    fn critique_accepted(&self, cands: &mut [Candidate]) {
        let Some(critic) = &self.parts.critic else {
            return;
        };
        let task = &self.config.task;
        let models = self.parts.models.clone();
        let critiques: Vec<Option<crate::critic::Critique>> = cands
            .par_iter()
            .map(|c| {
                if !c.ind.accepted() {
                    return None;
                }
                let model = models.as_ref().and_then(|m| m.model(&c.ind.xml));
                critic.critique(&CritiqueInput {
                    individual: &c.ind,
                    model: model.as_deref(),
                    task,
                })
            })
            .collect();
        for (c, k) in cands.iter_mut().zip(critiques) {
            c.ind.critique = k;
        }
    }

    /// One generation on every island: plan offspring, make and validate them, dedupe,
    /// evaluate, then select survivors, migrate and checkpoint.
    pub fn step(&mut self, progress: &dyn Progress) -> Result<()> {
        let Some(mut state) = self.state.clone() else {
            return Err(EvolutionError::Seeds(
                "step() before the seed generation".into(),
            ));
        };
        let g = state.generation + 1;
        let plans = self.plan_offspring(&state, g);
        // ids in plan order
        let base_id = state.next_id;
        state.next_id += plans.len() as u64;
        let made = self.make_children(&state, &plans, g, base_id);
        let mut cands = dedupe(&state, made);
        let live = cands
            .iter()
            .filter(|c| c.ind.rejection_reason.is_none())
            .count();
        progress.generation_started(g, self.config.generations, live);
        let children = self.evaluate_candidates(&mut state, &mut cands, progress);
        self.finish_generation(state, g, children, progress)
    }

    /// Parent pools and offspring plans, island by island (deterministic).
    fn plan_offspring(&self, state: &RunState, g: u32) -> Vec<Plan> {
        let cfg = &self.config;
        let mut plans = Vec::new();
        for island in &state.population.islands {
            if island.members.is_empty() {
                continue;
            }
            let members = &island.members;
            let dist = |a: usize, b: usize| self.parts.distance.distance(&members[a], &members[b]);
            let mut rng = stream(
                cfg.seed,
                Purpose::Sampling,
                &[g as u64, island.index as u64],
            );
            let pool = sample_pool(members, &cfg.sampling, &dist, &mut rng);
            for slot in 0..cfg.offspring {
                let mut rng = stream(
                    cfg.seed,
                    Purpose::Operator,
                    &[g as u64, island.index as u64, slot as u64, 0],
                );
                let first = &members[pool[slot % pool.len()].0];
                let mut parents = vec![first.clone()];
                if self.parts.crossover.is_some()
                    && pool.len() >= 2
                    && rng.random_bool(cfg.crossover_rate)
                {
                    let others: Vec<usize> = pool
                        .iter()
                        .map(|p| p.0)
                        .filter(|&i| members[i].id != first.id)
                        .collect();
                    let other = others[rng.random_range(0..others.len())];
                    parents.push(members[other].clone());
                }
                plans.push(Plan {
                    island: island.index,
                    slot,
                    parents,
                });
            }
        }
        plans
    }

    /// Makes and validates the children in parallel (each has its own random stream); child
    /// `k` gets id `base_id + k`.
    fn make_children(
        &self,
        state: &RunState,
        plans: &[Plan],
        g: u32,
        base_id: IndividualId,
    ) -> Vec<Individual> {
        let cfg = &self.config;
        let bounds = cfg
            .validation
            .bounds
            .clone()
            .unwrap_or_else(|| crate::bounds::DesignBounds::for_task(&cfg.task));
        plans
            .par_iter()
            .enumerate()
            .map(|(k, plan)| {
                let ctx = OperatorContext {
                    task: &cfg.task,
                    bounds: &bounds,
                    generation: g,
                    island: plan.island,
                    history: &state.population.islands[plan.island].members,
                };
                self.make_child(plan, &ctx, base_id + k as u64)
            })
            .collect()
    }

    /// Applies the plan's operator (crossover for two parents, else mutation guided by the
    /// first parent's critique) and validates the result.
    fn make_child(&self, plan: &Plan, ctx: &OperatorContext, id: IndividualId) -> Individual {
        let mut rng = stream(
            self.config.seed,
            Purpose::Operator,
            &[
                ctx.generation as u64,
                plan.island as u64,
                plan.slot as u64,
                1,
            ],
        );
        let t0 = Instant::now();
        let first = &plan.parents[0];
        let guidance = first.critique.clone();
        let crossover = self
            .parts
            .crossover
            .as_ref()
            .filter(|_| plan.parents.len() >= 2);
        let (result, op_name) = match crossover {
            Some(x) => {
                let refs: Vec<&Individual> = plan.parents.iter().collect();
                (x.crossover(&refs, ctx, &mut rng), x.name().to_string())
            }
            None => (
                self.parts
                    .mutate
                    .mutate(first, guidance.as_ref(), ctx, &mut rng),
                self.parts.mutate.name().to_string(),
            ),
        };
        let mut ind = Individual {
            guidance: if plan.parents.len() >= 2 {
                None
            } else {
                guidance.map(|c| c.text)
            },
            timings: Timings {
                operator: t0.elapsed().as_secs_f64(),
                ..Default::default()
            },
            ..Individual::new(
                id,
                ctx.generation,
                plan.island,
                plan.parents.iter().map(|p| p.id).collect(),
                Origin::variation(op_name, None),
            )
        };
        match result {
            Err(e) => ind.rejection_reason = Some(format!("operator failed: {e}")),
            Ok(off) => {
                if let Origin::Variation { edit, .. } = &mut ind.origin {
                    *edit = Some(off.edit);
                }
                ind.change = Some(off.description);
                self.validate_child(&mut ind, off.xml);
            }
        }
        ind
    }

    /// Validates a child's XML: canonical text, hash and tree, or the rejection reason.
    fn validate_child(&self, ind: &mut Individual, xml: String) {
        let t1 = Instant::now();
        match self.parts.validator.validate(&xml) {
            Ok(v) => {
                ind.xml = v.xml;
                ind.xml_hash = v.hash;
                ind.tree = v.tree;
            }
            Err(reason) => {
                ind.xml = xml;
                ind.rejection_reason = Some(format!("invalid: {reason}"));
            }
        }
        ind.timings.validation = t1.elapsed().as_secs_f64();
    }

    /// Survivor selection, counters, migration, statistics, checkpoint.
    fn finish_generation(
        &mut self,
        mut state: RunState,
        g: u32,
        mut individuals: Vec<Individual>,
        progress: &dyn Progress,
    ) -> Result<()> {
        state.rejected += individuals.iter().filter(|i| !i.accepted()).count() as u64;
        for (i, island) in state.population.islands.iter_mut().enumerate() {
            island.insert(individuals.iter().filter(|x| x.island == i).cloned());
            if g > 0 {
                island.advance();
            }
        }
        let mig = &self.config.migration;
        if g > 0 && mig.interval > 0 && g.is_multiple_of(mig.interval) {
            let migrants = migrate_ring(&mut state.population, mig.rate, g, &mut state.next_id);
            individuals.extend(migrants);
        }
        let rows = self.generation_rows(&state, g, &individuals);
        if let Some(best) = state.population.best()
            && state
                .best
                .as_ref()
                .is_none_or(|b| best_first(best, b).is_lt())
        {
            state.best = Some(best.clone());
        }
        let keep = live_policies(&mut state);
        // write logs, best, then the checkpoint (the commit point), then delete old policies
        state.individuals_bytes = self.dir.append_individuals(&individuals)?;
        state.generations_bytes = self.dir.append_generations(&rows)?;
        if let Some(best) = &state.best {
            self.dir.write_best(g, best)?;
        }
        state.generation = g;
        self.dir.write_state(&state)?;
        self.collect_policies(&keep);
        progress.generation_done(g, state.best.as_ref().and_then(|b| b.fitness));
        self.state = Some(state);
        Ok(())
    }

    /// One `generations.csv` row per island (migrant copies are not counted as candidates).
    fn generation_rows(
        &self,
        state: &RunState,
        g: u32,
        individuals: &[Individual],
    ) -> Vec<GenerationRow> {
        state
            .population
            .islands
            .iter()
            .map(|island| {
                let mine: Vec<&Individual> = individuals
                    .iter()
                    .filter(|x| x.island == island.index && !x.is_migrant_copy())
                    .collect();
                GenerationRow {
                    generation: g,
                    island: island.index,
                    best: island.best().and_then(|b| b.fitness),
                    mean: island.mean_fitness(),
                    diversity: self.mean_pairwise_distance(&island.members),
                    members: island.members.len(),
                    candidates: mine.len(),
                    rejected: mine.iter().filter(|x| !x.accepted()).count(),
                    screened: mine
                        .iter()
                        .filter(|x| x.accepted() && x.stage2.is_none())
                        .count(),
                    best_id: island.best().map(|b| b.id),
                }
            })
            .collect()
    }

    /// Mean distance over all pairs of members (0 for fewer than two).
    fn mean_pairwise_distance(&self, members: &[Individual]) -> f64 {
        let n = members.len();
        let mut sum = 0.0;
        let mut pairs = 0usize;
        for a in 0..n {
            for b in a + 1..n {
                sum += self.parts.distance.distance(&members[a], &members[b]);
                pairs += 1;
            }
        }
        if pairs > 0 { sum / pairs as f64 } else { 0.0 }
    }

    /// Deletes policy files nobody refers to any more (bounded disk use). Failures are
    /// ignored: a leftover file costs only space.
    fn collect_policies(&self, keep: &BTreeSet<PathBuf>) {
        let dir = self.dir.root().join("policies");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return;
        };
        for e in entries.flatten() {
            let rel = PathBuf::from("policies").join(e.file_name());
            if !keep.contains(&rel) {
                let p = e.path();
                if p.is_dir() {
                    let _ = std::fs::remove_dir_all(p);
                } else {
                    let _ = std::fs::remove_file(p);
                }
            }
        }
    }
}

/// Dedupe (sequential, in id order) against the island's members and earlier children on the
/// same island in this generation; attaches each child's first parent's policy and fitness
/// (π0 when the parent has no policy).
fn dedupe(state: &RunState, made: Vec<Individual>) -> Vec<Candidate> {
    let mut seen: HashMap<(usize, String), IndividualId> = HashMap::new();
    let mut cands: Vec<Candidate> = Vec::with_capacity(made.len());
    for mut ind in made {
        let island = &state.population.islands[ind.island];
        if ind.rejection_reason.is_none() {
            let dup = island
                .contains_hash(&ind.xml_hash)
                .or_else(|| seen.get(&(ind.island, ind.xml_hash.clone())).copied());
            match dup {
                Some(other) => {
                    ind.rejection_reason = Some(format!(
                        "duplicate of individual {other} on island {}",
                        ind.island
                    ))
                }
                None => {
                    seen.insert((ind.island, ind.xml_hash.clone()), ind.id);
                }
            }
        }
        let first_parent = ind.parents.first().copied();
        let parent = first_parent.and_then(|p| island.members.iter().find(|m| m.id == p));
        cands.push(Candidate {
            parent_policy: parent
                .and_then(|p| p.policy.clone())
                .or_else(|| state.pi0.clone()),
            parent_fitness: parent.and_then(|p| p.fitness),
            ind,
        });
    }
    cands
}

/// Copies an evaluation result into a candidate: scores, stats, timings (zero when cached),
/// and fitness and policy, or the rejection reason when it gave no finite fitness.
fn apply_result(c: &mut Candidate, r: &EvalResult, cached: bool) {
    let ind = &mut c.ind;
    ind.cached = cached;
    ind.stage1 = r.stage1;
    ind.stage2 = r.stage2;
    ind.stats = r.stats.clone();
    ind.timings.stage1 = if cached { 0.0 } else { r.stage1_seconds };
    ind.timings.stage2 = if cached { 0.0 } else { r.stage2_seconds };
    match (&r.error, r.fitness) {
        (None, Some(f)) if f.is_finite() => {
            ind.fitness = Some(f);
            ind.policy = r.policy.clone().or_else(|| c.parent_policy.clone());
        }
        (err, _) => {
            ind.fitness = None;
            ind.rejection_reason = Some(
                err.clone()
                    .unwrap_or_else(|| "evaluation gave no finite fitness".into()),
            );
        }
    }
}

/// The policies still referenced (π0, current members'); cached results that point at any
/// other policy forget it. Returns the set to keep on disk.
fn live_policies(state: &mut RunState) -> BTreeSet<PathBuf> {
    let mut keep: BTreeSet<PathBuf> = state
        .population
        .members()
        .filter_map(|x| x.policy.clone())
        .collect();
    keep.extend(state.pi0.clone());
    for r in state.cache.values_mut() {
        if r.policy.as_ref().is_some_and(|p| !keep.contains(p)) {
            r.policy = None;
        }
    }
    keep
}
