//! Every task runs its starting robot and other robots from `assets/` end to end, on every
//! backend: reset, random actions for a while, finite observations of the declared sizes,
//! sensible rewards and progress.

use std::path::PathBuf;
use std::sync::Arc;

use physics::Backend;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tasks::{TaskKind, TaskOptions};

fn asset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("assets")
        .join(rel)
}

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = asset(rel);
    Arc::new(mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// Runs `steps` random control steps (with resets) and checks every observation and info.
fn run(kind: TaskKind, rel: &str, backend: Backend, steps: usize) -> (usize, f64) {
    let model = load(rel);
    let mut task = tasks::make(kind, model.clone(), backend, &TaskOptions::default())
        .unwrap_or_else(|e| panic!("{kind} on {rel} ({backend}): {e}"));
    let spec = task.spec().clone();
    assert_eq!(spec.action_dim, model.nu);
    assert_eq!(spec.graph.n_nodes, model.nbody() - 1);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    task.reset(11).unwrap();
    let mut episodes = 0;
    let mut max_distance = 0.0f64;
    let mut action = vec![0f32; spec.action_dim];
    for _ in 0..steps {
        for a in action.iter_mut() {
            *a = rng.random_range(-1.0..=1.0);
        }
        let t = task
            .step(&action)
            .unwrap_or_else(|e| panic!("{kind} on {rel} ({backend}): {e}"));
        let obs = task.observation();
        assert_eq!(obs.nodes.len(), spec.graph.n_nodes * spec.graph.node_dim);
        assert_eq!(obs.flat.len(), spec.flat_dim);
        assert!(obs.nodes.iter().chain(&obs.flat).all(|v| v.is_finite()));
        assert!(t.reward.is_finite() && t.info.distance.is_finite());
        assert!(t.info.distance >= t.info.forward_displacement.abs() - 1e-9);
        max_distance = max_distance.max(t.info.distance);
        if t.terminated || t.truncated {
            episodes += 1;
            task.reset(100 + episodes as u64).unwrap();
        }
    }
    (episodes, max_distance)
}

const CASES: &[(TaskKind, &str)] = &[
    (TaskKind::Hopper, "robots/hopper.xml"),
    (TaskKind::Hopper, "seeds/hopper/gym_hopper.xml"),
    (TaskKind::Hopper, "seeds/hopper/walker2d.xml"),
    (TaskKind::Hopper, "seeds/hopper/half_cheetah.xml"),
    (TaskKind::Hopper, "seeds/hopper/nge_hopper.xml"),
    (TaskKind::Hopper, "seeds/hopper/stick_foot.xml"),
    (TaskKind::Ant, "robots/ant.xml"),
    (TaskKind::Ant, "seeds/ant/gym_ant.xml"),
    (TaskKind::Ant, "seeds/ant/t2a_ant_two_segment.xml"),
    (TaskKind::Ant, "seeds/ant/hexapod.xml"),
    (TaskKind::Swimmer, "robots/swimmer.xml"),
    (TaskKind::Swimmer, "seeds/swimmer/swimmer3.xml"),
    (TaskKind::Swimmer, "seeds/swimmer/swimmer4.xml"),
    (TaskKind::Swimmer, "seeds/swimmer/swimmer5.xml"),
    (TaskKind::Gap, "robots/gap.xml"),
    (TaskKind::Gap, "robots/hopper.xml"),
    (TaskKind::Gap, "seeds/gap/gym_hopper_gap.xml"),
    (TaskKind::Gap, "seeds/gap/walker2d_gap.xml"),
    (TaskKind::Gap, "seeds/gap/half_cheetah_gap.xml"),
    (TaskKind::Gap, "seeds/gap/stick_foot_gap.xml"),
    (TaskKind::Gap, "seeds/hopper/gym_hopper.xml"),
];

fn run_all(backend: Backend) {
    for &(kind, rel) in CASES {
        let (episodes, dist) = run(kind, rel, backend, 300);
        eprintln!("{backend} {kind:8} {rel:40} episodes {episodes:3} max distance {dist:.3}");
    }
}

#[test]
fn every_task_runs_its_robots_on_the_articulated_backend() {
    run_all(Backend::Articulated);
}

#[cfg(feature = "rapier")]
#[test]
fn every_task_runs_its_robots_on_the_rapier_backend() {
    run_all(Backend::Rapier);
}
