//! Env steps per second of the vectorized task pool ([`tasks::VecEnv`]) on 1 and on 2
//! threads, measured in the same run, and their ratio (the number in BENCHMARKS.md).
//!
//! `cargo run --release -p morphogen-tasks --example pool_scaling -- [TASK] [XML] [N_ENVS] [STEPS] [BACKEND]`
//! (defaults: hopper, assets/seeds/hopper/gym_hopper.xml, 8 environments, 2000 steps,
//! articulated). Actions are seeded uniform noise in [−1, 1]; episodes auto-reset.

use std::sync::Arc;
use std::time::Instant;

use physics::Backend;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tasks::{TaskKind, TaskOptions, VecEnv, VecEnvOptions};

fn steps_per_second(
    kind: TaskKind,
    model: &Arc<mjcf::Model>,
    backend: Backend,
    n_envs: usize,
    steps: usize,
    threads: usize,
) -> Result<f64, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    pool.install(|| {
        let opts = VecEnvOptions { n_envs, seed: 0 };
        let mut env = VecEnv::new(kind, model.clone(), backend, &TaskOptions::default(), &opts)
            .map_err(|e| e.to_string())?;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = n_envs * env.spec().action_dim;
        let actions: Vec<Vec<f32>> = (0..64)
            .map(|_| (0..n).map(|_| rng.random_range(-1.0..=1.0)).collect())
            .collect();
        // Warm-up.
        for a in actions.iter().take(20) {
            env.step(a).map_err(|e| e.to_string())?;
        }
        let t0 = Instant::now();
        for i in 0..steps {
            env.step(&actions[i % actions.len()])
                .map_err(|e| e.to_string())?;
        }
        let secs = t0.elapsed().as_secs_f64();
        Ok((steps * n_envs) as f64 / secs)
    })
}

/// Interleaved 1-thread / 2-thread measurements; the best of each is reported as well as the
/// median, because other processes on a shared machine only ever slow a run down.
const ROUNDS: usize = 5;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind: TaskKind = args
        .first()
        .map_or(Ok(TaskKind::Hopper), |s| s.parse())
        .map_err(|e| e.to_string())?;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let xml = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| format!("{root}/assets/seeds/hopper/gym_hopper.xml"));
    let n_envs: usize = args
        .get(2)
        .map_or(Ok(8), |s| s.parse())
        .map_err(|e| format!("N_ENVS: {e}"))?;
    let steps: usize = args
        .get(3)
        .map_or(Ok(2000), |s| s.parse())
        .map_err(|e| format!("STEPS: {e}"))?;
    let backend: Backend = args
        .get(4)
        .map_or(Ok(Backend::Articulated), |s| s.parse())?;
    let model = Arc::new(mjcf::parse_file(&xml).map_err(|e| e.to_string())?);
    let (mut one, mut two) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        one.push(steps_per_second(kind, &model, backend, n_envs, steps, 1)?);
        two.push(steps_per_second(kind, &model, backend, n_envs, steps, 2)?);
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let ((a, a_best), (b, b_best)) = (stats(&mut one), stats(&mut two));
    println!(
        "task {kind}, robot {xml}, backend {backend}, {n_envs} envs × {steps} steps, {ROUNDS} rounds"
    );
    println!("           median        best   (env steps/s)");
    println!("1 thread : {a:8.0}    {a_best:8.0}");
    println!("2 threads: {b:8.0}    {b_best:8.0}");
    println!("speed-up : {:7.2}×    {:7.2}×", b / a, b_best / a_best);
    Ok(())
}
