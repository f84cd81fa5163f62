//! `morphogen experiment TASK`: the paper's baseline comparison on our simulator. Every
//! operator evolves from the same seed designs, run seed and base controller π0 until it has
//! spent the same number of offspring evaluations; then the top designs of each run and the
//! seed designs are retrained from scratch on the same training seeds ([`crate::final_eval`]).
//!
//! ```text
//! OUT/experiment.json        ExperimentResults (every number below)
//! OUT/results.md             Table-1-style comparison, improvement over the seed designs,
//!                            diversity of each operator's top 5, similarity to the seeds
//! OUT/fitness.png            best proxy fitness per generation, one line per operator
//! OUT/training.png           training curves of each operator's best design and the best seed
//! OUT/<operator>/            the operator's run directory
//! OUT/<operator>-final/      the final evaluation of its top designs (final.json, final/)
//! OUT/<operator>-report/     its report (report.md, plots, view.html)
//! OUT/seed-designs/          the seed designs' final evaluation
//! ```
//!
//! π0 depends only on the seed designs, the run seed and its budget, so it is trained once (in
//! the first operator's run) and loaded by the others — the same controller they would each
//! have trained. The budget counts evaluations after the seed generation (which is identical
//! for all operators); it is checked after every generation, so a run may overshoot it by
//! less than one generation's offspring, and the actual counts are reported.

use std::path::{Path, PathBuf};
use std::time::Instant;

use evolution::config::OperatorKind;
use evolution::engine::Components;
use evolution::progress::Progress;
use evolution::{Engine, EvolutionConfig, RunData, SeedDesign};
use physics::Backend;
use report::diversity::{DiversitySummary, Similarity, diversity_of, similarity_to_seeds};
use report::error::write_file;
use report::finals::{DesignResult, FinalConfig, FinalReport};
use report::markdown::{Table, percent_change, pm};
use report::plots::{Axes, Series, line_plot, training_series};
use report::{ReportOptions, write_report};
use tasks::{BuiltinTask, TaskId, TaskKind};

use crate::error::{LabError, Result};
use crate::final_eval::{
    FinalProgress, Runner, Training, evaluate_designs_on, seed_specs, top_specs,
};

/// Settings of an experiment.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Operators to compare, in order (default: builtin, blind, rgs).
    pub operators: Vec<OperatorKind>,
    /// Offspring evaluations per operator, seed generation excluded (default: 24).
    pub budget: u64,
    /// Safety cap on generations per operator, for operators whose children are mostly
    /// rejected before evaluation (default: none = 4 × budget / offspring per generation + 2).
    pub max_generations: Option<u32>,
    /// The evolution settings shared by every operator; `operator` and `generations` are set
    /// per run, `task` and `seed` from the experiment (default: `EvolutionConfig::default()`).
    pub evolution: EvolutionConfig,
    /// The final evaluation of each operator's top designs and of the seed designs
    /// (default: `FinalConfig::default()`).
    pub final_eval: FinalConfig,
    /// Designs per operator whose diversity is reported (default: 5, Table 4).
    pub diversity_top: usize,
    /// Also write each run's report (default: true).
    pub reports: bool,
    /// The command line, recorded in `results.md` (default: none).
    pub command: Option<String>,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            operators: vec![
                OperatorKind::Builtin,
                OperatorKind::Blind,
                OperatorKind::Rgs,
            ],
            budget: 24,
            max_generations: None,
            evolution: EvolutionConfig::default(),
            final_eval: FinalConfig::default(),
            diversity_top: 5,
            reports: true,
            command: None,
        }
    }
}

impl ExperimentConfig {
    /// The generation cap in force.
    pub fn generation_cap(&self) -> u32 {
        self.max_generations.unwrap_or_else(|| {
            let per = (self.evolution.islands * self.evolution.offspring).max(1) as u64;
            (4 * self.budget.div_ceil(per) + 2).min(u32::MAX as u64) as u32
        })
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if self.operators.is_empty() {
            return Err(LabError::Config("give at least one operator".into()));
        }
        let mut seen = std::collections::HashSet::new();
        for op in &self.operators {
            if !seen.insert(op) {
                return Err(LabError::Config(format!("operator {op} is listed twice")));
            }
        }
        if self.budget == 0 {
            return Err(LabError::Config(
                "budget must be at least 1 evaluation".into(),
            ));
        }
        self.evolution.validate()?;
        Ok(self.final_eval.validate()?)
    }
}

