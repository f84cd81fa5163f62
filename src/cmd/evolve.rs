//! `morphogen evolve`: runs (or resumes) an evolution and prints where its results are (with
//! `--operator llm`, also the call log's request and token totals). All the work is in the
//! `evolution` crate; this file maps flags onto [`evolution::EvolutionConfig`], draws the
//! progress bar, and serves evaluation requests when the engine starts this binary as a worker
//! (`--eval-worker`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::Context;
use evolution::config::OperatorKind;
use evolution::progress::Progress;
use evolution::resume::{self, Requested};
use evolution::{Engine, EvolutionConfig, setup};
use indicatif::ProgressBar;

use super::evolution_args::wire;

/// Arguments of `morphogen evolve` (boxed: they are many, and the command enum stays small).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    inner: Box<EvolveArgs>,
}

impl Args {
    /// Whether this process is an evaluation worker (`--eval-worker`), not an engine.
    pub fn is_worker(&self) -> bool {
        self.inner.eval_worker.is_some()
    }
}

/// The flags of `morphogen evolve`.
#[derive(clap::Args)]
pub struct EvolveArgs {
    /// Task: hopper, ant, swimmer or gap (not needed with --resume).
    pub task: Option<tasks::TaskKind>,
    /// Variation operator: builtin (default), blind (NGE), rgs (random graph search) or llm.
    #[arg(long)]
    pub operator: Option<OperatorKind>,
    /// Population and fitness budget.
    #[command(flatten)]
    pub shape: super::evolution_args::ShapeArgs,
    /// Generations after the seed generation (with --resume: continue up to this many).
    #[arg(long)]
    pub generations: Option<u32>,
    /// Evaluation episodes of the stage-2 score.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Parents of a crossover child (k ≥ 2; default 2).
    #[arg(long)]
    pub crossover_parents: Option<usize>,
    /// Stage-1 threshold as a fraction of the parent's fitness.
    #[arg(long)]
    pub stage1_threshold: Option<f64>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run directory (default: runs/<task>-<operator>-seed<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory.
    #[arg(long, conflicts_with_all = ["task", "out", "config"])]
    pub resume: Option<PathBuf>,
    /// JSON config file (any subset of the fields of EvolutionConfig; flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Physics backend: articulated or rapier.
    #[arg(long)]
    pub backend: Option<physics::Backend>,
    /// Directory of seed designs (`*.xml`) replacing the built-in ones of the task.
    #[arg(long = "seeds", alias = "seeds-dir", value_name = "DIR")]
    pub seeds_dir: Option<PathBuf>,
    /// Ablation: start from the task's starting robot (assets/robots/<task>.xml) instead of
    /// the seed designs.
    #[arg(long)]
    pub no_seeds: bool,
    /// Ablation: scale every limb length and radius of the initial designs by a random factor
    /// in [1 - F, 1 + F] (the paper's perturbed seeds: 0.1).
    #[arg(long, value_name = "F")]
    pub seed_perturbation: Option<f64>,
    /// Ablation: no critic; children are made without guidance.
    #[arg(long)]
    pub no_critic: bool,
    /// Load π0 from this checkpoint directory instead of training it.
    #[arg(long)]
    pub pi0: Option<PathBuf>,
    /// Parallel evaluations (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Wall-clock budget of one evaluation in seconds.
    #[arg(long)]
    pub eval_timeout: Option<f64>,
    /// Evaluate in this process instead of killable worker processes.
    #[arg(long)]
    pub in_process: bool,
    /// Where worker processes run.
    #[command(flatten)]
    pub executor: super::executor_args::ExecutorArgs,
    /// The llm operator's server, model and prompts.
    #[command(flatten)]
    pub llm: super::llm_args::LlmArgs,
    /// End with the best design and its policy run in real MuJoCo beside our simulator
    /// (needs MORPHOGEN_PYTHON; written to mujoco_check.json, shown by `morphogen report`).
    #[arg(long)]
    pub verify_mujoco: bool,
    /// Episodes of the --verify-mujoco check on each simulator.
    #[arg(long, default_value_t = 10, requires = "verify_mujoco")]
    pub verify_episodes: usize,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Internal: serve one evaluation request on stdin/stdout with this run config.
    #[arg(long, hide = true, value_name = "CONFIG")]
    pub eval_worker: Option<PathBuf>,
}

/// A progress bar over evaluations, with the generation and best fitness in its message.
struct Bar {
    bar: ProgressBar,
    generation: Mutex<(u32, u32)>,
    best: Mutex<Option<f64>>,
}

impl Bar {
    fn new(quiet: bool) -> Bar {
        let bar = super::progress_bar(quiet, 0, super::EVALUATIONS_BAR);
        Bar {
            bar,
            generation: Mutex::new((0, 0)),
            best: Mutex::new(None),
        }
    }

