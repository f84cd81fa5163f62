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
use evolution::{Engine, EvolutionConfig, setup};
use indicatif::ProgressBar;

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
    /// Number of islands.
    #[arg(long)]
    pub islands: Option<usize>,
    /// Individuals kept per island.
    #[arg(long)]
    pub island_size: Option<usize>,
    /// Generations after the seed generation (with --resume: continue up to this many).
    #[arg(long)]
    pub generations: Option<u32>,
    /// Offspring per island per generation.
    #[arg(long)]
    pub offspring: Option<usize>,
    /// PPO steps of stage-2 fine-tuning per child.
    #[arg(long)]
    pub finetune_steps: Option<u64>,
    /// PPO steps to train the base controller π0 on the seeds.
    #[arg(long)]
    pub pretrain_steps: Option<u64>,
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
    set!(
        operator => operator, islands => islands, island_size => island_size,
        generations => generations, offspring => offspring,
        finetune_steps => fitness.finetune_steps, pretrain_steps => fitness.pretrain_steps,
        stage1_threshold => fitness.stage1_threshold, seed => seed, backend => backend,
        workers => evaluation.workers, eval_timeout => evaluation.timeout_seconds,
    );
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
    c.validate()?;
    Ok(c)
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
    let worker_for = |dir: &Path| {
        let cfg = std::path::absolute(dir.join("config.json"))
            .unwrap_or_else(|_| dir.join("config.json"));
        Some((
            exe.clone(),
            vec![
                "evolve".to_string(),
                "--eval-worker".to_string(),
                cfg.display().to_string(),
            ],
        ))
    };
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
    let mut engine = if let Some(dir) = &args.resume {
        let (_, stored, _) = evolution::rundir::RunDir::open(dir)
            .with_context(|| format!("opening {}", dir.display()))?;
        let mut parts = setup::components(&stored, setup::evaluator(&stored, worker_for(dir))?)?;
        if stored.operator == OperatorKind::Llm {
            evolution::llm_operators::install(&stored, dir, &mut parts)?;
        }
        Engine::resume(dir, args.generations, parts)?
    } else {
        let config = config_from_args(&args)?;
        let out = args.out.clone().unwrap_or_else(|| {
            PathBuf::from("runs").join(format!(
                "{}-{}-seed{}",
                config.task, config.operator, config.seed
            ))
        });
        let mut parts = setup::components(&config, setup::evaluator(&config, worker_for(&out))?)?;
        if config.operator == OperatorKind::Llm {
            evolution::llm_operators::install(&config, &out, &mut parts)?;
        }
        Engine::create(config, &out, parts)?
    };
    let seeds = if engine.initialized() {
        Vec::new()
    } else {
        morphogen::assets::seeds(engine.config(), None)?
    };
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
