//! Criterion benchmark of one env step (frame skip 4, random controls in ctrlrange cycled from
//! a seeded pool, reset every 1000 env steps) on every backend, for the robots of
//! `physics::bench` (hopper, ant, swimmer, 4/9/15/30-body trees). Backend-neutral: a backend
//! that cannot build a robot is reported on stderr and left out of that group.
//!
//! `cargo bench -p morphogen-physics --bench physics`. The side-by-side ratios against MuJoCo
//! come from `benches/mujoco_speed.py` (see BENCHMARKS.md).

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use physics::bench::{BenchOptions, builtin_robots, load, random_controls};
use physics::{Backend, build};

fn env_steps(c: &mut Criterion) {
    let options = BenchOptions::default();
    for robot in builtin_robots() {
        let model = match load(&robot) {
            Ok(m) => Arc::new(m),
            Err(e) => {
                eprintln!("skipping {}: {e}", robot.name);
                continue;
            }
        };
        let ctrl = random_controls(&model, options.episode, options.seed);
        let mut group = c.benchmark_group(format!("env_step/{}", robot.name));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        for backend in Backend::ALL {
            let mut sim = match build(backend, model.clone(), &options.sim) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("{backend} cannot build {}: {e}", robot.name);
                    continue;
                }
            };
            let mut k = 0usize;
            group.bench_function(backend.name(), |b| {
                b.iter(|| {
                    if k == ctrl.len() {
                        sim.reset();
                        k = 0;
                    }
                    for _ in 0..options.frame_skip {
                        if sim.step(&ctrl[k]).is_err() {
                            sim.reset();
                            k = 0;
                            break;
                        }
                    }
                    k += 1;
                    black_box(sim.qpos()[0])
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, env_steps);
criterion_main!(benches);
