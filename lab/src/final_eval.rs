//! Final evaluation (paper §5.1, Table 1): retrain chosen designs from scratch over several
//! seeds under one budget — the fine-tuned controller "FC" (0.3 M steps) or the fully trained
//! controller "FTC" (a converged budget) — and report mean ± std over seeds of the final
//! policies' deterministic return and distance. The results go to the evaluation's own
//! directory (for a run `R`, by default `R-final/`), never into the run directory:
//!
//! ```text
//! OUT/final.json              report::finals::FinalReport (FC); final_ftc.json for --full
//! OUT/final.md                the Markdown table
//! OUT/final/<design>/seed<k>/ one training run (an rl::run::TrainDir: metrics.csv, curve.png,
//!                             latest/, best/, summary.json)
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

use evolution::RunData;
use evolution::evaluate::executor::{Executor, Job, JobError, run_batch};
use evolution::evaluate::process::WorkerCommand;
use evolution::rundir::{safe_name, seed_name};
use physics::Backend;
use report::error::write_file;
use report::finals::{DesignOrigin, DesignResult, DesignSpec, FinalConfig, FinalReport, SeedRun};
use rl::run::TrainDir;
use rl::{PolicyKind, PpoConfig, RobotSetup, RunOptions, RunSummary, Start};
use tasks::{BuiltinTask, TaskFactory, TaskKind};

