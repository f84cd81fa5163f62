//! `morphogen final RUN`: retrains a run's top designs and its seed designs from scratch over
//! several seeds (FC budget, or the FTC budget with `--full`) and writes `final.json`,
//! `final.md` and the training runs into the evaluation's own directory (`--out`, default
//! `RUN-final/` beside the run). All the work is in [`lab::final_eval`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use indicatif::ProgressBar;
use lab::final_eval::FinalProgress;
use report::finals::{FinalConfig, SeedRun};

/// Arguments of `morphogen final`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directory (made by `morphogen evolve`).
    pub dir: PathBuf,
    /// Output directory (default: RUN-final, beside the run directory; never inside it).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Top generated designs to retrain.
    #[arg(long, default_value_t = FinalConfig::default().top)]
    pub top: usize,
    /// Training seeds per design.
    #[arg(long, default_value_t = FinalConfig::default().seeds)]
    pub seeds: usize,
    /// First training seed (seeds are FIRST, FIRST+1, ...; the same for every design).
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Environment steps per seed for the fine-tuned controller (FC) budget.
    #[arg(long, default_value_t = FinalConfig::default().steps)]
    pub steps: u64,
    /// Use the fully trained controller (FTC) budget, --full-steps, instead of FC.
    #[arg(long)]
    pub full: bool,
    /// Environment steps per seed of the FTC budget.
    #[arg(long, default_value_t = FinalConfig::default().full_steps)]
    pub full_steps: u64,
    /// Leave out the run's seed designs.
    #[arg(long)]
    pub no_seeds: bool,
    /// Policy trained from scratch: mlp (fixed structure) or graph.
    #[arg(long, default_value = "mlp")]
    pub policy: rl::PolicyKind,
    /// PPO configuration as JSON (any subset of rl::PpoConfig's fields; default: the run's).
    #[arg(long)]
    pub ppo_config: Option<PathBuf>,
    /// Deterministic evaluation episodes per final policy.
    #[arg(long, default_value_t = FinalConfig::default().eval_episodes)]
    pub eval_episodes: usize,
    /// Training jobs at once (default: one per core; with --executor slurm: all at once).
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
    /// Train in worker processes run by this executor (local or slurm; default: in this
    /// process's threads).
    #[command(flatten)]
    pub executor: super::executor_args::ExecutorArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A progress bar over (design, seed) jobs.
pub struct Bar(pub ProgressBar);

impl Bar {
    /// A bar (hidden with `quiet`).
    pub fn new(quiet: bool) -> Bar {
        Bar(super::progress_bar(
            quiet,
            0,
            "{spinner} [{elapsed_precise}] [{bar:30}] {pos}/{len} trainings · {msg}",
        ))
    }
}

impl FinalProgress for Bar {
    fn started(&self, jobs: usize) {
        self.0.set_length(jobs as u64);
        self.0.set_position(0);
        self.0.set_message("training");
    }
    fn job_done(&self, design: &str, seed: u64, run: &SeedRun) {
        self.0.inc(1);
        self.0.set_message(format!(
            "{design} seed {seed}: return {:.1}, distance {:.3} m{}",
            run.return_mean,
            run.distance_mean,
            if run.reused { " (reused)" } else { "" }
        ));
    }
}

/// Reads a JSON object of `PpoConfig` fields over the defaults.
pub fn read_ppo(path: &PathBuf) -> anyhow::Result<rl::PpoConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let serde_json::Value::Object(fields) = &v else {
        anyhow::bail!(
            "{}: expected a JSON object of PpoConfig fields",
            path.display()
        );
    };
    let known = serde_json::to_value(rl::PpoConfig::default())?;
    for k in fields.keys() {
        if known.get(k).is_none() {
            anyhow::bail!("{}: `{k}` is not a PpoConfig field", path.display());
        }
    }
    serde_json::from_value(v).with_context(|| format!("{}: bad PpoConfig value", path.display()))
}

/// Serves one training job on stdin/stdout (`morphogen train-worker`, started by an executor).
pub fn serve_training() -> anyhow::Result<ExitCode> {
    lab::final_eval::serve_training(std::io::stdin().lock(), std::io::stdout().lock())
        .context("training worker")?;
    Ok(ExitCode::SUCCESS)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let cfg = FinalConfig {
        top: args.top,
        seeds: args.seeds,
        first_seed: args.first_seed,
        steps: args.steps,
        full_steps: args.full_steps,
        full: args.full,
        include_seeds: !args.no_seeds,
        policy: args.policy,
        ppo: args.ppo_config.as_ref().map(read_ppo).transpose()?,
        eval_episodes: args.eval_episodes,
        workers: args.workers,
        ..FinalConfig::default()
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| evolution::rundir::beside(&args.dir, "final"));
    let runner = super::executor_args::train_runner(args.executor.evaluation().as_ref(), &out)?;
    let bar = Bar::new(args.quiet);
    let report = lab::run_final_on(&args.dir, &cfg, &out, &bar, &runner)?;
    bar.0.finish_and_clear();
    println!("{}", report.markdown());
    println!(
        "wrote {}/{stem}.json and {}/{stem}.md",
        out.display(),
        out.display(),
        stem = cfg.stem()
    );
    Ok(ExitCode::SUCCESS)
}
