//! `morphogen calibrate TASK`: does the proxy fitness rank designs the way full training
//! does? A reproducible design set (the task's seed designs plus built-in-operator variants,
//! or the `*.xml` of a directory) is scored twice: by the configured proxy (exactly as
//! `evolve` scores a candidate started from π0) and by FC — an MLP trained from scratch for
//! 0.3 M steps on several training seeds, its final policy evaluated over 10 deterministic
//! episodes, the paper's fine-tuned controller. The agreement is Spearman's ρ and Kendall's τ
//! with bootstrap 95 % intervals; the noise ceiling is ρ between the FC scores of two disjoint
//! halves of the training seeds (no proxy can be expected to agree with FC better than FC
//! agrees with itself). Every score is the signed forward displacement (m).
//!
//! ```text
//! OUT/designs/<label>.xml   the design set
//! OUT/calibration.json      Calibration (everything below)
//! OUT/results.md            table, statistics, cost, scatter plot
//! OUT/scatter.png           proxy fitness against FC, one point per design
//! OUT/pi0/                  π0 (reuse proxy; reused when pi0.json matches)
//! OUT/proxy/<label>.json    each design's proxy request and result (reused when identical)
//! FC-CACHE/<hash16>/mlp-<steps>-seed<k>/   FC training runs (default FC-CACHE: OUT/fc)
//! ```
//!
//! FC runs are keyed by design hash, training seed, steps and PPO settings, so a re-run with
//! another proxy — or another task's calibration sharing the cache — never retrains them.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use evolution::config::EvolutionConfig;
use evolution::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest};
use evolution::operators::OperatorContext;
use evolution::operators::builtin::BuiltinOperator;
use evolution::rl_evaluator::RlEvaluator;
use evolution::validate::Validator;
use evolution::variants::{SetDesign, design_set};
use evolution::{SeedDesign, setup};
use rl::{PolicyKind, PpoConfig, RobotSetup, RunOptions, RunSummary, Start};
use tasks::{BuiltinTask, TaskKind};

use crate::error::{LabError, Result};
use crate::jobs::{run_jobs, thread_cpu_seconds};
use crate::rank::{Estimate, bootstrap, kendall, spearman};
use report::error::write_file;
use report::markdown::{Table, pm};
use report::plots::{Axes, ScatterGroup, scatter_plot};

/// Settings of a calibration besides the proxy's (which come from the evolution config).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrateConfig {
    /// Operator variants added to the seed designs when no design directory is given
    /// (default: 16).
    pub variants: usize,
    /// Seed of the variants' random streams (default: 0).
    pub set_seed: u64,
    /// Environment steps of each FC training run (default: 300 000, the paper's FC).
    pub fc_steps: u64,
    /// Training seeds of FC, 0..fc_seeds (default: 2; the ceiling needs at least 2).
    pub fc_seeds: usize,
    /// Deterministic evaluation episodes of each FC policy (default: 10).
    pub fc_episodes: usize,
    /// Where FC runs are cached (default: none = OUT/fc).
    pub fc_cache: Option<PathBuf>,
    /// Jobs at once; 0 = one per core (default: 0). Each job trains on one core.
    pub workers: usize,
}

impl Default for CalibrateConfig {
    fn default() -> Self {
        CalibrateConfig {
            variants: 16,
            set_seed: 0,
            fc_steps: 300_000,
            fc_seeds: 2,
            fc_episodes: 10,
            fc_cache: None,
            workers: 0,
        }
    }
}

