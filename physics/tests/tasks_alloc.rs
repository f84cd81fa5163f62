//! The task layer allocates nothing per step: a control step of a task costs exactly the
//! allocations of its `frame_skip` simulator steps (zero on the articulated backend, which
//! allocates nothing per step itself), and a pool step (on 1 or 2 threads) adds none.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use physics::tasks::{self, TaskOptions, VecEnv, VecEnvOptions};
use physics::{Backend, TaskKind};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(rel);
    Arc::new(mjcf::parse_file(&path).unwrap())
}

fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let r = f();
    (ALLOCATIONS.load(Ordering::Relaxed) - before, r)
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
        let (n, ()) = count(|| {
            for _ in 0..50 {
                env.step(&a).unwrap();
            }
        });
        assert_eq!(
            n, 0,
            "{n} allocations in 50 pool steps on {threads} threads"
        );
    });
}

/// One test (the allocation counter is process-wide, so nothing may run beside it).
#[test]
fn allocations() {
    stepping_allocates_nothing_on_the_articulated_backend();
    a_pool_step_allocates_nothing(1);
    a_pool_step_allocates_nothing(2);
}
