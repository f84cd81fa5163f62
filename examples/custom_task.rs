//! Embedding the engine with your own task and your own evaluator.
//!
//! The task, `HighJump`, reuses the hopper benchmark's world and robot checks but pays the
//! torso's height instead of forward speed. The evaluator drives designs with an open-loop
//! gait (one sinusoid per motor) instead of PPO, and follows the paper's two stages: stage 1
//! runs the parent's gait on the child zero-shot, stage 2 improves a copy by a short (1+1)
//! evolution strategy and stores it for the child's children. Fitness is the highest torso
//! height reached (m). Validation, operators, critic, islands and the run directory are the
//! standard ones. A tiny budget: it finishes in well under a minute.
//!
//! `cargo run --release --example custom_task`

use std::path::PathBuf;
use std::sync::Arc;

use evolution::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest, passes_stage1};
use evolution::mjcf_validator::MjcfValidator;
use evolution::progress::NoProgress;
use evolution::rng::{ChaCha8Rng, Purpose, normal, stream};
use evolution::{Engine, EvolutionConfig, codec, setup};
use physics::{SimError, Simulator};
use tasks::{
    BuiltinTask, EnvSpec, Observation, Task, TaskError, TaskFactory, TaskId, TaskKind, Transition,
};

/// The hopper world, rewarded for height.
struct HighJump {
    inner: Box<dyn Task>,
    /// The hopper's layout under this task's id.
    spec: EnvSpec,
}

impl Task for HighJump {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        self.inner.reset(seed)
    }
    fn observation(&self) -> &Observation {
        self.inner.observation()
    }
    fn step(&mut self, action: &[f32]) -> Result<Transition, SimError> {
        let mut t = self.inner.step(action)?;
        t.reward = self.torso_height();
        Ok(t)
    }
    fn sim(&self) -> &dyn Simulator {
        self.inner.sim()
    }
}

impl HighJump {
    fn torso_height(&self) -> f64 {
        self.inner.sim().xpos().get(1).map_or(0.0, |p| p[2])
    }
}

/// Builds `HighJump` for any design the hopper task accepts.
struct HighJumpTasks {
    hopper: BuiltinTask,
}

impl TaskFactory for HighJumpTasks {
    fn id(&self) -> TaskId {
        TaskId::Custom("high_jump".into())
    }
    fn make(&self, model: Arc<mjcf::Model>) -> Result<Box<dyn Task>, TaskError> {
        let inner = self.hopper.make(model)?;
        let spec = EnvSpec {
            task: self.id(),
            ..inner.spec().clone()
        };
        Ok(Box::new(HighJump { inner, spec }))
    }
}

/// An open-loop gait: `u_i(t) = amp_i · sin(2π·freq·t + phase_i)`.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
struct Gait {
    freq: f64,
    amp: Vec<f64>,
    phase: Vec<f64>,
}

impl Gait {
    /// The same gait for a design with `nu` motors (extra motors copy the last one).
    fn fit(&self, nu: usize) -> Gait {
        let pick = |v: &Vec<f64>, i: usize| v.get(i).or(v.last()).copied().unwrap_or(0.0);
        Gait {
            freq: self.freq,
            amp: (0..nu).map(|i| pick(&self.amp, i)).collect(),
            phase: (0..nu).map(|i| pick(&self.phase, i)).collect(),
        }
    }
    fn perturbed(&self, rng: &mut ChaCha8Rng) -> Gait {
        Gait {
            freq: (self.freq + 0.2 * normal(rng)).clamp(0.2, 4.0),
            amp: self
                .amp
                .iter()
                .map(|a| (a + 0.15 * normal(rng)).clamp(0.0, 1.0))
                .collect(),
            phase: self.phase.iter().map(|p| p + 0.5 * normal(rng)).collect(),
        }
    }
}

/// Scores gaits on `HighJump`.
struct GaitEvaluator {
    tasks: Arc<HighJumpTasks>,
}

impl GaitEvaluator {
    /// Highest torso height over one episode of `gait`.
    fn score(&self, model: &Arc<mjcf::Model>, gait: &Gait, seed: u64) -> Result<f64, String> {
        let mut task = self
            .tasks
            .make(Arc::clone(model))
            .map_err(|e| e.to_string())?;
        task.reset(seed).map_err(|e| e.to_string())?;
        let (dt, horizon) = (task.spec().control_dt, task.spec().horizon);
        let mut best = f64::NEG_INFINITY;
        for k in 0..horizon {
            let t = k as f64 * dt;
            let u: Vec<f32> = gait
                .amp
                .iter()
                .zip(&gait.phase)
                .map(|(a, p)| (a * (std::f64::consts::TAU * gait.freq * t + p).sin()) as f32)
                .collect();
            let tr = task.step(&u).map_err(|e| e.to_string())?;
            best = best.max(tr.reward);
            if tr.terminated {
                break;
            }
        }
        Ok(best)
    }