impl CalibrateConfig {
    fn validate(&self) -> Result<()> {
        if self.fc_seeds < 2 {
            return Err(LabError::Config(
                "fc_seeds must be at least 2 (the noise ceiling compares two halves)".into(),
            ));
        }
        if self.fc_steps == 0 || self.fc_episodes == 0 {
            return Err(LabError::Config(
                "fc_steps and fc_episodes must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// One design's scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesignScores {
    /// The design (label, hash, lineage).
    #[serde(flatten)]
    pub design: SetDesign,
    /// Proxy fitness (m), `None` when the proxy rejected the design.
    pub proxy: Option<f64>,
    /// Stage-1 (zero-shot π0) score, reuse proxy only.
    pub stage1: Option<f64>,
    /// Why the proxy failed.
    pub proxy_error: Option<String>,
    /// Wall-clock seconds the proxy spent on this design (stage 1 + stage 2; inflated when the
    /// machine is busy).
    pub proxy_seconds: f64,
    /// CPU seconds the proxy spent on this design, on one core (its cost on an idle core).
    pub proxy_cpu_seconds: Option<f64>,
    /// FC score of each training seed, in seed order (m).
    pub fc: Vec<f64>,
    /// Mean FC score over seeds (m).
    pub fc_mean: f64,
    /// Standard deviation of the FC score over seeds (m).
    pub fc_std: f64,
}

/// The FC yardstick's settings, as used.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FcSettings {
    /// Training steps per seed.
    pub steps: u64,
    /// Training seeds (0..seeds).
    pub seeds: usize,
    /// Evaluation episodes per policy.
    pub episodes: usize,
    /// Policy trained from scratch.
    pub policy: PolicyKind,
}

/// What `calibration.json` holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The task.
    pub task: TaskKind,
    /// Every design's scores, seed designs first.
    pub designs: Vec<DesignScores>,
    /// Spearman's ρ between proxy fitness and mean FC, with its bootstrap 95 % interval
    /// (designs the proxy rejected are left out; `None` when undefined).
    pub spearman: Option<Estimate>,
    /// Kendall's τ-b between proxy fitness and mean FC.
    pub kendall: Option<Estimate>,
    /// ρ between stage 1 alone and mean FC (reuse proxy).
    pub stage1_spearman: Option<Estimate>,
    /// The noise ceiling: ρ between the mean FC of the even-indexed and the odd-indexed
    /// training seeds.
    pub ceiling: Option<Estimate>,
    /// Mean cost of the proxy per design in seconds on one core: CPU time where the platform
    /// reports it (so a busy machine does not inflate it), else wall-clock time.
    pub proxy_seconds_per_candidate: f64,
    /// Mean wall-clock seconds of the proxy per design.
    pub proxy_wall_seconds_per_candidate: f64,
    /// Seconds spent training π0 (0 when loaded or reused; reuse proxy only).
    pub pi0_seconds: Option<f64>,
    /// The proxy configuration calibrated.
    pub fitness: evolution::config::FitnessConfig,
    /// FC settings.
    pub fc: FcSettings,
    /// Seconds of the whole calibration (reused work costs nothing).
    pub seconds: f64,
}

/// Receives progress (from several threads).
pub trait CalibrateProgress: Send + Sync {
    /// A step finished; `message` says which.
    fn note(&self, _message: &str) {}
}

/// Reports nothing.
impl CalibrateProgress for () {}

/// Runs a calibration of `evo`'s proxy on `evo.task` into `out` (see the module doc).
/// `seeds`: the task's seed designs; `designs_dir`: score the `*.xml` there instead of the seeds
/// and their variants.
pub fn run_calibration(
    evo: &EvolutionConfig,
    seeds: &[SeedDesign],
    designs_dir: Option<&Path>,
    out: &Path,
    cfg: &CalibrateConfig,
    progress: &dyn CalibrateProgress,
) -> Result<Calibration> {
    cfg.validate()?;
    evo.validate()?;
    let task: TaskKind = evo.task.kind().ok_or_else(|| {
        LabError::Config(format!(
            "calibrate runs the built-in tasks (hopper, ant, swimmer, gap), not `{}`",
            evo.task
        ))
    })?;
    let started = Instant::now();
    let parts = setup::components(evo, Arc::new(setup::rl_evaluator(evo)?))?;
    let designs = match designs_dir {
        Some(dir) => designs_from_dir(dir, parts.validator.as_ref())?,
        None => {
            let bounds = setup::bounds(evo);
            let ctx = OperatorContext {
                task: &evo.task,
                bounds: &bounds,
                generation: 1,
                island: 0,
                child: 0,
                history: &[],
            };
            design_set(
                seeds,
                cfg.variants,
                &BuiltinOperator::default(),
                parts.validator.as_ref(),
                &ctx,
                cfg.set_seed,
            )
            .map_err(|e| LabError::Config(e.to_string()))?
        }
    };
    for d in &designs {
        write_file(
            &out.join("designs").join(format!("{}.xml", d.label)),
            &d.xml,
        )?;
    }
    progress.note(&format!("{} designs", designs.len()));
    let evaluator = setup::rl_evaluator(evo)?;
    let (pi0, pi0_seconds) = pi0_for(evo, &evaluator, seeds, parts.validator.as_ref(), out)?;
    let proxy = run_jobs(
        designs.len(),
        cfg.workers,
        1,
        &|k| Ok(proxy_one(evo, &evaluator, &designs[k], pi0.as_deref(), out)),
        &|k, (r, cpu): &(EvalResult, Option<f64>)| {
            progress.note(&format!(
                "proxy {}: {} ({})",
                designs[k].label,
                r.fitness
                    .map_or_else(|| "rejected".into(), |f| format!("{f:.3} m")),
                cpu.map_or_else(|| "CPU time unknown".into(), |c| format!("{c:.1} CPU s"))
            ))
        },
    )?;
    let cache = cfg.fc_cache.clone().unwrap_or_else(|| out.join("fc"));
    let jobs: Vec<(usize, u64)> = (0..designs.len())
        .flat_map(|d| (0..cfg.fc_seeds as u64).map(move |s| (d, s)))
        .collect();
    let fc = run_jobs(
        jobs.len(),
        cfg.workers,
        1,
        &|k| {
            fc_one(
                task,
                evo.backend,
                &designs[jobs[k].0],
                jobs[k].1,
                cfg,
                &cache,
            )
        },
        &|k, score: &f64| {
            progress.note(&format!(
                "FC {} seed {}: {score:.3} m",
                designs[jobs[k].0].label, jobs[k].1
            ))
        },
    )?;
    let scores: Vec<DesignScores> = designs
        .into_iter()
        .zip(proxy)
        .enumerate()
        .map(|(d, (design, (r, cpu)))| {
            let fc: Vec<f64> = fc[d * cfg.fc_seeds..(d + 1) * cfg.fc_seeds].to_vec();
            let (fc_mean, fc_std) = rl::evaluate::mean_std(&fc);
            DesignScores {
                design,
                proxy: r.fitness,
                stage1: r.stage1,
                proxy_error: r.error,
                proxy_seconds: r.stage1_seconds + r.stage2_seconds,
                proxy_cpu_seconds: cpu,
                fc,
                fc_mean,
                fc_std,
            }
        })
        .collect();
    let cal = summarize(task, scores, evo, cfg, pi0_seconds, started);
    write_outputs(&cal, out)?;
    Ok(cal)
}

/// The validated `*.xml` of `dir`, sorted by name, labelled by file stem.
fn designs_from_dir(dir: &Path, validator: &dyn Validator) -> Result<Vec<SetDesign>> {
    let loaded = setup::load_seeds(dir)?;
    loaded
        .iter()
        .map(|s| {
            let v = validator
                .validate(&s.xml)
                .map_err(|reason| LabError::Design {
                    design: format!("{}/{}", dir.display(), s.name),
                    message: reason.to_string(),
                })?;
            let label = evolution::rundir::safe_name(s.name.trim_end_matches(".xml"));
            Ok(SetDesign {
                seed: label.clone(),
                label,
                xml: v.xml,
                hash: v.hash,
                edits: Vec::new(),
            })
        })
        .collect()
}

/// π0 for a reuse proxy: the configured one, or one trained on the seed designs into
/// `OUT/pi0` (reused when `OUT/pi0.json` records the same request). Returns its path and the
/// seconds spent training it.
fn pi0_for(
    evo: &EvolutionConfig,
    evaluator: &RlEvaluator,
    seeds: &[SeedDesign],
    validator: &dyn Validator,
    out: &Path,
) -> Result<(Option<PathBuf>, Option<f64>)> {
    if !evo.fitness.proxy.needs_pi0() {
        return Ok((None, None));
    }
    if let Some(p) = &evo.fitness.pi0 {
        return Ok((Some(p.clone()), Some(0.0)));
    }
    let xmls = seeds
        .iter()
        .map(|s| {
            validator
                .validate(&s.xml)
                .map(|v| v.xml)
                .map_err(|reason| LabError::Design {
                    design: s.name.clone(),
                    message: reason.to_string(),
                })
        })
        .collect::<Result<Vec<String>>>()?;
    let dir = out.join("pi0");
    let req = PretrainRequest {
        task: evo.task.clone(),
        seeds: xmls,
        steps: evo.fitness.pretrain_steps,
        seed: evolution::rng::derive_seed(evo.seed, evolution::rng::Purpose::Pretrain, &[]),
        out: std::path::absolute(&dir).unwrap_or(dir.clone()),
    };
    let key = serde_json::json!({ "request": req, "ppo": evo.fitness.ppo });
    let key_path = out.join("pi0.json");
    if dir.join(rl::checkpoint::META_FILE).is_file()
        && std::fs::read_to_string(&key_path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v == key)
    {
        return Ok((Some(req.out), Some(0.0)));
    }
    let t = Instant::now();
    evaluator
        .pretrain(&req)
        .map_err(|e| LabError::Config(e.to_string()))?;
    let secs = t.elapsed().as_secs_f64();
    write_file(&key_path, key.to_string())?;
    Ok((Some(req.out), Some(secs)))
}

/// The proxy's evaluation of one design, as `evolve` would evaluate it as a child of π0
/// (no stage-1 screening: there is no parent), and its CPU seconds. Reused from
/// `OUT/proxy/<label>.json` when the request is identical.
fn proxy_one(
    evo: &EvolutionConfig,
    evaluator: &RlEvaluator,
    design: &SetDesign,
    pi0: Option<&Path>,
    out: &Path,
) -> (EvalResult, Option<f64>) {
    let f = &evo.fitness;
    let seed_from_hash = u64::from_str_radix(design.hash.get(..16).unwrap_or("0"), 16).unwrap_or(0);
    let dir = out.join("proxy");
    let req = EvalRequest {
        id: 0,
        task: evo.task.clone(),
        xml: design.xml.clone(),
        proxy: f.proxy,
        parent_policy: pi0.map(Path::to_path_buf),
        parent_fitness: None,
        stage1_threshold: f.stage1_threshold,
        finetune_steps: f.finetune_steps,
        episodes: f.episodes,
        stage1_episodes: f.stage1_episodes,
        policy_out: std::path::absolute(dir.join(format!("{}.ckpt", design.label)))
            .unwrap_or_else(|_| dir.join(format!("{}.ckpt", design.label))),
        seed: evolution::rng::derive_seed(
            evo.seed,
            evolution::rng::Purpose::Evaluation,
            &[seed_from_hash],
        ),
    };
    let record = dir.join(format!("{}.json", design.label));
    let key = serde_json::json!({ "request": req, "ppo": f.ppo });
    if let Some(v) = std::fs::read_to_string(&record)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .filter(|v| v.get("key") == Some(&key))
        && let Some(r) = v
            .get("result")
            .and_then(|r| serde_json::from_value::<EvalResult>(r.clone()).ok())
    {
        return (r, v.get("cpu_seconds").and_then(|c| c.as_f64()));
    }
    let t0 = thread_cpu_seconds();
    let r = evaluator.evaluate(&req);
    let cpu = t0.and_then(|t0| Some(thread_cpu_seconds()? - t0));
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(
        &record,
        serde_json::json!({ "key": key, "result": r, "cpu_seconds": cpu }).to_string(),
    );
    (r, cpu)
}

/// The FC score of one design on one training seed: trains (or reuses) an MLP from scratch
/// in `cache/<hash16>/mlp-<steps>-seed<seed>/` and returns its final policy's mean signed
/// forward displacement.
fn fc_one(
    task: TaskKind,
    backend: physics::Backend,
    design: &SetDesign,
    seed: u64,
    cfg: &CalibrateConfig,
    cache: &Path,
) -> Result<f64> {
    let dir = fc_dir(cache, &design.hash, cfg.fc_steps, seed);
    let options = RunOptions {
        steps: cfg.fc_steps,
        seed,
        out: dir.clone(),
        eval_every: 0,
        eval_episodes: cfg.fc_episodes,
        robot_hash: design.hash.clone(),
    };
    let ppo = PpoConfig::default();
    if let Some(s) = reusable_fc(&dir, &options, &ppo, task) {
        return Ok(s.final_eval.score_mean());
    }
    let model = mjcf::parse_str(&design.xml, ".", &design.label).map_err(|e| LabError::Design {
        design: design.label.clone(),
        message: e.to_string(),
    })?;
    let robot = RobotSetup::new(Arc::new(BuiltinTask::new(task, backend)), Arc::new(model));
    let tmp = mjcf::fsio::tmp_dir_beside(&dir);
    let summary = rl::train_run(
        &robot,
        Start::Fresh(PolicyKind::Mlp),
        &ppo,
        &RunOptions {
            out: tmp.clone(),
            ..options
        },
        &mut (),
    )
    .map_err(|source| LabError::Train {
        design: design.label.clone(),
        seed,
        source,
    })?;
    write_file(&tmp.join("robot.xml"), &design.xml)?;
    mjcf::fsio::replace_dir(&tmp, &dir).map_err(|source| LabError::Io {
        path: dir.clone(),
        source,
    })?;
    Ok(summary.final_eval.score_mean())
}

/// `cache/<first 16 hex of hash>/mlp-<steps>-seed<seed>`.
pub fn fc_dir(cache: &Path, hash: &str, steps: u64, seed: u64) -> PathBuf {
    cache
        .join(hash.get(..16).unwrap_or(hash))
        .join(format!("mlp-{steps}-seed{seed}"))
}

/// An FC run's summary when it was made with exactly these settings (a run whose
/// `summary.json` records the same robot, steps, seed, episodes and PPO settings).
fn reusable_fc(
    dir: &Path,
    options: &RunOptions,
    ppo: &PpoConfig,
    task: TaskKind,
) -> Option<RunSummary> {
    let s: RunSummary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()?;
    let same = s.options.steps == options.steps
        && s.options.seed == options.seed
        && s.options.eval_episodes == options.eval_episodes
        && s.options.robot_hash == options.robot_hash
        && s.config == *ppo
        && s.policy == PolicyKind::Mlp
        && s.task == task
        && s.final_eval.episodes == options.eval_episodes;
    same.then_some(s)
}

fn summarize(
    task: TaskKind,
    designs: Vec<DesignScores>,
    evo: &EvolutionConfig,
    cfg: &CalibrateConfig,
    pi0_seconds: Option<f64>,
    started: Instant,
) -> Calibration {
    let scored: Vec<&DesignScores> = designs.iter().filter(|d| d.proxy.is_some()).collect();
    let col = |f: &dyn Fn(&DesignScores) -> Option<f64>| -> Vec<f64> {
        scored.iter().map(|d| f(d).unwrap_or(f64::NAN)).collect()
    };
    let proxy = col(&|d| d.proxy);
    let fc = col(&|d| Some(d.fc_mean));
    let stage1 = col(&|d| d.stage1);
    let half = |parity: usize| -> Vec<f64> {
        designs
            .iter()
            .map(|d| {
                let v: Vec<f64> = d.fc.iter().skip(parity).step_by(2).copied().collect();
                rl::evaluate::mean_std(&v).0
            })
            .collect()
    };
    let seed = 0x0ca1_1b7a_7e00_0001;
    let stage1_spearman = if stage1.iter().all(|v| v.is_finite()) {
        bootstrap(&stage1, &fc, spearman, seed)
    } else {
        None
    };
    let wall: Vec<f64> = designs.iter().map(|d| d.proxy_seconds).collect();
    let cost: Vec<f64> = designs
        .iter()
        .map(|d| d.proxy_cpu_seconds.unwrap_or(d.proxy_seconds))
        .collect();
    Calibration {
        task,
        spearman: bootstrap(&proxy, &fc, spearman, seed),
        kendall: bootstrap(&proxy, &fc, kendall, seed),
        stage1_spearman,
        ceiling: bootstrap(&half(0), &half(1), spearman, seed),
        proxy_seconds_per_candidate: rl::evaluate::mean_std(&cost).0,
        proxy_wall_seconds_per_candidate: rl::evaluate::mean_std(&wall).0,
        pi0_seconds,
        fitness: evo.fitness.clone(),
        fc: FcSettings {
            steps: cfg.fc_steps,
            seeds: cfg.fc_seeds,
            episodes: cfg.fc_episodes,
            policy: PolicyKind::Mlp,
        },
        designs,
        seconds: started.elapsed().as_secs_f64(),
    }
}

fn opt(e: &Option<Estimate>) -> String {
    e.map_or_else(|| "undefined".into(), |e| e.to_string())
}

impl Calibration {
    /// One line: ρ, τ, ceiling and cost.
    pub fn headline(&self) -> String {
        format!(
            "{}: Spearman ρ {} · Kendall τ {} · noise ceiling {} · {:.1} CPU s per candidate",
            self.task,
            opt(&self.spearman),
            opt(&self.kendall),
            opt(&self.ceiling),
            self.proxy_seconds_per_candidate
        )
    }

    /// A short description of the proxy calibrated.
    pub fn proxy_description(&self) -> String {
        self.fitness.describe()
    }

    /// The whole `results.md`.
    pub fn markdown(&self) -> String {
        let mut t = Table::new(&[
            "design",
            "lineage",
            "proxy (m)",
            "stage 1 (m)",
            "proxy CPU s",
            "FC (m)",
            "FC per seed (m)",
        ]);
        for d in &self.designs {
            let lineage = if d.design.is_seed() {
                "seed design".to_string()
            } else {
                format!("{} ← {}", d.design.edits.join(" → "), d.design.seed)
            };
            t.row(vec![
                format!("`{}`", d.design.label),
                lineage,
                d.proxy.map_or_else(
                    || format!("rejected: {}", d.proxy_error.as_deref().unwrap_or("?")),
                    |p| format!("{p:.3}"),
                ),
                d.stage1.map_or("–".into(), |s| format!("{s:.3}")),
                format!("{:.1}", d.proxy_cpu_seconds.unwrap_or(d.proxy_seconds)),
                pm(d.fc_mean, d.fc_std, 3),
                d.fc.iter()
                    .map(|v| format!("{v:.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            ]);
        }
        let pi0 = self.pi0_seconds.map_or(String::new(), |s| {
            format!(" π0 training took {s:.0} s (0 = reused).")
        });
        format!(
            "# Calibration of the proxy fitness — {task}\n\n\
             Proxy: {proxy}. FC: an MLP trained from scratch for {steps} steps on training seeds \
             0..{last}, final policy over {eps} deterministic episodes. Scores are the signed \
             forward displacement (m). Intervals are percentile bootstrap 95 % over designs.\n\n\
             | statistic | value [95 % interval] |\n|---|---|\n\
             | Spearman ρ (proxy vs FC) | {rho} |\n\
             | Kendall τ (proxy vs FC) | {tau} |\n\
             | Spearman ρ (stage 1 vs FC) | {s1} |\n\
             | noise ceiling (ρ of FC, even vs odd seeds) | {ceiling} |\n\
             | proxy cost per candidate, CPU seconds on one core | {secs:.1} |\n\
             | proxy wall-clock seconds per candidate | {wall_c:.1} |\n\n\
             {n} designs;{pi0} Wall time {wall:.0} s.\n\n\
             ![proxy fitness against FC](scatter.png)\n\n{table}",
            task = self.task,
            proxy = self.proxy_description(),
            steps = self.fc.steps,
            last = self.fc.seeds - 1,
            eps = self.fc.episodes,
            rho = opt(&self.spearman),
            tau = opt(&self.kendall),
            s1 = opt(&self.stage1_spearman),
            ceiling = opt(&self.ceiling),
            secs = self.proxy_seconds_per_candidate,
            wall_c = self.proxy_wall_seconds_per_candidate,
            n = self.designs.len(),
            wall = self.seconds,
            table = t.render(),
        )
    }
}

fn write_outputs(cal: &Calibration, out: &Path) -> Result<()> {
    let json = serde_json::to_string_pretty(cal)
        .map_err(|e| LabError::Config(format!("serialising the calibration: {e}")))?;
    write_file(&out.join("calibration.json"), json)?;
    let group = |seed: bool, label: &str, color: usize| ScatterGroup {
        label: label.into(),
        color,
        points: cal
            .designs
            .iter()
            .filter(|d| d.design.is_seed() == seed)
            .filter_map(|d| Some((d.proxy?, d.fc_mean)))
            .collect(),
    };
    scatter_plot(
        &out.join("scatter.png"),
        &Axes {
            title: format!("{} · Spearman ρ {}", cal.task, opt(&cal.spearman)),
            x: "proxy fitness (m)".into(),
            y: format!("FC, mean of {} seeds (m)", cal.fc.seeds),
        },
        &[group(true, "seed designs", 0), group(false, "variants", 1)],
    )?;
    Ok(write_file(&out.join("results.md"), cal.markdown())?)
}