use crate::error::{LabError, Result};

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
        return Err(LabError::BadRun(format!(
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
                DesignOrigin::Top { rank: i + 1 },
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
        out.push(DesignSpec::from_individual(ind, label, DesignOrigin::Seed));
    }
    out
}

/// What designs are retrained with: the task factory (which task, backend and horizon), the
/// backend to record, and the PPO settings.
#[derive(Clone)]
pub struct Training {
    /// Builds the task every design is trained and evaluated on.
    pub tasks: Arc<dyn TaskFactory>,
    /// The simulator backend, recorded in the report (`None`: the factory's own business).
    pub backend: Option<Backend>,
    /// PPO settings.
    pub ppo: PpoConfig,
}

impl Training {
    /// The training of a final evaluation of the run `run` on its built-in task: `cfg.backend`
    /// or the run's, `cfg.horizon` or the task's, `cfg.ppo` or the run's. A run of a custom
    /// task is an error (its program supplies the factory: see [`evaluate_designs`]).
    pub fn for_run(run: &RunData, cfg: &FinalConfig) -> Result<Training> {
        let Some(kind) = run.config.task.kind() else {
            return Err(LabError::BadRun(format!(
                "{}: the run's task `{}` is not a built-in task; retrain its designs with \
                 lab::final_eval::evaluate_designs and the task's own TaskFactory",
                run.dir.display(),
                run.config.task
            )));
        };
        let backend = cfg.backend.unwrap_or(run.config.backend);
        let mut task = BuiltinTask::new(kind, backend);
        if let Some(h) = cfg.horizon {
            task = task.with_horizon(h);
        }
        Ok(Training {
            tasks: Arc::new(task),
            backend: Some(backend),
            ppo: cfg
                .ppo
                .clone()
                .unwrap_or_else(|| run.config.fitness.ppo.clone()),
        })
    }
}

/// `morphogen final RUN --out OUT`: selects the designs of the run in `run_dir`, retrains them
/// and writes `final.json` / `final.md` (or `final_ftc.*`) and the training runs into `out`
/// (which must not be inside the run directory: a run directory is only ever written by its
/// run).
pub fn run_final(
    run_dir: &Path,
    cfg: &FinalConfig,
    out: &Path,
    progress: &dyn FinalProgress,
) -> Result<FinalReport> {
    run_final_on(run_dir, cfg, out, progress, &Runner::Threads)
}

/// [`run_final`] with the training jobs run by `runner`.
pub fn run_final_on(
    run_dir: &Path,
    cfg: &FinalConfig,
    out: &Path,
    progress: &dyn FinalProgress,
    runner: &Runner,
) -> Result<FinalReport> {
    let run = RunData::load(run_dir)?;
    outside_run(run_dir, out)?;
    let designs = select_designs(&run, cfg)?;
    let training = Training::for_run(&run, cfg)?;
    evaluate_designs_on(&training, &designs, cfg, out, progress, runner)
}

/// Refuses an output directory inside the run directory `run`.
pub fn outside_run(run: &Path, out: &Path) -> Result<()> {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    if abs(out).starts_with(abs(run)) {
        return Err(LabError::Config(format!(
            "the output directory {} is inside the run directory {}; only the run itself writes \
             there (the default is {})",
            out.display(),
            run.display(),
            evolution::rundir::beside(run, "final").display()
        )));
    }
    Ok(())
}

/// Retrains `designs` over `cfg.seeds` seeds into `out/<stem>/` and writes `out/<stem>.json`
/// and `out/<stem>.md`, training in this process's threads. Every design is built on the
/// training's task first, so a design the task cannot run is reported before any training
/// starts.
pub fn evaluate_designs(
    training: &Training,
    designs: &[DesignSpec],
    cfg: &FinalConfig,
    out: &Path,
    progress: &dyn FinalProgress,
) -> Result<FinalReport> {
    evaluate_designs_on(training, designs, cfg, out, progress, &Runner::Threads)
}

/// [`evaluate_designs`] with the training jobs run by `runner`.
pub fn evaluate_designs_on(
    training: &Training,
    designs: &[DesignSpec],
    cfg: &FinalConfig,
    out: &Path,
    progress: &dyn FinalProgress,
    runner: &Runner,
) -> Result<FinalReport> {
    cfg.validate()?;
    let ppo = &training.ppo;
    ppo.validate()
        .map_err(|e| LabError::Config(e.to_string()))?;
    let mut labels = std::collections::HashSet::new();
    for d in designs {
        if safe_name(&d.label) != d.label || !labels.insert(d.label.as_str()) {
            return Err(LabError::Config(format!(
                "design label `{}` is not unique or not file-name safe",
                d.label
            )));
        }
    }
    // parse every design and build its task before any training starts
    let robots: Vec<RobotSetup> = designs
        .iter()
        .map(|d| {
            let design_err = |message: String| LabError::Design {
                design: d.label.clone(),
                message,
            };
            let model =
                mjcf::parse_str(&d.xml, ".", &d.label).map_err(|e| design_err(e.to_string()))?;
            let robot = RobotSetup::new(Arc::clone(&training.tasks), Arc::new(model));
            robot.tasks(1).map_err(|e| design_err(e.to_string()))?;
            Ok(robot)
        })
        .collect::<Result<_>>()?;
    let stem = cfg.stem();
    let root = out.join(stem);
    let jobs: Vec<(usize, u64)> = (0..designs.len())
        .flat_map(|d| (0..cfg.seeds as u64).map(move |s| (d, cfg.first_seed + s)))
        .collect();
    let workers = cfg.effective_workers().clamp(1, jobs.len().max(1));
    progress.started(jobs.len());
    let started = std::time::Instant::now();
    let batch = Batch {
        designs,
        jobs: &jobs,
        cfg,
        ppo,
        root: &root,
        progress,
    };
    let (results, failed) = match runner {
        Runner::Threads => batch.in_threads(&robots, workers),
        Runner::Workers(w) => batch.on_workers(training, w)?,
    };
    let mut per_design: Vec<Vec<SeedRun>> = vec![Vec::new(); designs.len()];
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Some(Ok(run)) => per_design[jobs[k].0].push(run),
            Some(Err(e)) => return Err(e),
            None => {
                if !failed {
                    return Err(LabError::Config(format!("job {k} produced no result")));
                }
            }
        }
    }
    if failed {
        return Err(LabError::Config("a training job failed".into()));
    }
    let designs: Vec<DesignResult> = designs
        .iter()
        .zip(per_design)
        .map(|(d, runs)| summarize(d.clone(), runs))
        .collect();
    let report = FinalReport {
        task: training.tasks.id(),
        backend: training.backend,
        controller: cfg.controller().to_string(),
        steps: cfg.budget(),
        config: cfg.clone(),
        ppo: ppo.clone(),
        designs,
        seconds: started.elapsed().as_secs_f64(),
        workers,
    };
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| LabError::Config(format!("serialising the report: {e}")))?;
    write_file(&out.join(format!("{stem}.json")), json)?;
    write_file(&out.join(format!("{stem}.md")), report.markdown())?;
    Ok(report)
}

/// Where the (design × seed) training jobs of a final evaluation run.
#[derive(Debug, Clone, Default)]
pub enum Runner {
    /// In this process, `workers` threads at a time, each with its own thread pool.
    #[default]
    Threads,
    /// As worker processes through an executor (local child processes, Slurm jobs): only for
    /// a built-in task (a worker rebuilds it from the task kind, backend and
    /// [`FinalConfig::horizon`]).
    Workers(TrainWorkers),
}

