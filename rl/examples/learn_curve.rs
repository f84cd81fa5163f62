//! Learning at fixed budgets: trains one policy and evaluates it (deterministic mean actions,
//! fixed evaluation seeds) at given step counts, printing return, distance and length — the
//! numbers of the returns tables in BENCHMARKS.md and docs/rl.md.
//!
//! `cargo run --release -p morphogen-rl --example learn_curve -- TASK XML POLICY SEED STEPS[,STEPS...] [CONFIG.json|-] [INIT_CKPT]`
//!
//! CONFIG is a JSON object of `PpoConfig` overrides (file or inline; `-` = the defaults).
//! With INIT_CKPT the run fine-tunes that checkpoint instead of starting fresh. The learning
//! rate anneals over the largest step count.

use std::sync::Arc;
use std::time::Instant;

use physics::Backend;
use rl::{Checkpoint, Flow, Policy, PolicyKind, PpoConfig, RobotSetup, Trainer, evaluate_robot};
use tasks::TaskKind;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        return Err(
            "usage: learn_curve TASK XML POLICY SEED STEPS[,STEPS...] [CONFIG.json|-] [INIT]"
                .into(),
        );
    }
    let task: TaskKind = args[1].parse()?;
    let model = Arc::new(mjcf::parse_file(&args[2])?);
    let kind: PolicyKind = args[3].parse()?;
    let seed: u64 = args[4].parse()?;
    let mut points: Vec<u64> = args[5]
        .split(',')
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    points.sort_unstable();
    let config: PpoConfig = match args.get(6).map(String::as_str) {
        None | Some("-") => PpoConfig::default(),
        Some(a) => serde_json::from_str(&std::fs::read_to_string(a).unwrap_or_else(|_| a.into()))?,
    };
    let robot = RobotSetup::builtin(task, model, Backend::Articulated);
    let env = robot.pool(
        config.num_envs,
        seed.wrapping_mul(0x2545_f491_4f6c_dd1d) + 1,
    )?;
    let policy = match args.get(7) {
        Some(dir) => Checkpoint::load(dir)?.policy.rebind(env.spec())?,
        None => Policy::new(kind, env.spec(), &config, seed)?,
    };
    let mut trainer = Trainer::new(policy, env, config.clone(), seed)?;
    let total = *points.last().unwrap_or(&0);
    let start = Instant::now();
    let (mut train_secs, mut roll, mut upd) = (0.0, 0.0, 0.0);
    let mut next = 0usize;
    let mut failure = None;
    println!(
        "task {task} xml {} policy {kind} seed {seed} config {}",
        args[2],
        serde_json::to_string(&config)?
    );
    trainer.train(total, &mut |s, p| {
        train_secs += s.rollout_secs + s.update_secs;
        roll += s.rollout_secs;
        upd += s.update_secs;
        while next < points.len() && s.steps >= points[next] {
            match evaluate_robot(p, &robot, 5, 5, 2024) {
                Ok(e) => println!(
                    "steps {} train_return {:.1} train_len {:.0} eval_return {:.1} ± {:.1} \
                     eval_distance {:.2} ± {:.2} eval_len {:.0} fps {:.0} rollout_s {:.1} \
                     update_s {:.1} wall_s {:.0} entropy {:.2} ev {:.2}",
                    s.steps,
                    s.episode_return,
                    s.episode_length,
                    e.return_mean,
                    e.return_std,
                    e.distance_mean,
                    e.distance_std,
                    e.length_mean,
                    s.steps as f64 / train_secs,
                    roll,
                    upd,
                    start.elapsed().as_secs_f64(),
                    s.update.entropy,
                    s.update.explained_variance,
                ),
                Err(e) => failure = Some(e.to_string()),
            }
            next += 1;
        }
        Ok(Flow::Continue)
    })?;
    if let Some(f) = failure {
        return Err(f.into());
    }
    Ok(())
}