/// One operator's outcome.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatorResult {
    /// The operator.
    pub operator: OperatorKind,
    /// Its run directory, relative to the experiment directory.
    pub run_dir: PathBuf,
    /// Its final evaluation's directory, relative to the experiment directory.
    pub final_dir: PathBuf,
    /// Its report's directory, relative to the experiment directory (when reports are on).
    pub report_dir: Option<PathBuf>,
    /// Generations run after the seed generation.
    pub generations: u32,
    /// Offspring evaluations spent (seed generation excluded).
    pub evaluations: u64,
    /// Whether the budget was reached before the generation cap.
    pub budget_reached: bool,
    /// Offspring made (accepted or rejected).
    pub candidates: usize,
    /// Offspring rejected (invalid, duplicate, unstable, …).
    pub rejected: usize,
    /// Best proxy fitness among its generated designs.
    pub best_proxy: Option<f64>,
    /// Wall seconds of evolution (this invocation; 0 when an earlier one finished it).
    pub evolve_seconds: f64,
    /// The final evaluation of its top designs.
    pub final_report: FinalReport,
    /// Pairwise diversity of its top designs.
    pub diversity: Option<DiversitySummary>,
    /// Similarity of its best design (by final distance) to the closest seed design.
    pub similarity: Option<Similarity>,
}

impl OperatorResult {
    /// Its best design by final mean distance (the paper's locomotion score).
    pub fn best(&self) -> Option<&DesignResult> {
        self.final_report
            .designs
            .iter()
            .max_by(|a, b| a.distance_mean.total_cmp(&b.distance_mean))
    }
}

/// What `experiment.json` holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExperimentResults {
    /// The task.
    pub task: TaskId,
    /// The settings.
    pub config: ExperimentConfig,
    /// Per operator, in the order given.
    pub operators: Vec<OperatorResult>,
    /// The seed designs' final evaluation.
    pub seeds: FinalReport,
    /// Diversity of the seed designs themselves (reference row).
    pub seed_diversity: Option<DiversitySummary>,
    /// Wall seconds of this invocation.
    pub seconds: f64,
    /// The machine it ran on.
    pub machine: String,
}

/// Builds the components of one operator's run (the CLI passes the built-in wiring, with
/// worker processes, or the LLM operators).
pub type ComponentsFactory<'a> =
    dyn Fn(&EvolutionConfig, &Path) -> evolution::Result<Components> + 'a;

/// Receives progress of an experiment.
pub trait ExperimentProgress: Send + Sync {
    /// A phase begins (e.g. `evolving with blind`).
    fn phase(&self, _message: &str) {}
    /// The evolution engine's progress sink for the current run.
    fn evolution(&self) -> &dyn Progress;
    /// The final evaluation's progress sink.
    fn final_eval(&self) -> &dyn FinalProgress;
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl ExperimentProgress for Quiet {
    fn evolution(&self) -> &dyn Progress {
        &evolution::progress::NoProgress
    }
    fn final_eval(&self) -> &dyn FinalProgress {
        &()
    }
}

/// A description of this machine: CPU model and core count (from `/proc/cpuinfo` when
/// readable).
pub fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{model}, {cores} cores available, {}", std::env::consts::OS)
}

/// The training of the experiment's final evaluations: `task` on the final evaluation's (or
/// the evolution's) backend and PPO settings.
fn final_training(task: TaskKind, cfg: &ExperimentConfig, base: &EvolutionConfig) -> Training {
    let backend: Backend = cfg.final_eval.backend.unwrap_or(base.backend);
    let mut factory = BuiltinTask::new(task, backend);
    if let Some(h) = cfg.final_eval.horizon {
        factory = factory.with_horizon(h);
    }
    Training {
        tasks: std::sync::Arc::new(factory),
        backend: Some(backend),
        ppo: cfg
            .final_eval
            .ppo
            .clone()
            .unwrap_or_else(|| base.fitness.ppo.clone()),
    }
}

