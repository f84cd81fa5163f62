//! `morphogen calibrate TASK`: scores a design set with the configured proxy fitness and with
//! FC (from-scratch training), and reports how well the proxy ranks designs — Spearman's ρ and
//! Kendall's τ with bootstrap intervals, the noise ceiling, the proxy's cost per candidate —
//! in `OUT/results.md`, `OUT/calibration.json` and `OUT/scatter.png`. All the work is in
//! [`lab::calibrate`].

use std::path::PathBuf;
use std::process::ExitCode;

use evolution::EvolutionConfig;
use evolution::config::ProxyKind;
use lab::calibrate::{CalibrateConfig, CalibrateProgress, run_calibration};

/// Arguments of `morphogen calibrate`.
#[derive(clap::Args)]
pub struct Args {
    /// Task: hopper, ant, swimmer or gap.
    pub task: tasks::TaskKind,
    /// Score the `*.xml` in this directory instead of the seed designs and their variants.
    #[arg(long)]
    pub designs: Option<PathBuf>,
    /// Output directory (default: runs/calibrate-<task>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Evolution config file whose `fitness` section is the proxy calibrated (any subset of
    /// EvolutionConfig's fields; the flags below override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Proxy kind: reuse (π0 + fine-tuning, the paper's) or scratch (a fresh MLP).
    #[arg(long)]
    pub proxy: Option<ProxyKind>,
    /// Stage-2 steps per candidate (fine-tuning, or from-scratch training).
    #[arg(long)]
    pub finetune_steps: Option<u64>,
    /// π0 training steps (reuse).
    #[arg(long)]
    pub pretrain_steps: Option<u64>,
    /// Stage-2 evaluation episodes.
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Load π0 from this checkpoint directory instead of training it.
    #[arg(long)]
    pub pi0: Option<PathBuf>,
    /// Operator variants added to the seed designs.
    #[arg(long, default_value_t = CalibrateConfig::default().variants)]
    pub variants: usize,
    /// FC training seeds per design (0..N; at least 2).
    #[arg(long, default_value_t = CalibrateConfig::default().fc_seeds)]
    pub fc_seeds: usize,
    /// FC training steps per seed.
    #[arg(long, default_value_t = CalibrateConfig::default().fc_steps)]
    pub fc_steps: u64,
    /// Directory of cached FC runs (default: OUT/fc); share it between calibrations.
    #[arg(long)]
    pub fc_cache: Option<PathBuf>,
    /// Jobs at once, each on one core (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
    /// Print calibration.json's summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Progress lines on stderr.
struct Lines(bool);

impl CalibrateProgress for Lines {
    fn note(&self, message: &str) {
        if !self.0 {
            eprintln!("{message}");
        }
    }
}

fn config_from_args(args: &Args) -> anyhow::Result<EvolutionConfig> {
    let mut c = match &args.config {
        Some(p) => EvolutionConfig::from_file(p)?,
        None => EvolutionConfig::default(),
    };
    c.task = args.task.into();
    if let Some(p) = args.proxy {
        c.fitness.proxy = p;
    }
    if let Some(n) = args.finetune_steps {
        c.fitness.finetune_steps = n;
    }
    if let Some(n) = args.pretrain_steps {
        c.fitness.pretrain_steps = n;
    }
    if let Some(n) = args.episodes {
        c.fitness.episodes = n;
    }
    if let Some(p) = &args.pi0 {
        c.fitness.pi0 = Some(std::path::absolute(p).unwrap_or_else(|_| p.clone()));
    }
    c.validate()?;
    Ok(c)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let evo = config_from_args(&args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/calibrate-{}", evo.task)));
    let cfg = CalibrateConfig {
        variants: args.variants,
        fc_seeds: args.fc_seeds,
        fc_steps: args.fc_steps,
        fc_cache: args.fc_cache.clone(),
        workers: args.workers,
        ..Default::default()
    };
    let seeds = morphogen::assets::seeds(&evo, None)?;
    let cal = run_calibration(
        &evo,
        &seeds,
        args.designs.as_deref(),
        &out,
        &cfg,
        &Lines(args.quiet || args.json),
    )?;
    if args.json {
        let summary = serde_json::json!({
            "task": cal.task,
            "designs": cal.designs.len(),
            "spearman": cal.spearman,
            "kendall": cal.kendall,
            "stage1_spearman": cal.stage1_spearman,
            "ceiling": cal.ceiling,
            "proxy_seconds_per_candidate": cal.proxy_seconds_per_candidate,
            "proxy_wall_seconds_per_candidate": cal.proxy_wall_seconds_per_candidate,
            "pi0_seconds": cal.pi0_seconds,
            "proxy": cal.proxy_description(),
            "out": out.display().to_string(),
        });
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{}", cal.headline());
        println!("results in {}/results.md", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
