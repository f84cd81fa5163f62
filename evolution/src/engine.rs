//! The evolution engine (§4): seeds the islands (structure pretraining), trains or loads π0,
//! then runs generations — comprehensive sampling per island, mutation and crossover,
//! validation and dedupe, two-stage proxy fitness in parallel, critique, survivor selection,
//! ring migration — and checkpoints the run directory after every generation.
//!
//! Every component is a trait object ([`Components`]), so a program embedding the engine can
//! bring its own operator, critic, evaluator, validator or distance.

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError, mpsc};
use std::time::Instant;

use rand::RngExt;
use rayon::prelude::*;

use crate::config::{EvolutionConfig, StartPolicy};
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
use crate::sampling::{Role, pick_parent, sample_pool};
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

/// A service the operators and the critic call (the LLM server). The engine asks it whether
/// the run must stop, what it spent on each individual, and how long its log is at each
/// checkpoint (resuming cuts the log back to that length).
pub trait OperatorService: Send + Sync {
    /// `Some(reason)` once the run must stop at its last checkpoint (the service gave up).
    fn stop_reason(&self) -> Option<String>;
    /// What the service spent on individual `id` (taken once, when the individual is logged).
    fn take_usage(&self, id: IndividualId) -> Option<llm::TokenTotals>;
    /// Length in bytes of the service's log.
    fn log_bytes(&self) -> Option<u64>;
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
    /// The service behind the operators and critic, if they use one (`None`: nothing to ask).
    pub service: Option<Arc<dyn OperatorService>>,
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
/// mutation, `crossover_parents` for a crossover).
struct Plan {
    island: usize,
    slot: usize,
    parents: Vec<Individual>,
    /// How each parent entered the pool (elite, diverse, random), logged with the child.
    roles: Vec<Role>,
}

/// A candidate between creation and evaluation.
#[derive(Clone)]
struct Candidate {
    ind: Individual,
    /// The policy stage 1 and 2 start from (π0, or the first parent's).
    parent_policy: Option<PathBuf>,
    /// The first parent's fitness (the stage-1 bar).
    parent_fitness: Option<f64>,
}

impl Candidate {
    /// The fitness-cache key: the design and the policy its evaluation starts from, so a
    /// design reached from another parent never reuses a score earned from another start.
    fn cache_key(&self) -> String {
        cache_key(&self.ind.xml_hash, self.parent_policy.as_deref())
    }
}

/// The fitness-cache key of a design (canonical hash) evaluated from `start`.
pub fn cache_key(hash: &str, start: Option<&std::path::Path>) -> String {
    match start {
        Some(p) => format!("{hash}@{}", p.display()),
        None => format!("{hash}@-"),
    }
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
            self.check_service()?;
            self.step(progress)?;
        }
        self.state
            .as_ref()
            .ok_or_else(|| EvolutionError::Seeds("the run has no seed generation".into()))
    }

    /// Runs `op` (parallel operator or critic calls) on as many threads as the LLM client may
    /// have requests in flight (`llm.client.max_concurrency`) with the LLM operator, whatever
    /// the core count; on rayon's pool (one thread per core) otherwise.
    fn with_call_threads<R: Send>(&self, op: impl FnOnce() -> R + Send) -> R {
        if self.config.operator == crate::config::OperatorKind::Llm {
            let threads = self.config.llm.client.max_concurrency.max(1);
            if let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                return pool.install(op);
            }
        }
        op()
    }

    /// An error naming the checkpoint once the operators' service asks the run to stop.
    fn check_service(&self) -> Result<()> {
        match self.parts.service.as_ref().and_then(|s| s.stop_reason()) {
            Some(reason) => Err(EvolutionError::Stopped {
                generation: self.state.as_ref().map_or(0, |s| s.generation),
                reason,
                dir: self.dir.root().to_path_buf(),
            }),
            None => Ok(()),
        }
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
            proxy: f.proxy,
            parent_policy: parent_policy.map(|p| self.dir.abs(&p)),
            parent_fitness,
            stage1_threshold: f.stage1_threshold,
            finetune_steps: f.finetune_steps,
            episodes: f.episodes,
            stage1_episodes: f.stage1_episodes,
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
        let pi0 = self.base_controller(&valid, progress)?;
        let mut cands = self.spread_seeds(&valid, &pi0);
        let m = self.config.islands;
        let mut state = RunState {
            version: STATE_VERSION,
            generation: 0,
            next_id: cands.len() as IndividualId,
            population: Population::new(m, self.config.island_size),
            pi0,
            cache: Default::default(),
            evaluations: 0,
            rejected: 0,
            best: None,
            individuals_bytes: 0,
            generations_bytes: 0,
            llm_calls_bytes: None,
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

    /// π0 when the proxy uses one: the configured checkpoint, or one pretrained on all valid
    /// seeds, interleaved (run-relative). None for the scratch proxy.
    fn base_controller(
        &self,
        valid: &[(&SeedDesign, Validated)],
        progress: &dyn Progress,
    ) -> Result<Option<PathBuf>> {
        if !self.config.fitness.proxy.needs_pi0() {
            return Ok(None);
        }
        if let Some(p) = &self.config.fitness.pi0 {
            return Ok(Some(p.clone()));
        }
        progress.phase("base controller π0");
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
        Ok(Some(pi0_rel))
    }

    /// Spreads the seeds over the islands: slot k takes seed k mod s and island k mod m, for
    /// max(m, s) slots; ids are the slot numbers.
    fn spread_seeds(
        &self,
        valid: &[(&SeedDesign, Validated)],
        pi0: &Option<PathBuf>,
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
                    parent_policy: pi0.clone(),
                    parent_fitness: None,
                }
            })
            .collect()
    }

    /// Evaluates candidates that passed validation and dedupe (those without a rejection),
    /// using the cache; fills in scores, policy, stats and critique. The critic works while
    /// the evaluations run: each freshly evaluated candidate is critiqued as soon as its
    /// result is in (an LLM critic's requests overlap the simulations), the cache hits and
    /// in-batch duplicates after the batch.
    fn evaluate_candidates(
        &self,
        state: &mut RunState,
        cands: &mut [Candidate],
        progress: &dyn Progress,
    ) -> Vec<Individual> {
        let keys: Vec<String> = cands.iter().map(Candidate::cache_key).collect();
        let (to_run, first_of) = Self::fresh_designs(state, cands, &keys);
        let (fresh, critiques) = Critics::new(self).run(|queue| {
            let fresh = self.run_evaluations(state, cands, &keys, &to_run, queue, progress);
            for (idx, c) in cands.iter_mut().enumerate() {
                if c.ind.rejection_reason.is_some() {
                    continue;
                }
                let key = &keys[idx];
                let (r, cached) = if let Some(r) = fresh.get(key) {
                    (r.clone(), first_of.get(key) != Some(&idx))
                } else if let Some(r) = state.cache.get(key) {
                    (r.clone(), true)
                } else {
                    (EvalResult::failed("no evaluation result"), false)
                };
                let queued = !cached && fresh.contains_key(key);
                apply_result(c, &r, cached);
                // the fresh ones were queued as their evaluations finished
                if let Some(queue) = queue
                    && !queued
                {
                    queue.push(idx, c.ind.clone());
                }
            }
            fresh
        });
        // remember fresh results (successful ones) for later identical requests
        for (key, r) in fresh {
            if r.error.is_none() && r.fitness.is_some() {
                state.cache.insert(key, r);
            }
        }
        for (idx, k) in critiques {
            cands[idx].ind.critique = k;
        }
        cands
            .iter_mut()
            .map(|c| {
                c.ind.seconds = c.ind.timings.total();
                c.ind.clone()
            })
            .collect()
    }

    /// The candidates to evaluate: unrejected, not in the cache, and the first of each cache
    /// key (design, start policy) in this batch. Returns their indices and the first index of
    /// each such key.
    fn fresh_designs(
        state: &RunState,
        cands: &[Candidate],
        keys: &[String],
    ) -> (Vec<usize>, HashMap<String, usize>) {
        let mut first_of: HashMap<String, usize> = HashMap::new();
        let mut to_run: Vec<usize> = Vec::new();
        for (i, c) in cands.iter().enumerate() {
            if c.ind.rejection_reason.is_some() || state.cache.contains_key(&keys[i]) {
                continue;
            }
            if !first_of.contains_key(&keys[i]) {
                first_of.insert(keys[i].clone(), i);
                to_run.push(i);
            }
        }
        (to_run, first_of)
    }

    /// Runs the evaluator on `cands[to_run]` in one batch; results by cache key, policy paths
    /// made relative to the run directory. Each accepted candidate goes to `queue` (the critic)
    /// as soon as its evaluation returns.
    fn run_evaluations(
        &self,
        state: &mut RunState,
        cands: &[Candidate],
        keys: &[String],
        to_run: &[usize],
        queue: Option<&CritiqueQueue>,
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
        let on_done = |j: usize, r: &EvalResult| {
            progress.evaluation_done();
            if let Some(queue) = queue {
                let mut c = cands[to_run[j]].clone();
                apply_result(&mut c, &self.relative(r), false);
                queue.push(to_run[j], c.ind);
            }
        };
        let results = self.parts.evaluator.evaluate_batch(
            &requests,
            self.config.evaluation.workers,
            &on_done,
        );
        state.evaluations += requests.len() as u64;
        let mut fresh: HashMap<String, EvalResult> = HashMap::new();
        for (&i, r) in to_run.iter().zip(results) {
            fresh.insert(keys[i].clone(), self.relative(&r));
        }
        fresh
    }

    /// `r` with its policy path relative to the run directory.
    fn relative(&self, r: &EvalResult) -> EvalResult {
        let mut r = r.clone();
        let root = self.dir.root();
        r.policy = r
            .policy
            .map(|p| p.strip_prefix(root).map(|x| x.to_path_buf()).unwrap_or(p));
        r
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
        // the service gave up while the children were made: stop before evaluating them (the
        // generation is redone on resume)
        self.check_service()?;
        let mut cands = dedupe(&state, made, self.config.fitness.start);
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
                let Some((first_idx, first_role)) = pick_parent(&pool, &cfg.sampling, &mut rng)
                else {
                    continue;
                };
                let first = &members[first_idx];
                let mut parents = vec![first.clone()];
                let mut roles = vec![first_role];
                if self.parts.crossover.is_some()
                    && pool.len() >= 2
                    && rng.random_bool(cfg.crossover_rate)
                {
                    let mut others: Vec<(usize, Role)> = pool
                        .iter()
                        .copied()
                        .filter(|&(i, _)| members[i].id != first.id)
                        .collect();
                    // k - 1 distinct others, drawn without replacement
                    for _ in 1..cfg.crossover_parents.min(others.len() + 1) {
                        let (other, role) = others.swap_remove(rng.random_range(0..others.len()));
                        parents.push(members[other].clone());
                        roles.push(role);
                    }
                }
                plans.push(Plan {
                    island: island.index,
                    slot,
                    parents,
                    roles,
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
        self.with_call_threads(|| {
            plans
                .par_iter()
                .enumerate()
                .map(|(k, plan)| {
                    let ctx = OperatorContext {
                        task: &cfg.task,
                        bounds: &bounds,
                        generation: g,
                        island: plan.island,
                        child: base_id + k as u64,
                        history: &state.population.islands[plan.island].members,
                    };
                    self.make_child(plan, &ctx, base_id + k as u64)
                })
                .collect()
        })
    }

    /// Applies the plan's operator (crossover for several parents, else mutation guided by the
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
            parent_roles: plan.roles.clone(),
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
        if let Some(service) = &self.parts.service {
            for ind in &mut individuals {
                ind.llm = service.take_usage(ind.id);
            }
        }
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
        state.llm_calls_bytes = self.parts.service.as_ref().and_then(|s| s.log_bytes());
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
/// same island in this generation; attaches each child's start policy (π0, or with
/// `start = parent` its first parent's policy, π0 when the parent has none) and its first
/// parent's fitness.
fn dedupe(state: &RunState, made: Vec<Individual>, start: StartPolicy) -> Vec<Candidate> {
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
        let parent_policy = match start {
            StartPolicy::Pi0 => state.pi0.clone(),
            StartPolicy::Parent => parent
                .and_then(|p| p.policy.clone())
                .or_else(|| state.pi0.clone()),
        };
        cands.push(Candidate {
            parent_policy,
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

/// Accepted candidates waiting for their critique (index among the generation's candidates).
struct CritiqueQueue {
    tx: Mutex<mpsc::Sender<(usize, Individual)>>,
}

impl CritiqueQueue {
    /// Queues `ind` (candidate `idx`) when it was accepted.
    fn push(&self, idx: usize, ind: Individual) {
        if ind.accepted() {
            let tx = self.tx.lock().unwrap_or_else(PoisonError::into_inner);
            // the receivers live until the queue is dropped
            let _ = tx.send((idx, ind));
        }
    }
}

/// Critic threads that take candidates from a [`CritiqueQueue`] while the caller works.
struct Critics<'e> {
    engine: &'e Engine,
}

impl<'e> Critics<'e> {
    fn new(engine: &'e Engine) -> Self {
        Critics { engine }
    }

    /// Threads critiquing at once: as many as the LLM client's requests in flight with the
    /// LLM operator, one per core otherwise.
    fn threads(&self) -> usize {
        let c = &self.engine.config;
        if c.operator == crate::config::OperatorKind::Llm {
            c.llm.client.max_concurrency.max(1)
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }

    /// Runs `work` with a queue (`None` without a critic) whose candidates are critiqued on
    /// other threads meanwhile; returns what `work` returned and every critique by candidate
    /// index, once all are done.
    fn run<R>(
        &self,
        work: impl FnOnce(Option<&CritiqueQueue>) -> R,
    ) -> (R, Vec<(usize, Option<crate::critic::Critique>)>) {
        let Some(critic) = &self.engine.parts.critic else {
            return (work(None), Vec::new());
        };
        let models = &self.engine.parts.models;
        let task = &self.engine.config.task;
        let (tx, rx) = mpsc::channel::<(usize, Individual)>();
        let rx = Mutex::new(rx);
        let out = Mutex::new(Vec::new());
        let r = std::thread::scope(|s| {
            for _ in 0..self.threads() {
                s.spawn(|| {
                    loop {
                        let job = rx.lock().unwrap_or_else(PoisonError::into_inner).recv();
                        let Ok((idx, ind)) = job else { break };
                        let model = models.as_ref().and_then(|m| m.model(&ind.xml));
                        let k = critic.critique(&CritiqueInput {
                            individual: &ind,
                            model: model.as_deref(),
                            task,
                        });
                        out.lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .push((idx, k));
                    }
                });
            }
            let queue = CritiqueQueue { tx: Mutex::new(tx) };
            let r = work(Some(&queue));
            drop(queue); // closes the channel: the threads finish the queue and stop
            r
        });
        let mut critiques = out.into_inner().unwrap_or_else(PoisonError::into_inner);
        critiques.sort_by_key(|(idx, _)| *idx);
        (r, critiques)
    }
}
