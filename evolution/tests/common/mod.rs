//! A small real optimisation problem for exercising the engine without physics: the genotype
//! is a vector of numbers written as text, the "policy" is a vector stored in a file that
//! fine-tuning moves towards the design, and fitness rewards designs near a target and
//! policies that fit their design. Structurally it is the paper's loop (policy inheritance,
//! zero-shot stage 1, fine-tuned stage 2), at the cost of microseconds per evaluation.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use evolution::critic::{Critic, Critique, CritiqueInput};
use evolution::evaluate::{EvalRequest, EvalResult, Evaluator, PretrainRequest, passes_stage1};
use evolution::operators::{Crossover, Mutate, Offspring, OperatorContext, OperatorError};
use evolution::validate::{Validated, Validator, sha256_hex};
use evolution::{Components, Distance, EvolutionConfig, Individual, SeedDesign};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

pub const TARGET: [f64; 3] = [3.0, -2.0, 1.0];

pub fn parse(text: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .map_err(|e| format!("`{t}` is not a number: {e}"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 3 {
        return Err(format!("expected 3 numbers, found {}", v.len()));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite() || x.abs() > 10.0) {
        return Err(format!("value {x} is outside [-10, 10]"));
    }
    Ok(v)
}

pub fn write(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(" ")
}

pub struct VecValidator;
impl Validator for VecValidator {
    fn validate(&self, xml: &str) -> Result<Validated, evolution::validate::ValidationError> {
        let v = parse(xml)?;
        let canon = write(&v);
        Ok(Validated {
            hash: sha256_hex(&canon),
            tree: format!("vector of {}", v.len()),
            xml: canon,
        })
    }
}

/// Gaussian step on one coordinate; follows a critique of the form "move coordinate i up/down".
pub struct VecMutate;
impl Mutate for VecMutate {
    fn name(&self) -> &str {
        "vec"
    }
    fn mutate(
        &self,
        parent: &Individual,
        critique: Option<&Critique>,
        _ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let mut v = parse(&parent.xml).map_err(OperatorError)?;
        let (i, dir) = match critique.and_then(|c| {
            c.text
                .split_whitespace()
                .nth(1)
                .and_then(|s| s.parse::<usize>().ok())
                .map(|i| (i, c.text.contains("up")))
        }) {
            Some((i, up)) if rng.random_bool(0.7) => (i, if up { 1.0 } else { -1.0 }),
            _ => (
                rng.random_range(0..3),
                if rng.random_bool(0.5) { 1.0 } else { -1.0 },
            ),
        };
        v[i] += dir * rng.random_range(0.1..1.0);
        Ok(Offspring {
            xml: write(&v),
            edit: "step".into(),
            description: format!("coordinate {i} stepped"),
        })
    }
}

pub struct VecCrossover;
impl Crossover for VecCrossover {
    fn name(&self) -> &str {
        "vec"
    }
    fn crossover(
        &self,
        parents: &[&Individual],
        _ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let a = parse(&parents[0].xml).map_err(OperatorError)?;
        let b = parse(&parents[1].xml).map_err(OperatorError)?;
        let v: Vec<f64> = a
            .iter()
            .zip(&b)
            .map(|(x, y)| if rng.random_bool(0.5) { *x } else { *y })
            .collect();
        Ok(Offspring {
            xml: write(&v),
            edit: "uniform".into(),
            description: "uniform crossover".into(),
        })
    }
}

/// Names the coordinate farthest from the target.
pub struct VecCritic;
impl Critic for VecCritic {
    fn name(&self) -> &str {
        "vec"
    }
    fn critique(&self, input: &CritiqueInput<'_>) -> Option<Critique> {
        let v = parse(&input.individual.xml).ok()?;
        let (i, d) = v
            .iter()
            .zip(TARGET)
            .map(|(x, t)| t - x)
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
        Some(Critique {
            text: format!(
                "coordinate {i} should move {}",
                if d > 0.0 { "up" } else { "down" }
            ),
            focus: None,
        })
    }
}

fn read_policy(p: &Path) -> Result<Vec<f64>, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    parse(&t)
}

fn score(x: &[f64], p: &[f64]) -> f64 {
    let dt: f64 = x.iter().zip(TARGET).map(|(a, b)| (a - b).powi(2)).sum();
    let dp: f64 = x.iter().zip(p).map(|(a, b)| (a - b).powi(2)).sum();
    (100.0 - 3.0 * dt - dp).max(0.0)
}

/// Two-stage evaluator over the vector problem. `panic_on` makes designs whose first
/// coordinate exceeds it panic (to test that a panic never stops a run).
pub struct VecEvaluator {
    pub panic_on: Option<f64>,
}
impl Evaluator for VecEvaluator {
    fn pretrain(
        &self,
        req: &PretrainRequest,
    ) -> Result<PathBuf, evolution::evaluate::PretrainError> {
        let x = parse(req.seeds.first().ok_or("no seeds")?)?;
        std::fs::write(&req.out, write(&x)).map_err(|e| e.to_string())?;
        Ok(req.out.clone())
    }
    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        let x = match parse(&req.xml) {
            Ok(x) => x,
            Err(e) => return EvalResult::failed(e),
        };
        if let Some(limit) = self.panic_on
            && x[0] > limit
        {
            panic!("design {:?} broke the evaluator", x);
        }
        let p = match req.parent_policy.as_deref().map(read_policy) {
            Some(Ok(p)) => p,
            Some(Err(e)) => return EvalResult::failed(e),
            None => return EvalResult::failed("no parent policy"),
        };
        let s1 = score(&x, &p);
        if !passes_stage1(s1, req.parent_fitness, req.stage1_threshold) {
            return EvalResult {
                stage1: Some(s1),
                fitness: Some(s1),
                policy: req.parent_policy.clone(),
                ..Default::default()
            };
        }
        let k = (req.finetune_steps as f64 / 1000.0).min(1.0);
        let tuned: Vec<f64> = p.iter().zip(&x).map(|(a, b)| a + k * (b - a)).collect();
        if let Err(e) = std::fs::write(&req.policy_out, write(&tuned)) {
            return EvalResult::failed(e.to_string());
        }
        let s2 = score(&x, &tuned);
        EvalResult {
            stage1: Some(s1),
            stage2: Some(s2),
            fitness: Some(s2),
            policy: Some(req.policy_out.clone()),
            ..Default::default()
        }
    }
}