/// Runs (or continues) one operator's evolution in `dir` until the budget is spent.
#[allow(clippy::too_many_arguments)]
fn evolve_one(
    cfg: &ExperimentConfig,
    config: EvolutionConfig,
    dir: &Path,
    seeds: &[SeedDesign],
    factory: &ComponentsFactory<'_>,
    progress: &dyn ExperimentProgress,
) -> Result<(u32, u64, bool, f64)> {
    let started = Instant::now();
    let parts = factory(&config, dir)?;
    let mut engine = if evolution::rundir::has_checkpoint(dir) {
        let stored = evolution::RunDir::existing(dir)?.read_config()?;
        if stored.operator != config.operator
            || stored.task != config.task
            || stored.seed != config.seed
        {
            return Err(LabError::BadRun(format!(
                "{} holds a different run ({} / {} / seed {}); use another --out",
                dir.display(),
                stored.task,
                stored.operator,
                stored.seed
            )));
        }
        Engine::resume(dir, Some(config.generations), parts)?
    } else {
        Engine::create(config, dir, parts)?
    };
    if !engine.initialized() {
        engine.seed_generation(seeds, progress.evolution())?;
    }
    let seed_evals = engine
        .dir()
        .read_individuals()?
        .iter()
        .filter(|i| i.generation == 0 && i.is_seed() && !i.cached)
        .count() as u64;
    let cap = engine.config().generations;
    loop {
        let state = engine
            .state()
            .ok_or_else(|| LabError::BadRun("the run has no seed generation".into()))?;
        let spent = state.evaluations.saturating_sub(seed_evals);
        if spent >= cfg.budget {
            return Ok((
                state.generation,
                spent,
                true,
                started.elapsed().as_secs_f64(),
            ));
        }
        if state.generation >= cap {
            return Ok((
                state.generation,
                spent,
                false,
                started.elapsed().as_secs_f64(),
            ));
        }
        engine.step(progress.evolution())?;
    }
}

