//! The run configuration: one struct, serialisable to `config.json` in the run directory and
//! loadable from a JSON config file (`--config FILE`). Every field has a documented default;
//! a config file may give any subset of the fields (the rest keep their defaults) and unknown
//! field names are an error, so a typo never silently does nothing.

use std::path::{Path, PathBuf};

use physics::Backend;
use tasks::TaskId;

use crate::error::{EvolutionError, Result};

/// Which variation operators produce offspring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OperatorKind {
    /// The built-in semantic operator (physically meaningful tree edits guided by the critic).
    Builtin,
    /// NGE's semantically blind graph operators (add node / delete subtree / perturb).
    Blind,
    /// Random graph search: every child is a fresh random design.
    Rgs,
    /// The coding LLM (mutation and crossover) with the critic LLM.
    Llm,
}

impl OperatorKind {
    /// The lowercase name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            OperatorKind::Builtin => "builtin",
            OperatorKind::Blind => "blind",
            OperatorKind::Rgs => "rgs",
            OperatorKind::Llm => "llm",
        }
    }
}

impl std::fmt::Display for OperatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for OperatorKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "builtin" => Ok(OperatorKind::Builtin),
            "blind" => Ok(OperatorKind::Blind),
            "rgs" => Ok(OperatorKind::Rgs),
            "llm" => Ok(OperatorKind::Llm),
            other => Err(format!(
                "unknown operator `{other}` (expected builtin, blind, rgs or llm)"
            )),
        }
    }
}

/// How the parent pool of an island is formed each generation (comprehensive sampling, §4.1).
/// The three shares are normalised, so only their ratios matter.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplingConfig {
    /// Parents in the pool (default: 4; capped by the island's size).
    pub pool_size: usize,
    /// Share of the pool taken by elitism: the top individuals by fitness (default: 0.5).
    pub elite: f64,
    /// Share taken by diversity: individuals that maximise tree edit distance to the others
    /// (default: 0.25).
    pub diverse: f64,
    /// Share drawn uniformly at random from the rest (default: 0.25).
    pub random: f64,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        SamplingConfig {
            pool_size: 4,
            elite: 0.5,
            diverse: 0.25,
            random: 0.25,
        }
    }
}

/// Ring migration between islands: every `interval` generations, island `i` sends copies of
/// its best non-migrant individuals to island `i + 1 (mod m)`. Migrants never migrate again.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MigrationConfig {
    /// Generations between migrations; 0 disables migration (default: 2).
    pub interval: u32,
    /// Fraction of an island's members sent (rounded up to at least one) (default: 0.2).
    pub rate: f64,
}

impl Default for MigrationConfig {
    fn default() -> Self {
        MigrationConfig {
            interval: 2,
            rate: 0.2,
        }
    }
}

/// How a candidate's proxy fitness is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProxyKind {
    /// The paper's policy reuse (§4.2): stage 1 drives the candidate zero-shot with the start
    /// policy (π0 or the parent's); stage 2 fine-tunes a copy of it for `finetune_steps`.
    Reuse,
    /// The baseline every reuse proxy must beat at equal cost: a fresh MLP trained from
    /// scratch on the candidate for `finetune_steps` (no π0, no stage 1).
    Scratch,
}

impl ProxyKind {
    /// The lowercase name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ProxyKind::Reuse => "reuse",
            ProxyKind::Scratch => "scratch",
        }
    }

    /// Whether the proxy needs the base controller π0.
    pub fn needs_pi0(self) -> bool {
        self == ProxyKind::Reuse
    }
}

impl std::fmt::Display for ProxyKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ProxyKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "reuse" => Ok(ProxyKind::Reuse),
            "scratch" => Ok(ProxyKind::Scratch),
            other => Err(format!(
                "unknown proxy `{other}` (expected reuse or scratch)"
            )),
        }
    }
}

/// Which policy a reuse proxy starts a child from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartPolicy {
    /// The shared base controller π0 for every candidate: every candidate gets the same
    /// training cost, so a child is compared with the seeds and with other lineages on equal
    /// terms, and a design's score does not depend on how it was reached.
    Pi0,
    /// The first parent's fine-tuned policy (the literal reading of §4.2): a child of
    /// generation g carries about g × `finetune_steps` more training than a seed — lineage
    /// bias, kept for comparison.
    Parent,
}

impl StartPolicy {
    /// The lowercase name used in files.
    pub fn name(self) -> &'static str {
        match self {
            StartPolicy::Pi0 => "pi0",
            StartPolicy::Parent => "parent",
        }
    }
}