/// L1 distance between designs.
pub struct VecDistance;
impl Distance for VecDistance {
    fn distance(&self, a: &Individual, b: &Individual) -> f64 {
        match (parse(&a.xml), parse(&b.xml)) {
            (Ok(x), Ok(y)) => x.iter().zip(&y).map(|(p, q)| (p - q).abs()).sum(),
            _ => 0.0,
        }
    }
}

pub fn components(evaluator: Arc<dyn Evaluator>) -> Components {
    Components {
        service: None,
        validator: Arc::new(VecValidator),
        mutate: Arc::new(VecMutate),
        crossover: Some(Arc::new(VecCrossover)),
        critic: Some(Arc::new(VecCritic)),
        evaluator,
        distance: Arc::new(VecDistance),
        models: None,
    }
}

pub fn seeds() -> Vec<SeedDesign> {
    vec![
        SeedDesign {
            name: "a".into(),
            xml: "0 0 0".into(),
        },
        SeedDesign {
            name: "b".into(),
            xml: "1 1 1".into(),
        },
        SeedDesign {
            name: "bad".into(),
            xml: "1 1 99".into(),
        },
    ]
}

pub fn config(seed: u64, generations: u32) -> EvolutionConfig {
    let mut c = EvolutionConfig {
        task: "vector".parse().unwrap(),
        seed,
        islands: 3,
        island_size: 4,
        generations,
        offspring: 3,
        ..Default::default()
    };
    // the engine's reuse path (π0, stage 1, start policies) with the old small budgets
    c.fitness.proxy = evolution::config::ProxyKind::Reuse;
    c.fitness.pretrain_steps = 20_000;
    c.fitness.finetune_steps = 500;
    c.fitness.episodes = 2;
    c.fitness.stage1_episodes = 2;
    c.migration.interval = 2;
    c.migration.rate = 0.3;
    c.evaluation.workers = 2;
    c
}

pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("morphogen-evo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// An evaluation request for tests whose workers are scripts (they never read it closely).
pub fn scripted_request(id: u64) -> EvalRequest {
    EvalRequest {
        id,
        task: tasks::TaskKind::Hopper.into(),
        xml: "<mujoco/>".into(),
        proxy: evolution::config::ProxyKind::Reuse,
        parent_policy: None,
        parent_fitness: None,
        stage1_threshold: 0.3,
        finetune_steps: 10,
        episodes: 1,
        stage1_episodes: 1,
        policy_out: PathBuf::from("/nonexistent/p"),
        seed: 1,
    }
}

/// An individual without its wall-clock timings (for comparing runs).
pub fn fingerprint(ind: &Individual) -> String {
    let mut i = ind.clone();
    i.timings = Default::default();
    i.seconds = 0.0;
    serde_json::to_string(&i).unwrap()
}