/// Runs the experiment on `task` into `out`, every operator starting from `seeds`; the final
/// evaluations' training jobs run by `runner` (`Runner::Threads`: in this process).
pub fn run_experiment(
    task: TaskKind,
    cfg: &ExperimentConfig,
    out: &Path,
    seeds: &[SeedDesign],
    factory: &ComponentsFactory<'_>,
    progress: &dyn ExperimentProgress,
    runner: &Runner,
) -> Result<ExperimentResults> {
    cfg.validate()?;
    let started = Instant::now();
    report::error::create_dir(out)?;
    let out = std::path::absolute(out).map_err(|e| LabError::io(out, e))?;
    let mut base = cfg.evolution.clone();
    base.task = task.into();
    base.seed = cfg.evolution.seed;
    base.generations = cfg.generation_cap();
    // check every operator can be wired before any work starts
    for &op in &cfg.operators {
        let c = EvolutionConfig {
            operator: op,
            ..base.clone()
        };
        factory(&c, &out.join(op.name()))
            .map_err(|e| LabError::Config(format!("operator {op}: {e}")))?;
    }
    let mut runs = Vec::new();
    let mut shared_pi0 = base.fitness.pi0.clone();
    for &op in &cfg.operators {
        let dir = out.join(op.name());
        let mut config = EvolutionConfig {
            operator: op,
            ..base.clone()
        };
        config.fitness.pi0 = shared_pi0.clone();
        progress.phase(&format!("evolving with {op}"));
        let (generations, evaluations, reached, secs) =
            evolve_one(cfg, config, &dir, seeds, factory, progress)?;
        if shared_pi0.is_none() && base.fitness.proxy.needs_pi0() {
            shared_pi0 = Some(dir.join("policies").join("pi0.ckpt"));
        }
        runs.push((op, dir, generations, evaluations, reached, secs));
    }
    // the seed designs, once
    let first = RunData::load(&runs[0].1)?;
    let training = final_training(task, cfg, &base);
    let seed_designs = seed_specs(&first);
    progress.phase("final evaluation of the seed designs");
    let seeds_report = evaluate_designs_on(
        &training,
        &seed_designs,
        &cfg.final_eval,
        &out.join("seed-designs"),
        progress.final_eval(),
        runner,
    )?;
    let seed_pairs: Vec<(String, String)> = seed_designs
        .iter()
        .map(|d| (d.label.clone(), d.xml.clone()))
        .collect();
    let seed_diversity = diversity_of(&seed_pairs)?;
    let mut operators = Vec::new();
    for (op, dir, generations, evaluations, budget_reached, evolve_seconds) in runs {
        let run = RunData::load(&dir)?;
        let designs = top_specs(&run, cfg.final_eval.top);
        let offspring: Vec<&evolution::Individual> = run
            .individuals
            .iter()
            .filter(|i| i.generation > 0 && !i.is_migrant_copy())
            .collect();
        if designs.is_empty() {
            return Err(LabError::BadRun(format!(
                "operator {op}: no generated design was accepted in {} ({} candidates); raise --budget",
                dir.display(),
                offspring.len()
            )));
        }
        progress.phase(&format!("final evaluation of {op}'s top designs"));
        let final_dir = PathBuf::from(format!("{}-final", op.name()));
        let final_report = evaluate_designs_on(
            &training,
            &designs,
            &FinalConfig {
                include_seeds: false,
                ..cfg.final_eval.clone()
            },
            &out.join(&final_dir),
            progress.final_eval(),
            runner,
        )?;
        let div: Vec<(String, String)> = run
            .top_generated(cfg.diversity_top)
            .iter()
            .map(|d| (format!("id{}", d.id), d.xml.clone()))
            .collect();
        let diversity = diversity_of(&div)?;
        let best_xml = final_report
            .designs
            .iter()
            .max_by(|a, b| a.distance_mean.total_cmp(&b.distance_mean))
            .map(|d| (d.design.label.clone(), d.design.xml.clone()));
        let similarity = match &best_xml {
            Some(b) => similarity_to_seeds(b, &seed_pairs)?,
            None => None,
        };
        let report_dir = cfg
            .reports
            .then(|| PathBuf::from(format!("{}-report", op.name())));
        if let Some(r) = &report_dir {
            progress.phase(&format!("report of {op}'s run"));
            let opts = ReportOptions {
                out: Some(out.join(r)),
                finals: Some(out.join(&final_dir)),
                ..ReportOptions::default()
            };
            write_report(&dir, &opts)?;
        }
        operators.push(OperatorResult {
            operator: op,
            run_dir: PathBuf::from(op.name()),
            final_dir,
            report_dir,
            generations,
            evaluations,
            budget_reached,
            candidates: offspring.len(),
            rejected: offspring.iter().filter(|i| !i.accepted()).count(),
            best_proxy: run.top_generated(1).first().and_then(|b| b.fitness),
            evolve_seconds,
            final_report,
            diversity,
            similarity,
        });
    }
    let results = ExperimentResults {
        task: task.into(),
        config: cfg.clone(),
        operators,
        seeds: seeds_report,
        seed_diversity,
        seconds: started.elapsed().as_secs_f64(),
        machine: machine(),
    };
    write_outputs(&results, &out)?;
    Ok(results)
}

