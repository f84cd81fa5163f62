//! Final evaluation (paper §5.1, Table 1): retrain chosen designs from scratch over several
//! seeds under one budget — the fine-tuned controller "FC" (0.3 M steps) or the fully trained
//! controller "FTC" (a converged budget) — and report mean ± std over seeds of the final
//! policies' deterministic return and distance.
//!
//! ```text
//! DIR/final.json              FinalReport (FC); final_ftc.json for --full
//! DIR/final.md                the Markdown table
//! DIR/final/<design>/seed<k>/ one training run (metrics.csv, curve.png, latest/, best/, summary.json)
//! ```
//!
//! Jobs (design × seed) run `workers` at a time, each on its own single-thread pool, so two
//! cores train two seeds at once and memory is bounded by `workers` environment pools and
//! policies. Results do not depend on `workers` (the simulator pool and PPO give identical
//! results for any thread count). A job whose `summary.json` shows the same robot, steps,
//! seed and PPO settings is reused, so an interrupted evaluation continues where it stopped.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use physics::Backend;
use rl::{PolicyKind, PpoConfig, RobotSetup, RunOptions, RunSummary, Start};
use tasks::TaskKind;

use crate::error::{ReportError, Result, read_to_string, write_file};
use crate::markdown::{Table, pm};
use crate::rundata::{RunData, safe_name, seed_name};

/// Settings of a final evaluation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FinalConfig {
    /// Top generated designs of the run to retrain (default: 3).
    pub top: usize,
    /// Training seeds per design (default: 6, as in the paper).
    pub seeds: usize,
    /// First training seed; design-independent, so every design sees the same seeds
    /// (default: 0).
    pub first_seed: u64,
    /// Environment steps of the FC budget (default: 300 000, the paper's FC).
    pub steps: u64,
    /// Environment steps of the FTC budget, used with `full` (default: 2 000 000).
    pub full_steps: u64,
    /// Use the FTC budget instead of FC (default: false).
    pub full: bool,
    /// Also retrain the run's seed designs under the same budget (default: true).
    pub include_seeds: bool,
    /// Policy architecture trained from scratch (default: mlp — the structure is fixed).
    pub policy: PolicyKind,
    /// PPO settings (default: none = the run's `fitness.ppo`).
    pub ppo: Option<PpoConfig>,
    /// Deterministic evaluation episodes of each final policy (default: 10).
    pub eval_episodes: usize,
    /// Evaluate during training every this many steps, for the curves (default: 0 = a tenth
    /// of the budget).
    pub eval_every: u64,
    /// Jobs at once; 0 = one per core (default: 0).
    pub workers: usize,
    /// Control steps per episode (default: none = the task's, 1000).
    pub horizon: Option<usize>,
    /// Simulator backend (default: none = the run's).
    pub backend: Option<Backend>,
}

impl Default for FinalConfig {
    fn default() -> Self {
        FinalConfig {
            top: 3,
            seeds: 6,
            first_seed: 0,
            steps: 300_000,
            full_steps: 2_000_000,
            full: false,
            include_seeds: true,
            policy: PolicyKind::Mlp,
            ppo: None,
            eval_episodes: 10,
            eval_every: 0,
            workers: 0,
            horizon: None,
            backend: None,
        }
    }
}

impl FinalConfig {
    /// The training budget in force (FC or FTC).
    pub fn budget(&self) -> u64 {
        if self.full {
            self.full_steps
        } else {
            self.steps
        }
    }

    /// `FC` or `FTC`.
    pub fn controller(&self) -> &'static str {
        if self.full { "FTC" } else { "FC" }
    }

    /// The file stem of the outputs: `final` (FC) or `final_ftc` (FTC).
    pub fn stem(&self) -> &'static str {
        if self.full { "final_ftc" } else { "final" }
    }

    /// Jobs at once.
    pub fn effective_workers(&self) -> usize {
        if self.workers > 0 {
            self.workers
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        let mut p = Vec::new();
        if self.seeds == 0 {
            p.push("seeds must be at least 1");
        }
        if self.budget() == 0 {
            p.push("the training budget (steps) must be at least 1");
        }
        if self.eval_episodes == 0 {
            p.push("eval_episodes must be at least 1");
        }
        if self.horizon == Some(0) {
            p.push("horizon must be at least 1");
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(ReportError::Config(p.join("; ")))
        }
    }
}