/// The proxy fitness (§4.2, Appendix F). The score of every stage is the mean signed forward
/// displacement (m) over deterministic episodes ([`rl::EvalStats::score`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitnessConfig {
    /// Reuse (π0, two stages; the paper's) or scratch (a fresh MLP per candidate)
    /// (default: scratch, the proxy that ranked the hopper designs closest to full training
    /// in `morphogen calibrate`; see docs/results.md).
    pub proxy: ProxyKind,
    /// The policy a reuse proxy starts a child from (default: pi0).
    pub start: StartPolicy,
    /// PPO environment steps to train the base controller π0 on all seed designs,
    /// interleaved (default: 400 000).
    pub pretrain_steps: u64,
    /// Load π0 from this directory instead of training it (default: none).
    pub pi0: Option<PathBuf>,
    /// PPO environment steps of stage 2 per candidate: fine-tuning the start policy (reuse) or
    /// training a fresh MLP (scratch) (default: 200 000: about 23 s on one core for the hopper,
    /// Spearman ρ 0.94 against FC there; 100 000 and fewer ranked the hopper seeds against FC).
    pub finetune_steps: u64,
    /// A child whose stage-1 (zero-shot) score is below this fraction of its parent's
    /// (positive) fitness stops after stage 1 (default: 0.3).
    pub stage1_threshold: f64,
    /// Evaluation episodes of the stage-2 score (deterministic policy, different reset noise)
    /// (default: 5).
    pub episodes: usize,
    /// Evaluation episodes of the stage-1 score (default: 5).
    pub stage1_episodes: usize,
    /// Control steps per evaluation episode (default: 1000, the paper's horizon).
    pub horizon: usize,
    /// PPO settings of pretraining and fine-tuning (default: `rl::PpoConfig::default()`).
    pub ppo: rl::PpoConfig,
}

impl FitnessConfig {
    /// A one-line description of the proxy, for reports: the reuse proxy's π0, stage 1 and
    /// fine-tuning budgets, or the scratch proxy's training budget (it has no π0).
    pub fn describe(&self) -> String {
        match self.proxy {
            ProxyKind::Reuse => format!(
                "reuse: π0 {} steps on the seed designs (interleaved), stage 1 zero-shot over {} \
                 episodes, stage 2 fine-tunes π0 for {} steps, scored over {} episodes",
                self.pretrain_steps, self.stage1_episodes, self.finetune_steps, self.episodes
            ),
            ProxyKind::Scratch => format!(
                "scratch: an MLP trained from scratch for {} steps, scored over {} episodes",
                self.finetune_steps, self.episodes
            ),
        }
    }
}

impl Default for FitnessConfig {
    fn default() -> Self {
        FitnessConfig {
            proxy: ProxyKind::Scratch,
            start: StartPolicy::Pi0,
            pretrain_steps: 400_000,
            pi0: None,
            finetune_steps: 200_000,
            stage1_threshold: 0.3,
            episodes: 5,
            stage1_episodes: 5,
            horizon: 1000,
            ppo: rl::PpoConfig::default(),
        }
    }
}

/// Where and how evaluations run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvaluationConfig {
    /// Evaluations at once; 0 = one per available core (default: 0). Each holds one design's
    /// simulation and one policy copy, so this also bounds memory.
    pub workers: usize,
    /// Wall-clock budget of one evaluation in seconds; an evaluation that exceeds it is killed
    /// and the candidate rejected (default: 600).
    pub timeout_seconds: f64,
    /// Run each evaluation in its own process so a hang can be killed and a crash cannot take
    /// the run down (default: true). In-process evaluation cannot stop a hung evaluation.
    pub subprocess: bool,
    /// Where the worker processes run: `local` child processes (default) or `slurm` jobs.
    pub executor: ExecutorKind,
    /// Options passed to every `srun` of the Slurm executor, separated by white space
    /// (`--partition=cpu --account=lab -c 4`; default: none).
    pub executor_opts: String,
}

/// Where evaluation workers run (see `evaluate::executor`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExecutorKind {
    /// Child processes of the engine.
    #[default]
    Local,
    /// One Slurm job (or job step of the engine's allocation) per worker.
    Slurm,
}

impl ExecutorKind {
    /// The lowercase name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ExecutorKind::Local => "local",
            ExecutorKind::Slurm => "slurm",
        }
    }
}