/// Training jobs as worker processes: `worker` serves one [`TrainJob`] on stdin
/// ([`serve_training`]; the binary's `morphogen train-worker`), `executor` runs it.
#[derive(Debug, Clone)]
pub struct TrainWorkers {
    /// Where the workers run.
    pub executor: Arc<dyn Executor>,
    /// The worker command.
    pub worker: WorkerCommand,
}

/// One training job of a final evaluation as a worker request: a design trained on one seed
/// into `dir`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainJob {
    /// The built-in task the design is trained on.
    pub task: TaskKind,
    /// The simulator backend.
    pub backend: Backend,
    /// The design.
    pub design: DesignSpec,
    /// The training seed.
    pub seed: u64,
    /// PPO settings.
    pub ppo: PpoConfig,
    /// The final evaluation's settings (budget, policy, evaluation episodes, horizon).
    pub cfg: FinalConfig,
    /// The training run's directory.
    pub dir: PathBuf,
    /// The same, relative to the evaluation's output directory (recorded in the report).
    pub rel: PathBuf,
}

/// A worker's answer to a [`TrainJob`]: the seed's result, or why training failed.
pub type TrainAnswer = std::result::Result<SeedRun, String>;

/// Serves one [`TrainJob`]: reads it from `input`, trains, writes a [`TrainAnswer`] to
/// `output`. Errors only when the request cannot be read or the answer not written.
pub fn serve_training(input: impl std::io::Read, mut output: impl std::io::Write) -> Result<()> {
    let job: TrainJob = serde_json::from_reader(input)
        .map_err(|e| LabError::Config(format!("training worker request: {e}")))?;
    let answer: TrainAnswer = train_job(&job).map_err(|e| e.to_string());
    serde_json::to_writer(&mut output, &answer)
        .map_err(|e| LabError::Config(format!("training worker answer: {e}")))?;
    output
        .flush()
        .map_err(|e| LabError::Config(format!("training worker answer: {e}")))
}

/// Runs a [`TrainJob`] in this process.
fn train_job(job: &TrainJob) -> Result<SeedRun> {
    let mut task = BuiltinTask::new(job.task, job.backend);
    if let Some(h) = job.cfg.horizon {
        task = task.with_horizon(h);
    }
    let model =
        mjcf::parse_str(&job.design.xml, ".", &job.design.label).map_err(|e| LabError::Design {
            design: job.design.label.clone(),
            message: e.to_string(),
        })?;
    let robot = RobotSetup::new(Arc::new(task), Arc::new(model));
    train_one(
        &robot,
        &job.design,
        job.seed,
        &job.ppo,
        &job.cfg,
        &job.dir,
        &job.rel,
    )
}

/// The (design × seed) jobs of one final evaluation and where their results go.
struct Batch<'a> {
    designs: &'a [DesignSpec],
    jobs: &'a [(usize, u64)],
    cfg: &'a FinalConfig,
    ppo: &'a PpoConfig,
    root: &'a Path,
    progress: &'a dyn FinalProgress,
}

/// Each job's result (`None`: not run because another failed) and whether any failed.
type BatchResults = (Vec<Option<Result<SeedRun>>>, bool);

