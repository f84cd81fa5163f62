//! The task layer allocates nothing per step: a control step of a task costs exactly the
//! allocations of its `frame_skip` simulator steps (zero on the articulated backend, which
//! allocates nothing per step itself), and a pool step (on 1 or 2 threads) adds none.

#[path = "../../physics/tests/alloc_support/mod.rs"]
mod alloc_support;

use std::path::PathBuf;
use std::sync::Arc;

use alloc_support::{assert_counter_works, count, set_counted};

use physics::Backend;
use tasks::{TaskKind, TaskOptions, VecEnv, VecEnvOptions};

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(rel);
    Arc::new(mjcf::parse_file(&path).unwrap())
}

fn stepping_allocates_nothing_on_the_articulated_backend() {
    for (kind, rel) in [
        (TaskKind::Hopper, "seeds/hopper/gym_hopper.xml"),
        (TaskKind::Ant, "seeds/ant/gym_ant.xml"),
        (TaskKind::Swimmer, "seeds/swimmer/swimmer4.xml"),
        (TaskKind::Gap, "seeds/gap/walker2d_gap.xml"),
    ] {
        let mut task = tasks::make(
            kind,
            load(rel),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap();
        task.reset(1).unwrap();
        let action = vec![0.2f32; task.spec().action_dim];
        // Warm up (first contacts may size internal buffers).
        for _ in 0..20 {
            if task.step(&action).unwrap().terminated {
                task.reset(2).unwrap();
            }
        }
        let mut steps = 0;
        let (n, ()) = count(|| {
            for _ in 0..100 {
                let t = task.step(&action).unwrap();
                steps += 1;
                if t.terminated || t.truncated {
                    break;
                }
            }
        });
        assert_eq!(
            n, 0,
            "{kind} on {rel}: {n} allocations in {steps} control steps"
        );
    }
}

fn a_pool_step_allocates_nothing(threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let opts = VecEnvOptions { n_envs: 4, seed: 0 };
        let mut env = VecEnv::new(
            TaskKind::Swimmer,
            load("robots/swimmer.xml"),
            Backend::Articulated,
            &TaskOptions::default(),
            &opts,
        )
        .unwrap();
        let a = vec![0.5f32; 4];
        for _ in 0..10 {
            env.step(&a).unwrap();
        }
        // count on every worker; `broadcast` returns once each worker has run it, so no
        // worker is still starting up (a starting worker allocates its deque) while counting
        rayon::broadcast(|_| set_counted(true));
        let (n, ()) = count(|| {
            for _ in 0..50 {
                env.step(&a).unwrap();
            }
        });
        rayon::broadcast(|_| set_counted(false));
        assert_eq!(
            n, 0,
            "{n} allocations in 50 pool steps on {threads} threads"
        );
    });
}

/// One test (the pool parts count every worker of their pool, so nothing else may run in it).
#[test]
fn allocations() {
    assert_counter_works();
    stepping_allocates_nothing_on_the_articulated_backend();
    a_pool_step_allocates_nothing(1);
    a_pool_step_allocates_nothing(2);
}