impl std::fmt::Display for ExecutorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ExecutorKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s {
            "local" => Ok(ExecutorKind::Local),
            "slurm" => Ok(ExecutorKind::Slurm),
            other => Err(format!(
                "unknown executor `{other}` (expected local or slurm)"
            )),
        }
    }
}

impl Default for EvaluationConfig {
    fn default() -> Self {
        EvaluationConfig {
            workers: 0,
            timeout_seconds: 600.0,
            subprocess: true,
            executor: ExecutorKind::Local,
            executor_opts: String::new(),
        }
    }
}

impl EvaluationConfig {
    /// The number of parallel evaluations this config asks for.
    pub fn effective_workers(&self) -> usize {
        if self.workers > 0 {
            self.workers
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }
}

/// Checks every candidate must pass before it costs simulation time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Control steps of the stability rollout (half zero, half random controls; 0 skips it)
    /// (default: 100).
    pub stability_steps: usize,
    /// Bounds on the design (default: the task's bounds, see [`crate::bounds::DesignBounds::for_task`]).
    pub bounds: Option<crate::bounds::DesignBounds>,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            stability_steps: 100,
            bounds: None,
        }
    }
}

/// Settings of the LLM operators (`--operator llm`).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmSettings {
    /// The LLM client: base URL, model, sampling, retries, repair turns (default:
    /// `llm::LlmConfig::default()`; `--llm-url` and `--model` set `base_url` and `model`).
    pub client: llm::LlmConfig,
    /// Directory of prompt templates replacing the built-in ones (`--prompts`) (default: none).
    pub prompts: Option<PathBuf>,
}

/// A whole run's configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvolutionConfig {
    /// The task: hopper, ant, swimmer, gap, or a custom task's name (its program supplies the
    /// `tasks::TaskFactory`) (default: hopper).
    pub task: TaskId,
    /// Physics backend (default: articulated).
    pub backend: Backend,
    /// Run seed; the same seed and config give the same run (default: 1).
    pub seed: u64,
    /// Number of islands m (default: 2).
    pub islands: usize,
    /// Individuals kept per island n (default: 4).
    pub island_size: usize,
    /// Generations after the seed generation (default: 4).
    pub generations: u32,
    /// Offspring per island per generation (default: 3).
    pub offspring: usize,
    /// Variation operator (default: builtin).
    pub operator: OperatorKind,
    /// Probability that an offspring comes from crossover rather than mutation, when the pool
    /// has two or more parents (default: 0.25).
    pub crossover_rate: f64,
    /// Parents of a crossover child (default: 2; the paper's "several parents" is any k ≥ 2,
    /// capped by the parent pool).
    pub crossover_parents: usize,
    /// Directory of seed designs (`*.xml`) (default: the built-in seed designs of the task,
    /// compiled into the `morphogen` binary from `assets/seeds/<task>/`).
    pub seeds_dir: Option<PathBuf>,
    /// Start from the seed designs (default: true). `false` (`--no-seeds`, the paper's
    /// ablation without initial elite solutions) starts every island from the task's starting
    /// robot, `assets/robots/<task>.xml`, instead.
    pub seed_designs: bool,
    /// Random perturbation of the initial designs' structure: every limb length and radius is
    /// scaled by its own factor in [1 − f, 1 + f] (default: 0, none; the paper's ablation uses
    /// 0.1, `--seed-perturbation 0.1`).
    pub seed_perturbation: f64,
    /// Guide the operators with the critic's assessment of each parent (default: true).
    /// `false` (`--no-critic`, the paper's ablation) makes children without guidance.
    pub critic: bool,
    /// Parent-pool sampling.
    pub sampling: SamplingConfig,
    /// Migration between islands.
    pub migration: MigrationConfig,
    /// Proxy fitness.
    pub fitness: FitnessConfig,
    /// Evaluation workers and budgets.
    pub evaluation: EvaluationConfig,
    /// Candidate validation.
    pub validation: ValidationConfig,
    /// LLM operator settings.
    pub llm: LlmSettings,
}

impl Default for EvolutionConfig {
    fn default() -> Self {
        EvolutionConfig {
            task: TaskId::default(),
            backend: Backend::Articulated,
            seed: 1,
            islands: 2,
            island_size: 4,
            generations: 4,
            offspring: 3,
            operator: OperatorKind::Builtin,
            crossover_rate: 0.25,
            crossover_parents: 2,
            seeds_dir: None,
            seed_designs: true,
            seed_perturbation: 0.0,
            critic: true,
            sampling: SamplingConfig::default(),
            migration: MigrationConfig::default(),
            fitness: FitnessConfig::default(),
            evaluation: EvaluationConfig::default(),
            validation: ValidationConfig::default(),
            llm: LlmSettings::default(),
        }
    }
}