    fn refresh(&self) {
        let (g, of) = self.generation.lock().map(|g| *g).unwrap_or((0, 0));
        let best = self
            .best
            .lock()
            .ok()
            .and_then(|b| *b)
            .map_or("–".to_string(), |b| format!("{b:.3}"));
        self.bar
            .set_message(format!("generation {g}/{of} · best {best}"));
    }
}

impl Progress for Bar {
    fn phase(&self, message: &str) {
        self.bar.set_message(message.to_string());
        self.bar.tick();
    }
    fn generation_started(&self, generation: u32, of: u32, evaluations: usize) {
        if let Ok(mut g) = self.generation.lock() {
            *g = (generation, of);
        }
        self.bar.set_length(evaluations as u64);
        self.bar.set_position(0);
        self.refresh();
    }
    fn evaluation_done(&self) {
        self.bar.inc(1);
    }
    fn generation_done(&self, _generation: u32, best: Option<f64>) {
        if let Ok(mut b) = self.best.lock() {
            *b = best;
        }
        self.refresh();
    }
}

fn config_from_args(args: &EvolveArgs) -> anyhow::Result<EvolutionConfig> {
    let mut c = match &args.config {
        Some(p) => EvolutionConfig::from_file(p)?,
        None => EvolutionConfig::default(),
    };
    if let Some(t) = args.task {
        c.task = t.into();
    } else if args.config.is_none() {
        anyhow::bail!("give a TASK (hopper, ant, swimmer or gap), --config FILE, or --resume DIR");
    }
    macro_rules! set {
        ($($flag:ident => $($field:ident).+),* $(,)?) => {
            $(if let Some(v) = args.$flag.clone() { c.$($field).+ = v; })*
        };
    }
    args.shape.apply(&mut c);
    set!(
        operator => operator, generations => generations, episodes => fitness.episodes,
        stage1_threshold => fitness.stage1_threshold, seed => seed, backend => backend,
        workers => evaluation.workers, eval_timeout => evaluation.timeout_seconds,
        crossover_parents => crossover_parents, seed_perturbation => seed_perturbation,
    );
    if args.no_seeds {
        c.seed_designs = false;
    }
    if args.no_critic {
        c.critic = false;
    }
    if let Some(d) = &args.seeds_dir {
        c.seeds_dir = Some(d.clone());
    }
    if let Some(p) = &args.pi0 {
        c.fitness.pi0 = Some(std::path::absolute(p).unwrap_or_else(|_| p.clone()));
    }
    if args.in_process {
        c.evaluation.subprocess = false;
    }
    args.llm.apply(&mut c.llm);
    args.executor.apply(&mut c.evaluation);
    c.validate()?;
    Ok(c)
}

/// The settings the flags of a `--resume` ask for (`--generations` aside: it may always be
/// raised), as dotted paths into the configuration.
fn resume_requests(args: &EvolveArgs) -> Vec<Requested> {
    let mut r = Vec::new();
    macro_rules! req {
        ($($flag:ident $name:literal => $path:literal),* $(,)?) => {
            $(if let Some(v) = &args.$flag { r.push(Requested::new($name, $path, v)); })*
        };
    }
    r.extend(args.shape.requests());
    req!(
        operator "--operator" => "operator", stage1_threshold "--stage1-threshold" => "fitness.stage1_threshold",
        seed "--seed" => "seed", backend "--backend" => "backend",
        seeds_dir "--seeds-dir" => "seeds_dir", workers "--workers" => "evaluation.workers",
        eval_timeout "--eval-timeout" => "evaluation.timeout_seconds",
        crossover_parents "--crossover-parents" => "crossover_parents",
        seed_perturbation "--seed-perturbation" => "seed_perturbation",
    );
    if args.no_seeds {
        r.push(Requested::new("--no-seeds", "seed_designs", false));
    }
    if args.no_critic {
        r.push(Requested::new("--no-critic", "critic", false));
    }
    if let Some(p) = &args.pi0 {
        let abs = std::path::absolute(p).unwrap_or_else(|_| p.clone());
        r.push(Requested::new("--pi0", "fitness.pi0", abs));
    }
    if args.in_process {
        r.push(Requested::new(
            "--in-process",
            "evaluation.subprocess",
            false,
        ));
    }
    r.extend(args.llm.resume_requests());
    r.extend(args.executor.requests());
    r
}

/// The configuration a `--resume` continues with: the stored one with the flags' settings
/// applied (only those `evolution::resume::RESUMABLE` lists may differ; anything else that
/// differs is refused, naming the flag). The changes are written to the run directory
/// (`config.json` and `config_history.jsonl`).
fn resume_config(dir: &Path, args: &EvolveArgs) -> anyhow::Result<EvolutionConfig> {
    let (run, stored, state) = evolution::rundir::RunDir::open(dir)
        .with_context(|| format!("opening {}", dir.display()))?;
    let generation = state.map_or(0, |s| s.generation);
    let (config, changes) = resume::apply(
        &stored,
        &resume_requests(args),
        resume::RESUMABLE,
        generation,
    )?;
    run.record_config_changes(&config, &changes)?;
    for c in &changes {
        eprintln!(
            "resume: {} changes {} from {} to {} (recorded in {})",
            c.flag,
            c.path,
            c.from,
            c.to,
            run.config_history_path().display()
        );
    }
    Ok(config)
}

/// Serves one worker request (the engine's subprocess evaluator starts us like this).
fn serve_worker(config_path: &Path) -> anyhow::Result<ExitCode> {
    let config = EvolutionConfig::from_file(config_path)?;
    let evaluator = setup::rl_evaluator(&config)?;
    evolution::evaluate::worker::serve(
        &evaluator,
        std::io::stdin().lock(),
        std::io::stdout().lock(),
    )
    .context("evaluation worker")?;
    Ok(ExitCode::SUCCESS)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let args = *args.inner;
    if let Some(cfg) = &args.eval_worker {
        return serve_worker(cfg);
    }
    let exe =
        std::env::current_exe().context("locating the morphogen binary for evaluation workers")?;
    // fail before a long run, not after it
    let mujoco_python = if args.verify_mujoco {
        if args.verify_episodes == 0 {
            anyhow::bail!("--verify-episodes must be at least 1");
        }
        Some(super::replay_mujoco::mujoco_python()?)
    } else {
        None
    };
    let bar = Bar::new(args.quiet);
    let (mut engine, executor, llm) = if let Some(dir) = &args.resume {
        let stored = resume_config(dir, &args)?;
        let w = wire(&stored, dir, &exe)?;
        (
            Engine::resume(dir, args.generations, w.parts)?,
            w.executor,
            w.llm,
        )
    } else {
        let config = config_from_args(&args)?;
        let out = args.out.clone().unwrap_or_else(|| {
            PathBuf::from("runs").join(format!(
                "{}-{}-seed{}",
                config.task, config.operator, config.seed
            ))
        });
        let w = wire(&config, &out, &exe)?;
        (Engine::create(config, &out, w.parts)?, w.executor, w.llm)
    };
    // the directory is this run's now: what an earlier engine of it left running goes first
    let stale = executor
        .cancel_stale()
        .map_err(|e| anyhow::anyhow!("cancelling the run's stale jobs: {e}"))?;
    if !stale.is_empty() {
        eprintln!(
            "cancelled {} job(s) an earlier engine of this run left running: {}",
            stale.len(),
            stale.join(", ")
        );
    }
    let seeds = if engine.initialized() {
        Vec::new()
    } else {
        let config = engine.config();
        let seeds = if config.seed_designs {
            morphogen::assets::seeds(config, None)?
        } else {
            Vec::new()
        };
        evolution::seeds::initial_designs(config, seeds)?
    };
    if let Some(handle) = &llm {
        preflight(handle, &engine, &seeds, args.quiet)?;
    }
    let started = std::time::Instant::now();
    let state = engine.run(&seeds, &bar)?.clone();
    bar.bar.finish_and_clear();
    let dir = engine.dir().root().display().to_string();
    let records = engine.dir().read_individuals()?;
    let seed_best = records
        .iter()
        .filter(|i| i.generation == 0)
        .filter_map(|i| i.fitness)
        .fold(f64::NEG_INFINITY, f64::max);
    let rejected = records.iter().filter(|i| !i.accepted()).count();
    println!(
        "evolved {} for {} generations on {} islands in {:.0} s: {} candidates ({} rejected), {} evaluations",
        engine.config().task,
        state.generation,
        engine.config().islands,
        started.elapsed().as_secs_f64(),
        records.len(),
        rejected,
        state.evaluations
    );
    if let Some(best) = &state.best {
        println!(
            "best design: individual {} (generation {}, island {}, {}) fitness {:.3} m; best seed design {:.3} m",
            best.id,
            best.generation,
            best.island,
            best.origin,
            best.fitness.unwrap_or(f64::NAN),
            seed_best
        );
    }
    if engine.config().operator == OperatorKind::Llm {
        // totals over the whole log, so a resumed run counts the calls made before the resume
        let log = engine.dir().root().join("llm_calls.jsonl");
        let t = llm::CallLog::open(&log)
            .with_context(|| format!("reading the LLM call log {}", log.display()))?
            .totals();
        println!(
            "LLM: {} calls, {} HTTP attempts ({} failed), {} prompt + {} completion tokens ({} reasoning); every call in {dir}/llm_calls.jsonl",
            t.calls,
            t.attempts,
            t.failed_attempts,
            t.prompt_tokens,
            t.completion_tokens,
            t.reasoning_tokens
        );
    }
    if let (Some(python), Some(best)) = (&mujoco_python, &state.best) {
        let check = verify_in_mujoco(&engine, best, args.verify_episodes, python)?;
        let r = &check.replay;
        println!(
            "best design in MuJoCo ({} episodes): return {:.1} vs ours {:.1} ({:.1} %), distance {:.3} m vs ours {:.3} m; {dir}/{}",
            r.episodes,
            r.mujoco.return_mean,
            r.ours.return_mean,
            100.0 * r.return_ratio,
            r.mujoco.distance_mean,
            r.ours.distance_mean,
            rl::mujoco::CHECK_FILE
        );
    }
    println!("results in {dir}/: best.xml, individuals.jsonl, generations.csv, best/, policies/");
    println!(
        "continue with: morphogen evolve --resume {dir} --generations {}",
        state.generation + 5
    );
    Ok(ExitCode::SUCCESS)
}

/// Checks the LLM server, key, model and context with the run's largest prompt (a crossover
/// of its largest design) before any training, so a broken setup stops the run in seconds
/// with one line naming the cause and the fix.
fn preflight(
    handle: &evolution::llm_operators::LlmHandle,
    engine: &Engine,
    seeds: &[evolution::SeedDesign],
    quiet: bool,
) -> anyhow::Result<()> {
    let designs: Vec<String> = match engine.state() {
        Some(state) => state.population.members().map(|m| m.xml.clone()).collect(),
        None => seeds.iter().map(|s| s.xml.clone()).collect(),
    };
    let parents = engine.config().crossover_parents;
    let ok = handle
        .preflight(&designs, parents)
        .map_err(|e| anyhow::anyhow!("LLM pre-flight: {e}"))?;
    if !quiet {
        let c = handle.client.config();
        eprintln!(
            "LLM pre-flight: model {:?} at {} answers (context {}, largest prompt {} tokens) in {:.1} s",
            c.model,
            c.base_url,
            ok.context
                .map_or("not listed".to_string(), |n| format!("{n} tokens")),
            ok.prompt_tokens.map_or("?".to_string(), |n| n.to_string()),
            ok.seconds
        );
    }
    Ok(())
}

/// Runs the best design's policy in MuJoCo and in our simulator (the run's task, backend and
/// horizon) and writes the comparison to the run directory.
fn verify_in_mujoco(
    engine: &Engine,
    best: &evolution::Individual,
    episodes: usize,
    python: &Path,
) -> anyhow::Result<rl::mujoco::MujocoCheck> {
    let config = engine.config();
    let rel = best
        .policy
        .as_ref()
        .with_context(|| format!("the best design (individual {}) has no policy", best.id))?;
    let ckpt_dir = engine.dir().abs(rel);
    let ckpt = rl::Checkpoint::load(&ckpt_dir)
        .with_context(|| format!("loading the best design's policy {}", ckpt_dir.display()))?;
    let model = evolution::codec::parse(&best.xml)
        .map_err(|e| anyhow::anyhow!("the best design does not parse: {e}"))?;
    let factory = evolution::setup::task_factory(config)?;
    let robot = rl::RobotSetup::new(factory, std::sync::Arc::new(model));
    let spec = robot.tasks(1)?.remove(0).spec().clone();
    let policy = ckpt.policy_for(&spec, &best.xml_hash)?;
    let replay = rl::mujoco::replay_mujoco(&policy, &robot, episodes, config.seed, python)
        .context("running the best design in MuJoCo")?;
    let check = rl::mujoco::MujocoCheck {
        individual: best.id,
        fitness: best.fitness,
        replay,
    };
    let path = engine.dir().root().join(rl::mujoco::CHECK_FILE);
    evolution::rundir::write_atomic(&path, &serde_json::to_vec_pretty(&check)?)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(check)
}
