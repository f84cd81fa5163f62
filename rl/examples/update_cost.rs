//! Cost of the PPO building blocks for several configurations, measured in one process with
//! the configurations interleaved (so machine load affects them alike): one rollout forward
//! over `num_envs` environments, one single-sample forward (evaluation), and one full update
//! on a batch of real observations of the robot.
//!
//! `cargo run --release -p morphogen-rl --example update_cost -- TASK XML POLICY REPS [CONFIG.json|-]...`
//!
//! Each CONFIG is a JSON object of `PpoConfig` overrides (`-` = the defaults). Prints the median
//! over REPS repetitions of each measurement.

use std::sync::Arc;
use std::time::Instant;

use physics::Backend;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rl::buffer::RolloutBuffer;
use rl::ppo::PpoUpdater;
use rl::{Policy, PolicyKind, PpoConfig, RobotSetup};
use tasks::TaskKind;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        return Err("usage: update_cost TASK XML POLICY REPS CONFIG.json|-...".into());
    }
    let task: TaskKind = args[1].parse()?;
    let model = Arc::new(mjcf::parse_file(&args[2])?);
    let kind: PolicyKind = args[3].parse()?;
    let reps: usize = args[4].parse()?;
    let robot = RobotSetup::builtin(task, model, Backend::Articulated);
    let mut configs = Vec::new();
    for a in &args[5..] {
        let cfg: PpoConfig = if a == "-" {
            PpoConfig::default()
        } else {
            serde_json::from_str(&std::fs::read_to_string(a).unwrap_or_else(|_| a.clone()))?
        };
        configs.push((a.clone(), cfg));
    }

    // Real observations: random actions on the robot, 2048 per config's batch.
    let mut setups = Vec::new();
    for (name, cfg) in &configs {
        let mut env = robot.pool(cfg.num_envs, 1)?;
        let spec = env.spec().clone();
        let policy = Policy::new(kind, &spec, cfg, 0)?;
        let inference = policy.inference();
        let feat = inference.feature_len();
        let nu = spec.action_dim;
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut buffer = RolloutBuffer::new(cfg.num_envs, cfg.num_steps, feat, nu);
        let mut actions = vec![0.0f32; cfg.num_envs * nu];
        let mut obs = Vec::new();
        for _ in 0..cfg.num_steps {
            obs.clear();
            for e in 0..cfg.num_envs {
                let raw = match kind {
                    PolicyKind::Mlp => &env.obs_flat()[e * spec.flat_dim..(e + 1) * spec.flat_dim],
                    PolicyKind::Graph => &env.obs_nodes()[e * feat..(e + 1) * feat],
                };
                obs.extend_from_slice(raw);
            }
            buffer.obs.extend_from_slice(&obs);
            actions
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0f32..=1.0));
            buffer.actions.extend_from_slice(&actions);
            env.step(&actions)?;
            buffer
                .rewards
                .extend(env.rewards().iter().map(|&r| r as f32));
            buffer.dones.extend(
                env.terminated()
                    .iter()
                    .zip(env.truncated())
                    .map(|(a, b)| *a || *b),
            );
            buffer
                .logp
                .extend(std::iter::repeat_n(-1.0f32, cfg.num_envs));
            buffer
                .values
                .extend(std::iter::repeat_n(0.0f32, cfg.num_envs));
        }
        let last = vec![0.0f32; cfg.num_envs];
        buffer.compute_gae(&last, cfg.gamma, cfg.gae_lambda);
        let single = buffer.obs[..feat].to_vec();
        let rollout_x = buffer.obs[..cfg.num_envs * feat].to_vec();
        setups.push((name.clone(), cfg.clone(), policy, buffer, single, rollout_x));
    }

    let mut times = vec![[Vec::new(), Vec::new(), Vec::new()]; setups.len()];
    for _ in 0..reps {
        for (k, (_, cfg, policy, buffer, single, rollout_x)) in setups.iter().enumerate() {
            let inference = policy.inference();
            let t = Instant::now();
            for _ in 0..100 {
                inference.forward(rollout_x, cfg.num_envs)?;
            }
            times[k][0].push(t.elapsed().as_secs_f64() / 100.0);
            let t = Instant::now();
            for _ in 0..100 {
                inference.forward(single, 1)?;
            }
            times[k][1].push(t.elapsed().as_secs_f64() / 100.0);
            let mut p = policy.clone();
            let mut up = PpoUpdater::new(cfg);
            let mut rng = ChaCha8Rng::seed_from_u64(0);
            let t = Instant::now();
            up.update(&mut p, buffer, cfg, 3e-4, &mut rng)?;
            times[k][2].push(t.elapsed().as_secs_f64());
        }
    }
    println!(
        "config | params | forward {} envs (µs) | forward 1 (µs) | update (ms) | update per sample (µs)",
        setups[0].1.num_envs
    );
    for (k, (name, cfg, policy, _, _, _)) in setups.iter().enumerate() {
        let [f8, f1, up] = &times[k];
        let up = median(up.clone());
        println!(
            "{name} | {} | {:.1} | {:.1} | {:.1} | {:.2}",
            policy.num_params(),
            median(f8.clone()) * 1e6,
            median(f1.clone()) * 1e6,
            up * 1e3,
            up * 1e6 / cfg.batch_size() as f64
        );
    }
    Ok(())
}