/// Where a design comes from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum Origin {
    /// The run's `rank`-th best generated design (1 = best).
    Top {
        /// Rank by proxy fitness.
        rank: usize,
    },
    /// A seed design (generation 0).
    Seed,
    /// Given directly (a file).
    Given,
}

/// A design to retrain.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesignSpec {
    /// Unique, file-name-safe label (`top1-id42`, `seed-gym_hopper`).
    pub label: String,
    /// Where it comes from.
    pub origin: Origin,
    /// Individual id in its run.
    pub id: Option<u64>,
    /// Generation it was born in.
    pub generation: Option<u32>,
    /// What made it (`builtin:scale_length`, `seed`, ...).
    pub operator: Option<String>,
    /// Its proxy fitness in the run.
    pub proxy_fitness: Option<f64>,
    /// Canonical hash of the design.
    pub hash: String,
    /// The design.
    pub xml: String,
}

impl DesignSpec {
    /// A design from a run's individual.
    pub fn from_individual(ind: &evolution::Individual, label: String, origin: Origin) -> Self {
        DesignSpec {
            label,
            origin,
            id: Some(ind.id),
            generation: Some(ind.generation),
            operator: Some(ind.operator.clone()),
            proxy_fitness: ind.fitness,
            hash: ind.xml_hash.clone(),
            xml: ind.xml.clone(),
        }
    }
}

/// One trained seed of one design.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeedRun {
    /// Training seed.
    pub seed: u64,
    /// Mean deterministic return of the final policy.
    pub return_mean: f64,
    /// Mean distance of the final policy (m).
    pub distance_mean: f64,
    /// Mean episode length of the final policy.
    pub length_mean: f64,
    /// Best evaluation return seen during training.
    pub best_return: f64,
    /// Evaluation episodes that became unstable.
    pub unstable: usize,
    /// Environment steps trained.
    pub steps: u64,
    /// Wall-clock seconds of the job.
    pub seconds: f64,
    /// Training environment steps per second.
    pub train_fps: f64,
    /// The training run's directory, relative to the evaluation's directory.
    pub dir: PathBuf,
    /// Whether an earlier identical job's result was reused.
    pub reused: bool,
}

/// A design's results over all seeds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesignResult {
    /// The design.
    pub design: DesignSpec,
    /// Per seed, in seed order.
    pub runs: Vec<SeedRun>,
    /// Mean over seeds of the final return.
    pub return_mean: f64,
    /// Standard deviation over seeds of the final return.
    pub return_std: f64,
    /// Mean over seeds of the final distance (m).
    pub distance_mean: f64,
    /// Standard deviation over seeds of the final distance (m).
    pub distance_std: f64,
    /// Mean episode length.
    pub length_mean: f64,
}

/// What `final.json` holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FinalReport {
    /// The task.
    pub task: TaskKind,
    /// The backend.
    pub backend: Backend,
    /// `FC` or `FTC`.
    pub controller: String,
    /// Training steps per seed.
    pub steps: u64,
    /// The settings used.
    pub config: FinalConfig,
    /// The PPO settings used.
    pub ppo: PpoConfig,
    /// Results per design: the top designs first (best first), then the seed designs.
    pub designs: Vec<DesignResult>,
    /// Wall-clock seconds of the whole evaluation (reused jobs cost nothing).
    pub seconds: f64,
    /// Jobs run at once.
    pub workers: usize,
}

impl FinalReport {
    /// The results of designs of one origin kind (`top` or `seed`).
    pub fn of(&self, seed: bool) -> impl Iterator<Item = &DesignResult> {
        self.designs
            .iter()
            .filter(move |d| matches!(d.design.origin, Origin::Seed) == seed)
    }

    /// The best seed design by mean distance (the paper's locomotion score).
    pub fn best_seed(&self) -> Option<&DesignResult> {
        self.of(true)
            .max_by(|a, b| a.distance_mean.total_cmp(&b.distance_mean))
    }