impl EvolutionConfig {
    /// Reads a JSON config file (any subset of the fields).
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| EvolutionError::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| EvolutionError::Config(format!("{}: {e}", path.display())))
    }

    /// Checks ranges and consistency; every problem is named.
    pub fn validate(&self) -> Result<()> {
        let mut problems = Vec::new();
        if self.islands == 0 {
            problems.push("islands must be at least 1".into());
        }
        if self.island_size == 0 {
            problems.push("island_size must be at least 1".into());
        }
        if self.offspring == 0 {
            problems.push("offspring must be at least 1".into());
        }
        if !(0.0..=1.0).contains(&self.crossover_rate) {
            problems.push(format!(
                "crossover_rate {} is not in [0, 1]",
                self.crossover_rate
            ));
        }
        if self.crossover_parents < 2 {
            problems.push(format!(
                "crossover_parents {} must be at least 2",
                self.crossover_parents
            ));
        }
        if !(0.0..1.0).contains(&self.seed_perturbation) {
            problems.push(format!(
                "seed_perturbation {} is not in [0, 1)",
                self.seed_perturbation
            ));
        }
        let s = &self.sampling;
        if s.pool_size == 0 {
            problems.push("sampling.pool_size must be at least 1".into());
        }
        for (name, v) in [
            ("elite", s.elite),
            ("diverse", s.diverse),
            ("random", s.random),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                problems.push(format!("sampling.{name} {v} must be a non-negative number"));
            }
        }
        if s.elite + s.diverse + s.random <= 0.0 {
            problems.push("sampling shares elite + diverse + random must be positive".into());
        }
        if !(0.0..=1.0).contains(&self.migration.rate) {
            problems.push(format!(
                "migration.rate {} is not in [0, 1]",
                self.migration.rate
            ));
        }
        let f = &self.fitness;
        if !f.stage1_threshold.is_finite() {
            problems.push("fitness.stage1_threshold must be finite".into());
        }
        if f.episodes == 0 || f.stage1_episodes == 0 {
            problems.push("fitness.episodes and fitness.stage1_episodes must be at least 1".into());
        }
        if f.horizon == 0 {
            problems.push("fitness.horizon must be at least 1".into());
        }
        if !(self.evaluation.timeout_seconds.is_finite() && self.evaluation.timeout_seconds > 0.0) {
            problems.push(format!(
                "evaluation.timeout_seconds {} must be positive",
                self.evaluation.timeout_seconds
            ));
        }
        if self.evaluation.executor == ExecutorKind::Slurm && !self.evaluation.subprocess {
            problems.push(
                "evaluation.executor slurm runs worker processes: it needs evaluation.subprocess \
                 true (drop --in-process)"
                    .into(),
            );
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(EvolutionError::Config(problems.join("; ")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_config_keeps_defaults() {
        let c: EvolutionConfig =
            serde_json::from_str(r#"{"islands": 3, "sampling": {"elite": 1.0}}"#).unwrap();
        assert_eq!(c.islands, 3);
        assert_eq!(c.sampling.elite, 1.0);
        assert_eq!(c.sampling.pool_size, SamplingConfig::default().pool_size);
        assert_eq!(c.offspring, EvolutionConfig::default().offspring);
    }

    #[test]
    fn describe_names_only_the_budgets_the_proxy_uses() {
        let scratch = FitnessConfig::default().describe();
        assert!(
            scratch.starts_with("scratch:") && scratch.contains("200000 steps"),
            "{scratch}"
        );
        assert!(
            !scratch.contains("π0"),
            "the scratch proxy has no π0: {scratch}"
        );
        let reuse = FitnessConfig {
            proxy: ProxyKind::Reuse,
            ..Default::default()
        }
        .describe();
        assert!(reuse.contains("π0 400000 steps"), "{reuse}");
    }

    #[test]
    fn unknown_field_is_an_error() {
        let err = serde_json::from_str::<EvolutionConfig>(r#"{"islandz": 3}"#).unwrap_err();
        assert!(err.to_string().contains("islandz"), "{err}");
    }

    #[test]
    fn validate_names_every_problem() {
        let c = EvolutionConfig {
            islands: 0,
            crossover_rate: 2.0,
            ..Default::default()
        };
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains("islands"), "{msg}");
        assert!(msg.contains("crossover_rate"), "{msg}");
        assert!(EvolutionConfig::default().validate().is_ok());
    }
}
