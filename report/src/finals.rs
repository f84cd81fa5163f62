//! What a final evaluation writes and how it reads back (`final.json`, `final_ftc.json`): the
//! designs retrained, their per-seed results and the Markdown table (paper Table 1). The `lab`
//! crate produces these files; reports and the viewer read them.
//!
//! ```text
//! DIR/final.json              FinalReport (FC); final_ftc.json for the FTC budget
//! DIR/final.md                the Markdown table
//! DIR/final/<design>/seed<k>/ one training run (an `rl::run::TrainDir`)
//! ```

use std::path::{Path, PathBuf};

use physics::Backend;
use rl::{PolicyKind, PpoConfig};
use tasks::TaskId;

use crate::error::{ReportError, Result, read_to_string};
use crate::markdown::{Table, pm};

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
pub enum DesignOrigin {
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
    pub origin: DesignOrigin,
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
    pub fn from_individual(
        ind: &evolution::Individual,
        label: String,
        origin: DesignOrigin,
    ) -> Self {
        DesignSpec {
            label,
            origin,
            id: Some(ind.id),
            generation: Some(ind.generation),
            operator: Some(ind.origin.to_string()),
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
    pub task: TaskId,
    /// The backend.
    pub backend: Option<Backend>,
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
            .filter(move |d| matches!(d.design.origin, DesignOrigin::Seed) == seed)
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
                DesignOrigin::Top { rank } => format!(
                    "top {rank} (gen {}, {})",
                    d.design.generation.unwrap_or(0),
                    d.design.operator.as_deref().unwrap_or("?")
                ),
                DesignOrigin::Seed => "seed design".into(),
                DesignOrigin::Given => "given".into(),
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

/// The final evaluations in directory `dir`: `final.json` (FC) then `final_ftc.json` (FTC),
/// those that exist.
pub fn read_finals(dir: &Path) -> Result<Vec<FinalReport>> {
    ["final.json", "final_ftc.json"]
        .iter()
        .map(|name| dir.join(name))
        .filter(|p| p.is_file())
        .map(|p| FinalReport::read(&p))
        .collect()
}

impl FinalReport {
    /// Reads a `final.json`.
    pub fn read(path: &Path) -> Result<FinalReport> {
        serde_json::from_str(&read_to_string(path)?)
            .map_err(|e| ReportError::format(path, e.to_string()))
    }

    /// The design ranked first among the run's generated designs, if it was retrained.
    pub fn top_design(&self) -> Option<&DesignResult> {
        self.designs
            .iter()
            .find(|d| matches!(d.design.origin, DesignOrigin::Top { rank: 1 }))
    }

    /// The training directory of one seed of a design (`SeedRun::dir` under the evaluation's
    /// directory `dir`).
    pub fn seed_dir(dir: &Path, run: &SeedRun) -> PathBuf {
        dir.join(&run.dir)
    }
}
