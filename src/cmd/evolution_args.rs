//! What `evolve` and `experiment` share: the population and fitness-budget flags (flattened
//! into both with clap) and the built-in wiring of an engine that evaluates in worker
//! processes of this binary (`morphogen evolve --eval-worker CONFIG`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use evolution::config::{OperatorKind, ProxyKind};
use evolution::evaluate::executor::Executor;
use evolution::llm_operators::LlmHandle;
use evolution::resume::Requested;
use evolution::{Components, EvolutionConfig, setup};

/// The population and fitness-budget flags.
#[derive(clap::Args)]
pub struct ShapeArgs {
    /// Number of islands.
    #[arg(long)]
    pub islands: Option<usize>,
    /// Individuals kept per island.
    #[arg(long)]
    pub island_size: Option<usize>,
    /// Offspring per island per generation.
    #[arg(long)]
    pub offspring: Option<usize>,
    /// Proxy fitness: reuse (π0 + fine-tuning, the paper's) or scratch (a fresh MLP per
    /// candidate).
    #[arg(long)]
    pub proxy: Option<ProxyKind>,
    /// PPO steps of stage 2 per candidate (fine-tuning π0, or training a fresh MLP).
    #[arg(long)]
    pub finetune_steps: Option<u64>,
    /// PPO steps to train the base controller π0 on the seed designs.
    #[arg(long)]
    pub pretrain_steps: Option<u64>,
}

impl ShapeArgs {
    /// Overrides the configured settings with the flags given.
    pub fn apply(&self, c: &mut EvolutionConfig) {
        macro_rules! set {
            ($($flag:ident => $($field:ident).+),* $(,)?) => {
                $(if let Some(v) = self.$flag { c.$($field).+ = v; })*
            };
        }
        set!(
            islands => islands, island_size => island_size, offspring => offspring,
            proxy => fitness.proxy, finetune_steps => fitness.finetune_steps,
            pretrain_steps => fitness.pretrain_steps,
        );
    }

    /// The settings `--resume` is asked for, as dotted paths into the configuration.
    pub fn requests(&self) -> Vec<Requested> {
        let mut r = Vec::new();
        macro_rules! req {
            ($($flag:ident $name:literal => $path:literal),* $(,)?) => {
                $(if let Some(v) = &self.$flag { r.push(Requested::new($name, $path, v)); })*
            };
        }
        req!(
            islands "--islands" => "islands", island_size "--island-size" => "island_size",
            offspring "--offspring" => "offspring", proxy "--proxy" => "fitness.proxy",
            finetune_steps "--finetune-steps" => "fitness.finetune_steps",
            pretrain_steps "--pretrain-steps" => "fitness.pretrain_steps",
        );
        r
    }
}

/// An engine's parts as the binary wires them.
pub struct Wired {
    /// The built-in components (the LLM operators swapped in for `--operator llm`).
    pub parts: Components,
    /// Where the evaluation workers run.
    pub executor: Arc<dyn Executor>,
    /// The LLM operators' client, for `--operator llm`.
    pub llm: Option<LlmHandle>,
}

/// Wires the run of `config` in `dir`: evaluation in worker processes of `exe`, the built-in
/// components, and the LLM operators when the run asks for them.
pub fn wire(config: &EvolutionConfig, dir: &Path, exe: &Path) -> evolution::Result<Wired> {
    let executor = setup::executor(&config.evaluation, dir)?;
    let evaluator = setup::evaluator_with(config, worker_command(exe, dir), executor.clone())?;
    let mut parts = setup::components(config, evaluator)?;
    let llm = if config.operator == OperatorKind::Llm {
        Some(evolution::llm_operators::install(config, dir, &mut parts)?)
    } else {
        None
    };
    Ok(Wired {
        parts,
        executor,
        llm,
    })
}

/// `exe evolve --eval-worker DIR/config.json`: the worker command of the run in `dir`.
fn worker_command(exe: &Path, dir: &Path) -> Option<(PathBuf, Vec<String>)> {
    let cfg =
        std::path::absolute(dir.join("config.json")).unwrap_or_else(|_| dir.join("config.json"));
    Some((
        exe.to_path_buf(),
        vec![
            "evolve".to_string(),
            "--eval-worker".to_string(),
            cfg.display().to_string(),
        ],
    ))
}
