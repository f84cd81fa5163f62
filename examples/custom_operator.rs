//! Embedding the engine with your own variation operator.
//!
//! `LongLegs` is a deliberately simple operator: it lengthens one random limb by 10–30 % (on the
//! editable design tree the built-in operators use) and keeps everything else of the standard
//! pipeline: MJCF validation with a stability rollout, the heuristic critic, PPO two-stage
//! proxy fitness in this process, kinematic-TED diversity. It runs a tiny budget on the hopper
//! seeds so it finishes in about a minute, and prints where its run directory is.
//!
//! `cargo run --release --example custom_operator`

use std::sync::Arc;

use evolution::bounds::DesignBounds;
use evolution::codec;
use evolution::critic::Critique;
use evolution::design::Design;
use evolution::edits;
use evolution::operators::{Mutate, Offspring, OperatorContext, OperatorError};
use evolution::progress::NoProgress;
use evolution::rng::{ChaCha8Rng, RngExt};
use evolution::{Engine, EvolutionConfig, Individual, setup};

/// Lengthens one random limb.
struct LongLegs;

impl Mutate for LongLegs {
    fn name(&self) -> &str {
        "long_legs"
    }

    fn mutate(
        &self,
        parent: &Individual,
        _critique: Option<&Critique>,
        ctx: &OperatorContext<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Offspring, OperatorError> {
        let model = codec::parse(&parent.xml).map_err(OperatorError)?;
        let mut design = Design::from_model(&model);
        let limbs: Vec<_> = design.paths().into_iter().filter(|p| p.len() > 1).collect();
        if limbs.is_empty() {
            return Err(OperatorError("the design has no limb".into()));
        }
        let path = &limbs[rng.random_range(0..limbs.len())];
        let factor = rng.random_range(1.1..1.3);
        let length =
            edits::scale_length(&mut design, path, factor, ctx.bounds).ok_or_else(|| {
                OperatorError("that limb is already as long as the bounds allow".into())
            })?;
        let child = codec::recompile(&design.to_model()).map_err(OperatorError)?;
        edits::check_bounds(&child, &DesignBounds::for_task(ctx.task)).map_err(OperatorError)?;
        Ok(Offspring {
            xml: codec::write(&child),
            edit: "lengthen".into(),
            description: format!("a limb lengthened by {factor:.2} to {length:.3} m"),
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut config = EvolutionConfig {
        task: tasks::TaskKind::Hopper.into(),
        islands: 1,
        island_size: 3,
        generations: 2,
        offspring: 2,
        ..Default::default()
    };
    config.fitness.pretrain_steps = 1024;
    config.fitness.finetune_steps = 256;
    config.fitness.episodes = 1;
    config.fitness.horizon = 200;
    config.fitness.ppo.num_envs = 2;
    config.fitness.ppo.num_steps = 128;
    config.fitness.ppo.update_epochs = 2;
    config.evaluation.subprocess = false; // no worker binary in an example: evaluate in-process

    // the standard components, with our mutation and no crossover
    let evaluator = setup::evaluator(&config, None)?;
    let mut parts = setup::components(&config, evaluator)?;
    parts.mutate = Arc::new(LongLegs);
    parts.crossover = None;

    let out = std::env::temp_dir().join(format!(
        "morphogen-example-custom-operator-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let seeds_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper");
    let seeds: Vec<_> = setup::load_seeds(&seeds_dir)?.into_iter().take(2).collect();
    let mut engine = Engine::create(config, &out, parts)?;
    let state = engine.run(&seeds, &NoProgress)?.clone();
    let children = engine
        .dir()
        .read_individuals()?
        .into_iter()
        .filter(|i| i.origin.operator() == Some("long_legs"))
        .count();
    let best = state.best.as_ref().ok_or("no best individual")?;
    println!(
        "{children} children made by long_legs; best: individual {} ({}), fitness {:.3} m",
        best.id,
        best.origin,
        best.fitness.unwrap_or(f64::NAN)
    );
    println!("run directory: {}", out.display());
    assert!(children > 0, "the custom operator made no child");
    Ok(())
}