    fn read(path: &std::path::Path) -> Result<Gait, String> {
        serde_json::from_str(&std::fs::read_to_string(path).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())
    }
}

impl Evaluator for GaitEvaluator {
    fn pretrain(
        &self,
        req: &PretrainRequest,
    ) -> Result<PathBuf, evolution::evaluate::PretrainError> {
        // π0: a gentle default gait (a real pretraining would search it on the seeds)
        let gait = Gait {
            freq: 1.5,
            amp: vec![0.5],
            phase: vec![0.0],
        };
        std::fs::write(
            &req.out,
            serde_json::to_string(&gait).map_err(|e| e.to_string())?,
        )
        .map_err(|e| e.to_string())?;
        Ok(req.out.clone())
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        let run = || -> Result<EvalResult, String> {
            let model = Arc::new(codec::parse(&req.xml)?);
            let parent =
                Self::read(req.parent_policy.as_deref().ok_or("no parent gait")?)?.fit(model.nu);
            let f1 = self.score(&model, &parent, req.seed)?;
            if !passes_stage1(f1, req.parent_fitness, req.stage1_threshold) {
                return Ok(EvalResult {
                    stage1: Some(f1),
                    fitness: Some(f1),
                    policy: req.parent_policy.clone(),
                    ..Default::default()
                });
            }
            let mut rng = stream(req.seed, Purpose::Evaluation, &[]);
            let (mut gait, mut f2) = (parent, f1);
            for _ in 0..(req.finetune_steps as usize).max(1) {
                let g = gait.perturbed(&mut rng);
                let f = self.score(&model, &g, req.seed)?;
                if f > f2 {
                    (gait, f2) = (g, f);
                }
            }
            std::fs::write(
                &req.policy_out,
                serde_json::to_string(&gait).map_err(|e| e.to_string())?,
            )
            .map_err(|e| e.to_string())?;
            Ok(EvalResult {
                stage1: Some(f1),
                stage2: Some(f2),
                fitness: Some(f2),
                policy: Some(req.policy_out.clone()),
                ..Default::default()
            })
        };
        run().unwrap_or_else(EvalResult::failed)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut config = EvolutionConfig {
        task: TaskId::Custom("high_jump".into()),
        islands: 2,
        island_size: 3,
        generations: 2,
        offspring: 2,
        ..Default::default()
    };
    // this evaluator is the two-stage (zero-shot, then improve the parent's gait) kind
    config.fitness.proxy = evolution::config::ProxyKind::Reuse;
    config.fitness.finetune_steps = 6; // (1+1)-ES iterations in stage 2
    config.fitness.horizon = 100;
    config.evaluation.subprocess = false;
    let tasks = Arc::new(HighJumpTasks {
        hopper: BuiltinTask::new(TaskKind::Hopper, config.backend)
            .with_horizon(config.fitness.horizon),
    });
    let mut parts = setup::components_with(
        &config,
        tasks.clone(),
        Arc::new(GaitEvaluator {
            tasks: Arc::clone(&tasks),
        }),
    )?;
    parts.validator = Arc::new(MjcfValidator {
        tasks,
        bounds: setup::bounds(&config),
        stability_steps: 30,
    });

    let out = std::env::temp_dir().join(format!(
        "morphogen-example-custom-task-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let seeds = setup::load_seeds(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper"),
    )?;
    let mut engine = Engine::create(config, &out, parts)?;
    let state = engine.run(&seeds, &NoProgress)?.clone();
    let all = engine.dir().read_individuals()?;
    let seed_best = all
        .iter()
        .filter(|i| i.generation == 0)
        .filter_map(|i| i.fitness)
        .fold(f64::NEG_INFINITY, f64::max);
    let best = state.best.as_ref().ok_or("no best individual")?;
    println!(
        "{} candidates; highest jump {:.3} m by individual {} ({}); best seed {:.3} m",
        all.len(),
        best.fitness.unwrap_or(f64::NAN),
        best.id,
        best.origin,
        seed_best
    );
    println!("run directory: {}", out.display());
    Ok(())
}