    /// The Markdown table: one row per design.
    pub fn markdown_table(&self) -> String {
        let mut t = Table::new(&[
            "design",
            "origin",
            "proxy fitness (m)",
            &format!("score: distance m ({})", self.controller),
            &format!("return ({})", self.controller),
            "episode length",
            "seeds",
        ]);
        for d in &self.designs {
            let origin = match &d.design.origin {
                Origin::Top { rank } => format!(
                    "top {rank} (gen {}, {})",
                    d.design.generation.unwrap_or(0),
                    d.design.operator.as_deref().unwrap_or("?")
                ),
                Origin::Seed => "seed design".into(),
                Origin::Given => "given".into(),
            };
            t.row(vec![
                format!("`{}`", d.design.label),
                origin,
                d.design
                    .proxy_fitness
                    .map_or("–".into(), |f| format!("{f:.3}")),
                pm(d.distance_mean, d.distance_std, 3),
                pm(d.return_mean, d.return_std, 1),
                format!("{:.0}", d.length_mean),
                d.runs.len().to_string(),
            ]);
        }
        t.render()
    }

    /// The whole `final.md`.
    pub fn markdown(&self) -> String {
        format!(
            "# Final evaluation ({controller}) — {task}\n\n\
             Each design is trained from scratch with PPO ({policy} policy) for {steps} environment \
             steps on each of {seeds} seeds ({first}..{last}); the final policy is evaluated with \
             deterministic actions over {eps} episodes. Mean ± std over seeds of the per-seed means. \
             Wall time {secs:.0} s with {workers} jobs at once.\n\n{table}",
            controller = self.controller,
            task = self.task,
            policy = self.config.policy,
            steps = self.steps,
            seeds = self.config.seeds,
            first = self.config.first_seed,
            last = self.config.first_seed + self.config.seeds as u64 - 1,
            eps = self.config.eval_episodes,
            secs = self.seconds,
            workers = self.workers,
            table = self.markdown_table(),
        )
    }
}

/// Receives progress of a final evaluation (from several threads).
pub trait FinalProgress: Send + Sync {
    /// The evaluation starts with `jobs` (design × seed) jobs.
    fn started(&self, _jobs: usize) {}
    /// One job finished.
    fn job_done(&self, _design: &str, _seed: u64, _run: &SeedRun) {}
}

/// Reports nothing.
impl FinalProgress for () {}

/// The designs `morphogen final` retrains for a run: its `cfg.top` best generated designs,
/// then (with `include_seeds`) its seed designs.
pub fn select_designs(run: &RunData, cfg: &FinalConfig) -> Result<Vec<DesignSpec>> {
    let mut designs = top_specs(run, cfg.top);
    if cfg.include_seeds {
        designs.extend(seed_specs(run));
    }
    if designs.is_empty() {
        return Err(ReportError::BadRun(format!(
            "{}: no accepted design to evaluate",
            run.dir.display()
        )));
    }
    Ok(designs)
}

/// The `k` best generated designs of a run as designs to retrain (labels `top<rank>-id<id>`).
pub fn top_specs(run: &RunData, k: usize) -> Vec<DesignSpec> {
    run.top_generated(k)
        .into_iter()
        .enumerate()
        .map(|(i, ind)| {
            DesignSpec::from_individual(
                ind,
                format!("top{}-id{}", i + 1, ind.id),
                Origin::Top { rank: i + 1 },
            )
        })
        .collect()
}

/// The seed designs of a run as designs to retrain (labels `seed-<name>`, unique).
pub fn seed_specs(run: &RunData) -> Vec<DesignSpec> {
    let mut out: Vec<DesignSpec> = Vec::new();
    for ind in run.seed_designs() {
        let mut label = format!("seed-{}", seed_name(ind));
        if out.iter().any(|d| d.label == label) {
            label = format!("{label}-id{}", ind.id);
        }
        out.push(DesignSpec::from_individual(ind, label, Origin::Seed));
    }
    out
}