fn write_outputs(results: &ExperimentResults, out: &Path) -> Result<()> {
    let json = serde_json::to_string_pretty(results)
        .map_err(|e| LabError::Config(format!("serialising the results: {e}")))?;
    write_file(&out.join("experiment.json"), json)?;
    // best proxy fitness per generation, per operator (max over islands)
    let mut series = Vec::new();
    for (k, op) in results.operators.iter().enumerate() {
        let run = RunData::load(&out.join(&op.run_dir))?;
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for r in &run.generations {
            if let Some(b) = r.best {
                match pts.last_mut() {
                    Some(p) if p.0 == r.generation as f64 => p.1 = p.1.max(b),
                    _ => pts.push((r.generation as f64, b)),
                }
            }
        }
        series.push(Series {
            label: op.operator.to_string(),
            points: pts,
            color: k,
            dashed: false,
            band: Vec::new(),
        });
    }
    line_plot(
        &out.join("fitness.png"),
        &Axes {
            title: format!("{}: best proxy fitness per generation", results.task),
            x: "generation".into(),
            y: "proxy fitness: distance (m)".into(),
        },
        &series,
    )?;
    // Figure 4: training curves of each operator's best design and of the best seed design
    let mut curves: Vec<(String, Vec<PathBuf>)> = Vec::new();
    for op in &results.operators {
        if let Some(best) = op.best() {
            curves.push((
                format!("{} {}", op.operator, best.design.label),
                best.runs
                    .iter()
                    .map(|r| out.join(&op.final_dir).join(&r.dir).join("metrics.csv"))
                    .collect(),
            ));
        }
    }
    if let Some(s) = results.seeds.best_seed() {
        curves.push((
            format!("best seed {}", s.design.label),
            s.runs
                .iter()
                .map(|r| out.join("seed-designs").join(&r.dir).join("metrics.csv"))
                .collect(),
        ));
    }
    curves.retain(|(_, files)| files.iter().all(|f| f.is_file()) && !files.is_empty());
    line_plot(
        &out.join("training.png"),
        &Axes {
            title: format!(
                "{}: training from scratch ({}), mean over seeds, range shaded",
                results.task, results.seeds.controller
            ),
            x: "environment steps".into(),
            y: "training episode return".into(),
        },
        &training_series(&curves)?,
    )?;
    Ok(write_file(
        &out.join("results.md"),
        results_markdown(results),
    )?)
}

/// The whole `results.md`.
pub fn results_markdown(r: &ExperimentResults) -> String {
    let mut s = results_header(r);
    push_score_table(&mut s, r);
    push_improvement(&mut s, r);
    push_diversity(&mut s, r);
    push_similarity(&mut s, r);
    push_runs(&mut s, r);
    s
}

/// Title, command and the paragraph describing the experiment's setup.
fn results_header(r: &ExperimentResults) -> String {
    let c = &r.config;
    let e = &c.evolution;
    let f = &c.final_eval;
    let ctl = &r.seeds.controller;
    let mut s = format!("# Operator comparison on {}\n\n", r.task);
    if let Some(cmd) = &c.command {
        s.push_str(&format!("Command: `{cmd}`\n\n"));
    }
    s.push_str(&format!(
        "Machine: {}. Wall time {:.0} s.\n\n\
         Every operator starts from the same {} seed designs and run seed {}, on {} islands × {} \
         individuals with {} offspring per island per generation, proxy fitness {}, until it has \
         spent {} offspring evaluations. Then its top {} \
         generated designs and the seed designs are retrained from scratch ({}: {} steps, {} \
         policy) on training seeds {}..{} and evaluated over {} deterministic episodes each. \
         Scores are mean ± std over seeds; the proxy fitness is the run's stage-2 distance.\n\n",
        r.machine,
        r.seconds,
        r.seeds.designs.len(),
        e.seed,
        e.islands,
        e.island_size,
        e.offspring,
        e.fitness.describe(),
        c.budget,
        f.top,
        ctl,
        r.seeds.steps,
        f.policy,
        f.first_seed,
        f.first_seed + f.seeds as u64 - 1,
        f.eval_episodes,
    ));
    s
}

/// A design's proxy fitness as a table cell (`–` when it has none).
fn proxy_cell(d: &DesignResult) -> String {
    d.design
        .proxy_fitness
        .map_or("–".into(), |v| format!("{v:.3}"))
}

