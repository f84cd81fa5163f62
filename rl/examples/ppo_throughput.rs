//! PPO end-to-end throughput against the pure physics rate of the same robot (BENCHMARKS.md).
//!
//! `cargo run --release -p morphogen-rl --example ppo_throughput -- TASK XML POLICY BACKEND [CONFIG]`
//!
//! 1. physics: the same `VecEnv` (num_envs environments, all cores) stepped with uniform random
//!    actions for 16 384 steps, no policy;
//! 2. PPO: default `PpoConfig` training for 16 iterations (32 768 steps), timed over rollout +
//!    update (no evaluation);
//!
//! and prints both rates and their ratio. CONFIG is a JSON object of `PpoConfig` overrides (a
//! file or inline; `-` or absent = the defaults).

use std::sync::Arc;
use std::time::Instant;

use physics::Backend;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rl::{Flow, Policy, PolicyKind, PpoConfig, RobotSetup, Trainer};
use tasks::TaskKind;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if !(5..=6).contains(&args.len()) {
        return Err("usage: ppo_throughput TASK XML POLICY BACKEND [CONFIG.json|-]".into());
    }
    let task: TaskKind = args[1].parse()?;
    let model = Arc::new(mjcf::parse_file(&args[2])?);
    let kind: PolicyKind = args[3].parse()?;
    let backend: Backend = args[4].parse()?;
    let robot = RobotSetup::builtin(task, model, backend);
    let config: PpoConfig = match args.get(5).map(String::as_str) {
        None | Some("-") => PpoConfig::default(),
        Some(a) => serde_json::from_str(&std::fs::read_to_string(a).unwrap_or_else(|_| a.into()))?,
    };

    let mut env = robot.pool(config.num_envs, 1)?;
    let nu = env.spec().action_dim;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut actions = vec![0.0f32; config.num_envs * nu];
    let steps = 16_384 / config.num_envs;
    let t = Instant::now();
    for _ in 0..steps {
        actions
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0f32..=1.0));
        env.step(&actions)?;
    }
    let physics = (steps * config.num_envs) as f64 / t.elapsed().as_secs_f64();

    let env = robot.pool(config.num_envs, 2)?;
    let policy = Policy::new(kind, env.spec(), &config, 1)?;
    let mut trainer = Trainer::new(policy, env, config.clone(), 1)?;
    let (mut secs, mut roll, mut upd) = (0.0, 0.0, 0.0);
    let report = trainer.train(16 * config.batch_size() as u64, &mut |s, _| {
        secs += s.rollout_secs + s.update_secs;
        roll += s.rollout_secs;
        upd += s.update_secs;
        Ok(Flow::Continue)
    })?;
    let ppo = report.steps as f64 / secs;
    println!(
        "{task} {} {kind} {backend}: physics {physics:.0} env-steps/s, PPO {ppo:.0} env-steps/s \
         (rollout {roll:.1} s, update {upd:.1} s), ratio {:.2}",
        args[2],
        ppo / physics
    );
    Ok(())
}