/// `morphogen final DIR`: selects the designs of the run in `dir`, retrains them and writes
/// `final.json` / `final.md` (or `final_ftc.*`) into `dir`.
pub fn run_final(
    dir: &Path,
    cfg: &FinalConfig,
    progress: &dyn FinalProgress,
) -> Result<FinalReport> {
    let run = RunData::load(dir)?;
    let designs = select_designs(&run, cfg)?;
    let task = run.task()?;
    let backend = cfg.backend.unwrap_or(run.config.backend);
    let ppo = cfg
        .ppo
        .clone()
        .unwrap_or_else(|| run.config.fitness.ppo.clone());
    evaluate_designs(task, backend, &ppo, &designs, cfg, dir, progress)
}

/// Retrains `designs` on `task` over `cfg.seeds` seeds into `out/<stem>/` and writes
/// `out/<stem>.json` and `out/<stem>.md`.
pub fn evaluate_designs(
    task: TaskKind,
    backend: Backend,
    ppo: &PpoConfig,
    designs: &[DesignSpec],
    cfg: &FinalConfig,
    out: &Path,
    progress: &dyn FinalProgress,
) -> Result<FinalReport> {
    cfg.validate()?;
    ppo.validate()
        .map_err(|e| ReportError::Config(e.to_string()))?;
    let mut labels = std::collections::HashSet::new();
    for d in designs {
        if safe_name(&d.label) != d.label || !labels.insert(d.label.as_str()) {
            return Err(ReportError::Config(format!(
                "design label `{}` is not unique or not file-name safe",
                d.label
            )));
        }
    }
    // parse every design before any training starts
    let robots: Vec<RobotSetup> = designs
        .iter()
        .map(|d| {
            let model =
                mjcf::parse_str(&d.xml, ".", &d.label).map_err(|e| ReportError::Design {
                    design: d.label.clone(),
                    message: e.to_string(),
                })?;
            let mut robot = RobotSetup::new(task, Arc::new(model), backend);
            if let Some(h) = cfg.horizon {
                robot.options.horizon = h;
            }
            tasks::make(task, robot.model.clone(), backend, &robot.options).map_err(|e| {
                ReportError::Design {
                    design: d.label.clone(),
                    message: e.to_string(),
                }
            })?;
            Ok(robot)
        })
        .collect::<Result<_>>()?;
    let stem = cfg.stem();
    let root = out.join(stem);
    let jobs: Vec<(usize, u64)> = (0..designs.len())
        .flat_map(|d| (0..cfg.seeds as u64).map(move |s| (d, cfg.first_seed + s)))
        .collect();
    let workers = cfg.effective_workers().clamp(1, jobs.len().max(1));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads_per_job = (cores / workers).max(1);
    progress.started(jobs.len());
    let started = std::time::Instant::now();
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<SeedRun>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads_per_job)
                    .build();
                loop {
                    if failed.load(Ordering::SeqCst) {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&(d, seed)) = jobs.get(k) else {
                        return;
                    };
                    let design = &designs[d];
                    let rel = PathBuf::from(stem)
                        .join(&design.label)
                        .join(format!("seed{seed}"));
                    let job = || {
                        train_one(
                            &robots[d],
                            design,
                            seed,
                            ppo,
                            cfg,
                            &root.join(&design.label).join(format!("seed{seed}")),
                            &rel,
                        )
                    };
                    let r = match &pool {
                        Ok(pool) => pool.install(job),
                        Err(e) => Err(ReportError::Config(format!(
                            "cannot start a training thread pool: {e}"
                        ))),
                    };
                    match &r {
                        Ok(run) => progress.job_done(&design.label, seed, run),
                        Err(_) => failed.store(true, Ordering::SeqCst),
                    }
                    if let Ok(mut all) = results.lock() {
                        all[k] = Some(r);
                    }
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| ReportError::Config("a training thread panicked".into()))?;
    let mut per_design: Vec<Vec<SeedRun>> = vec![Vec::new(); designs.len()];
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Some(Ok(run)) => per_design[jobs[k].0].push(run),
            Some(Err(e)) => return Err(e),
            None => {
                if !failed.load(Ordering::SeqCst) {
                    return Err(ReportError::Config(format!("job {k} produced no result")));
                }
            }
        }
    }
    if failed.load(Ordering::SeqCst) {
        return Err(ReportError::Config("a training job failed".into()));
    }
    let designs: Vec<DesignResult> = designs
        .iter()
        .zip(per_design)
        .map(|(d, runs)| summarize(d.clone(), runs))
        .collect();
    let report = FinalReport {
        task,
        backend,
        controller: cfg.controller().to_string(),
        steps: cfg.budget(),
        config: cfg.clone(),
        ppo: ppo.clone(),
        designs,
        seconds: started.elapsed().as_secs_f64(),
        workers,
    };
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| ReportError::Config(format!("serialising the report: {e}")))?;
    write_file(&out.join(format!("{stem}.json")), json)?;
    write_file(&out.join(format!("{stem}.md")), report.markdown())?;
    Ok(report)
}