/// Table 1: every operator's ranked designs and the seed designs.
fn push_score_table(s: &mut String, r: &ExperimentResults) {
    let ctl = &r.seeds.controller;
    s.push_str(&format!("## Locomotion score ({ctl}; paper Table 1)\n\n"));
    let mut t = Table::new(&[
        "method",
        "design",
        &format!("score: distance m ({ctl})"),
        &format!("return ({ctl})"),
        "proxy fitness (m)",
    ]);
    for op in &r.operators {
        let mut ranked: Vec<&DesignResult> = op.final_report.designs.iter().collect();
        ranked.sort_by(|a, b| b.distance_mean.total_cmp(&a.distance_mean));
        for (i, d) in ranked.iter().enumerate() {
            t.row(vec![
                format!("{}{}", op.operator, superscript(i + 1)),
                format!("`{}`", d.design.label),
                pm(d.distance_mean, d.distance_std, 3),
                pm(d.return_mean, d.return_std, 1),
                proxy_cell(d),
            ]);
        }
    }
    let mut seeds: Vec<&DesignResult> = r.seeds.designs.iter().collect();
    seeds.sort_by(|a, b| b.distance_mean.total_cmp(&a.distance_mean));
    for d in &seeds {
        t.row(vec![
            "seed design".into(),
            format!("`{}`", d.design.label),
            pm(d.distance_mean, d.distance_std, 3),
            pm(d.return_mean, d.return_std, 1),
            proxy_cell(d),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(
        "\nThe score is the paper's: distance travelled by the root in the episode (m), with the \
         final policy's deterministic actions. Within each operator, designs are ranked by it \
         (superscript = rank). ",
    );
    s.push_str(&return_note(&r.task));
}

/// Each operator's best design against the best seed design.
fn push_improvement(s: &mut String, r: &ExperimentResults) {
    s.push_str("## Improvement of each operator's best design over the best seed design\n\n");
    match r.seeds.best_seed() {
        Some(seed) => push_improvement_table(s, r, seed),
        None => s.push_str("No seed design was evaluated.\n"),
    }
    s.push('\n');
}

/// The improvement table, relative to the best seed design `seed`.
fn push_improvement_table(s: &mut String, r: &ExperimentResults, seed: &DesignResult) {
    let ctl = &r.seeds.controller;
    s.push_str(&format!(
        "Best seed design (by final distance): `{}`, distance {} m, return {}, proxy fitness {}.\n\n",
        seed.design.label,
        pm(seed.distance_mean, seed.distance_std, 3),
        pm(seed.return_mean, seed.return_std, 1),
        proxy_cell(seed)
    ));
    let best_seed_proxy = r
        .seeds
        .designs
        .iter()
        .filter_map(|d| d.design.proxy_fitness)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut t = Table::new(&[
        "operator",
        "best design",
        &format!("distance m ({ctl})"),
        "vs seed",
        &format!("return ({ctl})"),
        "vs seed",
        "best proxy fitness",
        "vs best seed proxy",
    ]);
    for op in &r.operators {
        let Some(b) = op.best() else { continue };
        t.row(vec![
            op.operator.to_string(),
            format!("`{}`", b.design.label),
            pm(b.distance_mean, b.distance_std, 3),
            percent_change(b.distance_mean, seed.distance_mean),
            pm(b.return_mean, b.return_std, 1),
            percent_change(b.return_mean, seed.return_mean),
            op.best_proxy.map_or("–".into(), |v| format!("{v:.3}")),
            op.best_proxy
                .map_or("–".into(), |v| percent_change(v, best_seed_proxy)),
        ]);
    }
    s.push_str(&t.render());
}

/// Table 4: diversity of each operator's top designs and of the seed designs.
fn push_diversity(s: &mut String, r: &ExperimentResults) {
    s.push_str(&format!(
        "## Diversity of each operator's top {} designs (paper Table 4)\n\n",
        r.config.diversity_top
    ));
    let mut t = Table::new(&[
        "designs of",
        "n",
        "TED (structural, normalised topology)",
        "TED (kinematic, normalised)",
        "JSD (limb lengths, bits)",
    ]);
    let row = |name: String, d: &Option<DiversitySummary>| match d {
        Some(d) => vec![
            name,
            d.designs.to_string(),
            format!("{:.3}", d.ted_topology),
            format!("{:.3}", d.ted_kinematic),
            format!("{:.3}", d.jsd),
        ],
        None => vec![name, "<2".into(), "–".into(), "–".into(), "–".into()],
    };
    for op in &r.operators {
        t.row(row(op.operator.to_string(), &op.diversity));
    }
    t.row(row("seed designs (reference)".into(), &r.seed_diversity));
    s.push_str(&t.render());
}

/// Table 3: similarity of each operator's best design to its closest seed design.
fn push_similarity(s: &mut String, r: &ExperimentResults) {
    s.push_str("\n## Similarity of each operator's best design to its closest seed design (paper Table 3)\n\n");
    let mut t = Table::new(&[
        "operator",
        "best design",
        "closest seed",
        "topology similarity",
        "kinematic similarity",
    ]);
    for op in &r.operators {
        if let (Some(b), Some(sim)) = (op.best(), &op.similarity) {
            t.row(vec![
                op.operator.to_string(),
                format!("`{}`", b.design.label),
                format!("`{}`", sim.closest_seed),
                format!("{:.1} %", 100.0 * sim.topology),
                format!("{:.1} %", 100.0 * sim.kinematic),
            ]);
        }
    }
    s.push_str(&t.render());
}

/// The runs table, the seed designs' evaluation time and the plots.
fn push_runs(s: &mut String, r: &ExperimentResults) {
    s.push_str("\n## Runs\n\n");
    let mut t = Table::new(&[
        "operator",
        "generations",
        "offspring evaluations",
        "budget reached",
        "offspring",
        "rejected",
        "evolution wall s",
        "final wall s",
        "run",
    ]);
    for op in &r.operators {
        t.row(vec![
            op.operator.to_string(),
            op.generations.to_string(),
            op.evaluations.to_string(),
            if op.budget_reached {
                "yes".into()
            } else {
                "no (generation cap)".into()
            },
            op.candidates.to_string(),
            op.rejected.to_string(),
            format!("{:.0}", op.evolve_seconds),
            format!("{:.0}", op.final_report.seconds),
            run_links(op),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(&format!(
        "\nSeed designs' final evaluation: {:.0} s ([seed-designs/final.md](seed-designs/final.md)).\n\n\
         ![best proxy fitness per generation](fitness.png)\n\n![training curves](training.png)\n",
        r.seeds.seconds
    ));
}

/// Links to an operator's run directory, final evaluation, report and viewer.
fn run_links(op: &OperatorResult) -> String {
    let mut s = format!(
        "[{d}/]({d}/) · [final]({f}/final.md)",
        d = op.run_dir.display(),
        f = op.final_dir.display()
    );
    if let Some(r) = &op.report_dir {
        s.push_str(&format!(
            " · [report]({r}/report.md) · [viewer]({r}/view.html)",
            r = r.display()
        ));
    }
    s
}

fn superscript(n: usize) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    n.to_string()
        .chars()
        .map(|c| c.to_digit(10).map_or(c, |d| D[d as usize]))
        .collect()
}

/// What the return column contains for `task`: whether the task pays an alive bonus (its
/// default definition; `docs/tasks.md`).
fn return_note(task: &TaskId) -> String {
    let bonus = task.kind().map(|k| tasks::definition(k).alive_bonus);
    match bonus {
        Some(b) if b > 0.0 => format!(
            "The return includes the task's alive bonus ({b} per control step), so a design \
             that stands still for the whole episode earns a high return with no distance.\n\n"
        ),
        Some(_) => format!(
            "The {task} reward has no alive bonus: the return is forward progress minus the \
             control cost.\n\n"
        ),
        None => "\n\n".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superscripts() {
        assert_eq!(superscript(1), "¹");
        assert_eq!(superscript(12), "¹²");
    }

    #[test]
    fn validation_names_the_problem() {
        let c = ExperimentConfig {
            operators: vec![OperatorKind::Blind, OperatorKind::Blind],
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("twice"));
        let c = ExperimentConfig {
            budget: 0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("budget"));
        assert!(ExperimentConfig::default().validate().is_ok());
    }

    #[test]
    fn generation_cap_scales_with_the_budget() {
        let mut c = ExperimentConfig {
            budget: 16,
            ..Default::default()
        };
        c.evolution.islands = 2;
        c.evolution.offspring = 4;
        // 8 offspring per generation → 2 generations → cap 4 × 2 + 2
        assert_eq!(c.generation_cap(), 10);
        c.max_generations = Some(3);
        assert_eq!(c.generation_cap(), 3);
    }

    #[test]
    fn return_note_says_which_tasks_pay_an_alive_bonus() {
        assert!(return_note(&TaskKind::Hopper.into()).contains("alive bonus (1 per control step)"));
        assert!(return_note(&TaskKind::Gap.into()).contains("alive bonus (0.1 per control step)"));
        assert!(return_note(&TaskKind::Ant.into()).contains("no alive bonus"));
        assert!(return_note(&TaskKind::Swimmer.into()).contains("no alive bonus"));
    }
}