impl Batch<'_> {
    /// Job `k`'s design, seed, directory and directory relative to the output.
    fn job(&self, k: usize) -> (&DesignSpec, u64, PathBuf, PathBuf) {
        let (d, seed) = self.jobs[k];
        let design = &self.designs[d];
        let rel = PathBuf::from(self.cfg.stem())
            .join(&design.label)
            .join(format!("seed{seed}"));
        let dir = self.root.join(&design.label).join(format!("seed{seed}"));
        (design, seed, dir, rel)
    }

    /// `workers` threads at a time, each on its own pool of cores ÷ workers threads; stops
    /// taking jobs after the first failure.
    fn in_threads(&self, robots: &[RobotSetup], workers: usize) -> BatchResults {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads_per_job = (cores / workers).max(1);
        let next = AtomicUsize::new(0);
        let failed = AtomicBool::new(false);
        let results: Mutex<Vec<Option<Result<SeedRun>>>> =
            Mutex::new((0..self.jobs.len()).map(|_| None).collect());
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
                        if k >= self.jobs.len() {
                            return;
                        }
                        let (design, seed, dir, rel) = self.job(k);
                        let robot = &robots[self.jobs[k].0];
                        let job = || train_one(robot, design, seed, self.ppo, self.cfg, &dir, &rel);
                        let r = match &pool {
                            Ok(pool) => pool.install(job),
                            Err(e) => Err(LabError::Config(format!(
                                "cannot start a training thread pool: {e}"
                            ))),
                        };
                        match &r {
                            Ok(run) => self.progress.job_done(&design.label, seed, run),
                            Err(_) => failed.store(true, Ordering::SeqCst),
                        }
                        if let Ok(mut all) = results.lock() {
                            all[k] = Some(r);
                        }
                    }
                });
            }
        });
        let failed = failed.load(Ordering::SeqCst);
        let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
        (results, failed)
    }

    /// Every job as a worker process through the executor, `cfg.workers` at once (0: the
    /// executor's default); a job that fails fails the evaluation once all have ended.
    fn on_workers(&self, training: &Training, w: &TrainWorkers) -> Result<BatchResults> {
        let id = training.tasks.id();
        let (Some(task), Some(backend)) = (id.kind(), training.backend) else {
            return Err(LabError::Config(format!(
                "training jobs in worker processes need a built-in task and its backend; `{id}` \
                 trains in this process only"
            )));
        };
        let jobs: Vec<Job<'_>> = (0..self.jobs.len())
            .map(|k| {
                let (design, seed, dir, rel) = self.job(k);
                let request = TrainJob {
                    task,
                    backend,
                    design: design.clone(),
                    seed,
                    ppo: self.ppo.clone(),
                    cfg: self.cfg.clone(),
                    dir,
                    rel,
                };
                let input = serde_json::to_string(&request)
                    .map_err(|e| LabError::Config(format!("encoding a training job: {e}")))?;
                Ok(Job {
                    name: format!("{}-{}-seed{seed}", self.cfg.stem(), design.label),
                    input,
                    worker: &w.worker,
                    timeout: None,
                })
            })
            .collect::<Result<_>>()?;
        let done = |k: usize, answer: &std::result::Result<String, JobError>| {
            if let Ok(Ok(run)) = decode_training(answer.clone()) {
                let (design, seed, _, _) = self.job(k);
                self.progress.job_done(&design.label, seed, &run);
            }
        };
        let answers = run_batch(w.executor.as_ref(), &jobs, self.cfg.workers, &done);
        let results: Vec<Option<Result<SeedRun>>> = answers
            .into_iter()
            .enumerate()
            .map(|(k, a)| {
                let (design, seed, _, _) = self.job(k);
                Some(decode_training(a).and_then(|r| {
                    r.map_err(|message| LabError::Design {
                        design: design.label.clone(),
                        message: format!("seed {seed}: {message}"),
                    })
                }))
            })
            .collect();
        let failed = results.iter().any(|r| matches!(r, Some(Err(_))));
        Ok((results, failed))
    }
}

/// A worker's answer to a training job.
fn decode_training(answer: std::result::Result<String, JobError>) -> Result<TrainAnswer> {
    let text = answer.map_err(|e| LabError::Config(format!("training job: {e}")))?;
    serde_json::from_str(&text)
        .map_err(|e| LabError::Config(format!("training worker answer is not valid: {e}")))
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
    if let Some(summary) = reusable(dir, &options, ppo, cfg.policy, robot) {
        return Ok(seed_run(&summary, seed, rel, true));
    }
    let started = std::time::Instant::now();
    let summary = rl::train_run(robot, Start::Fresh(cfg.policy), ppo, &options, &mut ()).map_err(
        |source| LabError::Train {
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
    dir: &Path,
    options: &RunOptions,
    ppo: &PpoConfig,
    policy: PolicyKind,
    robot: &RobotSetup,
) -> Option<RunSummary> {
    let summary = TrainDir::new(dir).read_summary().ok()?;
    let same = summary.options.steps == options.steps
        && summary.options.seed == options.seed
        && summary.options.eval_episodes == options.eval_episodes
        && summary.options.eval_every == options.eval_every
        && summary.options.robot_hash == options.robot_hash
        && summary.config == *ppo
        && summary.policy == policy
        && summary.task == robot.task()
        && TrainDir::new(dir).latest().is_dir();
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