fn summarize(design: DesignSpec, runs: Vec<SeedRun>) -> DesignResult {
    let col = |f: fn(&SeedRun) -> f64| runs.iter().map(f).collect::<Vec<_>>();
    let (return_mean, return_std) = rl::evaluate::mean_std(&col(|r| r.return_mean));
    let (distance_mean, distance_std) = rl::evaluate::mean_std(&col(|r| r.distance_mean));
    let (length_mean, _) = rl::evaluate::mean_std(&col(|r| r.length_mean));
    DesignResult {
        design,
        runs,
        return_mean,
        return_std,
        distance_mean,
        distance_std,
        length_mean,
    }
}

/// Trains one design on one seed into `dir` (or reuses an identical earlier job there).
fn train_one(
    robot: &RobotSetup,
    design: &DesignSpec,
    seed: u64,
    ppo: &PpoConfig,
    cfg: &FinalConfig,
    dir: &Path,
    rel: &Path,
) -> Result<SeedRun> {
    let hash = mjcf::canonical_hash(&robot.model);
    let steps = cfg.budget();
    let eval_every = if cfg.eval_every > 0 {
        cfg.eval_every
    } else {
        (steps / 10).max(1)
    };
    let options = RunOptions {
        steps,
        seed,
        out: dir.to_path_buf(),
        eval_every,
        eval_episodes: cfg.eval_episodes,
        robot_hash: hash,
    };
    let summary_path = dir.join("summary.json");
    if let Some(summary) = reusable(&summary_path, &options, ppo, cfg.policy, robot) {
        return Ok(seed_run(&summary, seed, rel, true));
    }
    let started = std::time::Instant::now();
    let summary = rl::train_run(robot, Start::Fresh(cfg.policy), ppo, &options, &mut ()).map_err(
        |source| ReportError::Train {
            design: design.label.clone(),
            seed,
            source,
        },
    )?;
    let mut run = seed_run(&summary, seed, rel, false);
    run.seconds = started.elapsed().as_secs_f64();
    Ok(run)
}

/// An earlier run's summary, when it was made with exactly these settings.
fn reusable(
    path: &Path,
    options: &RunOptions,
    ppo: &PpoConfig,
    policy: PolicyKind,
    robot: &RobotSetup,
) -> Option<RunSummary> {
    let summary: RunSummary = serde_json::from_str(&read_to_string(path).ok()?).ok()?;
    let same = summary.options.steps == options.steps
        && summary.options.seed == options.seed
        && summary.options.eval_episodes == options.eval_episodes
        && summary.options.eval_every == options.eval_every
        && summary.options.robot_hash == options.robot_hash
        && summary.config == *ppo
        && summary.policy == policy
        && summary.task == robot.task.to_string()
        && path.with_file_name("latest").is_dir();
    same.then_some(summary)
}

fn seed_run(s: &RunSummary, seed: u64, rel: &Path, reused: bool) -> SeedRun {
    SeedRun {
        seed,
        return_mean: s.final_eval.return_mean,
        distance_mean: s.final_eval.distance_mean,
        length_mean: s.final_eval.length_mean,
        best_return: s.best_eval.return_mean,
        unstable: s.final_eval.unstable,
        steps: s.steps,
        seconds: if reused { 0.0 } else { s.seconds },
        train_fps: s.train_fps,
        dir: rel.to_path_buf(),
        reused,
    }
}
