//! `morphogen experiment TASK`: runs each operator with the same evaluation budget, run seed,
//! seed designs and π0, retrains each run's top designs and the seed designs from scratch,
//! and writes `results.md` (Table-1-style comparison, improvement over the seed designs,
//! diversity of each operator's top 5). All the work is in [`lab::experiment`]; this file
//! maps flags onto [`lab::ExperimentConfig`] and wires the evolution engine's built-in
//! components with evaluation in worker processes (this binary's `evolve --eval-worker`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::Context;
use evolution::config::{ExecutorKind, OperatorKind};
use evolution::progress::Progress;
use evolution::{EvolutionConfig, setup};
use indicatif::ProgressBar;
use lab::ExperimentConfig;
use lab::experiment::ExperimentProgress;
use lab::final_eval::FinalProgress;
use tasks::TaskKind;

use super::final_eval::{Bar as FinalBar, read_ppo};

/// Arguments of `morphogen experiment`.
#[derive(clap::Args)]
pub struct Args {
    /// Task: hopper, ant, swimmer or gap.
    pub task: TaskKind,
    /// Operators to compare, comma-separated: builtin, blind, rgs, llm.
    #[arg(long, value_delimiter = ',', default_value = "builtin,blind,rgs")]
    pub operators: Vec<OperatorKind>,
    /// Offspring evaluations per operator (seed generation excluded).
    #[arg(long, default_value_t = ExperimentConfig::default().budget)]
    pub budget: u64,
    /// Run seed (the same for every operator).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (default: experiments/<task>-seed<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Evolution config as JSON (any subset of EvolutionConfig's fields; flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Population and fitness budget.
    #[command(flatten)]
    pub shape: super::evolution_args::ShapeArgs,
    /// Directory of seed designs (`*.xml`) replacing the built-in ones of the task (`evolve`
    /// calls it `--seeds`; here `--seeds` is the number of training seeds).
    #[arg(long = "seeds-dir", value_name = "DIR")]
    pub seeds_dir: Option<PathBuf>,
    /// Top designs per operator to retrain.
    #[arg(long, default_value_t = 3)]
    pub top: usize,
    /// Training seeds per design in the final evaluation.
    #[arg(long, default_value_t = 6)]
    pub seeds: usize,
    /// Environment steps per seed (FC budget).
    #[arg(long, default_value_t = 300_000)]
    pub steps: u64,
    /// Use the FTC budget (--full-steps) in the final evaluation.
    #[arg(long)]
    pub full: bool,
    /// Environment steps per seed of the FTC budget.
    #[arg(long, default_value_t = 2_000_000)]
    pub full_steps: u64,
    /// Policy trained from scratch in the final evaluation: mlp or graph.
    #[arg(long, default_value = "mlp")]
    pub policy: rl::PolicyKind,
    /// PPO configuration of the final evaluation as JSON (default: the evolution's).
    #[arg(long)]
    pub ppo_config: Option<PathBuf>,
    /// Deterministic evaluation episodes per final policy.
    #[arg(long, default_value_t = 10)]
    pub eval_episodes: usize,
    /// The llm operator's server, model and prompts.
    #[command(flatten)]
    pub llm: super::llm_args::LlmArgs,
    /// Parallel evaluations / training jobs (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Where worker processes run.
    #[command(flatten)]
    pub executor: super::executor_args::ExecutorArgs,
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Progress: a line per phase, a bar over evaluations, a bar over trainings.
struct Bars {
    quiet: bool,
    evolution: EvoBar,
    trainings: FinalBar,
}

struct EvoBar {
    bar: ProgressBar,
    generation: Mutex<u32>,
}

impl Progress for EvoBar {
    fn phase(&self, message: &str) {
        self.bar.set_message(message.to_string());
    }
    fn generation_started(&self, generation: u32, _of: u32, evaluations: usize) {
        if let Ok(mut g) = self.generation.lock() {
            *g = generation;
        }
        self.bar.set_length(evaluations as u64);
        self.bar.set_position(0);
        self.bar.set_message(format!("generation {generation}"));
    }
    fn evaluation_done(&self) {
        self.bar.inc(1);
    }
    fn generation_done(&self, generation: u32, best: Option<f64>) {
        self.bar.set_message(format!(
            "generation {generation} done · best {}",
            best.map_or("–".into(), |b| format!("{b:.3}"))
        ));
    }
}

impl ExperimentProgress for Bars {
    fn phase(&self, message: &str) {
        if !self.quiet {
            self.evolution.bar.println(format!("== {message}"));
        }
    }
    fn evolution(&self) -> &dyn Progress {
        &self.evolution
    }
    fn final_eval(&self) -> &dyn FinalProgress {
        &self.trainings
    }
}

fn base_config(args: &Args) -> anyhow::Result<EvolutionConfig> {
    let mut c = match &args.config {
        Some(p) => EvolutionConfig::from_file(p)?,
        None => EvolutionConfig::default(),
    };
    c.task = args.task.into();
    c.seed = args.seed;
    args.shape.apply(&mut c);
    if let Some(w) = args.workers {
        c.evaluation.workers = w;
    }
    args.llm.apply(&mut c.llm);
    args.executor.apply(&mut c.evaluation);
    c.validate()?;
    Ok(c)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let evolution = base_config(&args)?;
    let mut cfg = ExperimentConfig {
        operators: args.operators.clone(),
        budget: args.budget,
        evolution,
        final_eval: lab::FinalConfig {
            top: args.top,
            seeds: args.seeds,
            steps: args.steps,
            full: args.full,
            full_steps: args.full_steps,
            policy: args.policy,
            ppo: args.ppo_config.as_ref().map(read_ppo).transpose()?,
            eval_episodes: args.eval_episodes,
            workers: args.workers.unwrap_or(0),
            ..lab::FinalConfig::default()
        },
        command: Some(
            std::iter::once("morphogen".to_string())
                .chain(std::env::args().skip(1))
                .collect::<Vec<_>>()
                .join(" "),
        ),
        ..ExperimentConfig::default()
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("experiments").join(format!("{}-seed{}", args.task, args.seed))
    });
    if let Some(d) = &args.seeds_dir {
        cfg.evolution.seeds_dir = Some(std::path::absolute(d).unwrap_or_else(|_| d.clone()));
    }
    let seeds = match &cfg.evolution.seeds_dir {
        Some(d) => setup::load_seeds(d)?,
        None => morphogen::assets::builtin_seeds(args.task),
    };
    let seed_xmls: Vec<String> = seeds.iter().map(|s| s.xml.clone()).collect();
    let exe =
        std::env::current_exe().context("locating the morphogen binary for evaluation workers")?;
    // the built-in wiring (the LLM operators swapped in for `llm`), evaluating in worker
    // processes of this binary
    let factory = |config: &EvolutionConfig, dir: &Path| {
        let w = super::evolution_args::wire(config, dir, &exe)?;
        // the experiment's own directory: jobs of it still running are an earlier engine's
        w.executor.cancel_stale().map_err(|e| {
            evolution::EvolutionError::Config(format!("cancelling stale jobs: {e}"))
        })?;
        if let Some(handle) = &w.llm {
            // a broken LLM setup stops the experiment before any training, as in `evolve`
            handle
                .preflight(&seed_xmls, config.crossover_parents)
                .map_err(|e| evolution::EvolutionError::Config(format!("LLM pre-flight: {e}")))?;
        }
        Ok(w.parts)
    };
    let evo_bar = super::progress_bar(args.quiet, 0, super::EVALUATIONS_BAR);
    let bars = Bars {
        quiet: args.quiet,
        evolution: EvoBar {
            bar: evo_bar,
            generation: Mutex::new(0),
        },
        trainings: FinalBar::new(args.quiet),
    };
    // the final evaluations' training runs where the evaluations do, unless that is locally
    let trainer = (cfg.evolution.evaluation.executor != ExecutorKind::Local)
        .then_some(&cfg.evolution.evaluation);
    let runner = super::executor_args::train_runner(trainer, &out)?;
    let results = lab::run_experiment(args.task, &cfg, &out, &seeds, &factory, &bars, &runner)?;
    bars.evolution.bar.finish_and_clear();
    bars.trainings.0.finish_and_clear();
    for op in &results.operators {
        let best = op.best();
        println!(
            "{:<8} {} generations, {} evaluations; best {} return {:.1} ± {:.1}, distance {:.3} m",
            op.operator,
            op.generations,
            op.evaluations,
            best.map_or("–".to_string(), |b| b.design.label.clone()),
            best.map_or(f64::NAN, |b| b.return_mean),
            best.map_or(f64::NAN, |b| b.return_std),
            best.map_or(f64::NAN, |b| b.distance_mean),
        );
    }
    if let Some(s) = results.seeds.best_seed() {
        println!(
            "best seed design {} return {:.1} ± {:.1}, distance {:.3} m",
            s.design.label, s.return_mean, s.return_std, s.distance_mean
        );
    }
    println!(
        "wrote {}/results.md and experiment.json in {:.0} s",
        out.display(),
        results.seconds
    );
    Ok(ExitCode::SUCCESS)
}
