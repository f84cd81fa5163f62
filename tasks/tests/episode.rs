//! Episodes on real simulations: the same seed reproduces an episode bit for bit, reset noise
//! stays in its range, the return decomposes as T2A's identity says, termination happens exactly
//! when a bound is crossed, and the relative height bounds reproduce T2A's absolute ones on T2A's
//! own robots.

use std::path::PathBuf;
use std::sync::Arc;

use physics::Backend;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tasks::{Setup, Task, TaskKind, TaskOptions};

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(rel);
    Arc::new(mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

const STARTING: [(TaskKind, &str); 4] = [
    (TaskKind::Hopper, "robots/hopper.xml"),
    (TaskKind::Ant, "robots/ant.xml"),
    (TaskKind::Swimmer, "robots/swimmer.xml"),
    (TaskKind::Gap, "robots/gap.xml"),
];

/// Observations and rewards of one episode prefix under seeded random actions.
fn episode(
    kind: TaskKind,
    rel: &str,
    backend: Backend,
    seed: u64,
    steps: usize,
) -> Vec<(Vec<f32>, f64, bool)> {
    let mut task = tasks::make(kind, load(rel), backend, &TaskOptions::default()).unwrap();
    task.reset(seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut out = vec![(task.observation().flat.clone(), 0.0, false)];
    let mut a = vec![0f32; task.spec().action_dim];
    for _ in 0..steps {
        a.iter_mut().for_each(|u| *u = rng.random_range(-1.0..=1.0));
        let t = task.step(&a).unwrap();
        let mut row = task.observation().flat.clone();
        row.extend_from_slice(&task.observation().nodes);
        out.push((row, t.reward, t.terminated || t.truncated));
        if t.terminated || t.truncated {
            break;
        }
    }
    out
}

#[test]
fn same_seed_same_episode_and_other_seeds_differ() {
    for backend in Backend::ALL {
        for (kind, rel) in STARTING {
            let a = episode(kind, rel, backend, 5, 150);
            let b = episode(kind, rel, backend, 5, 150);
            assert_eq!(a, b, "{kind} on {backend}: same seed, different episode");
            let c = episode(kind, rel, backend, 6, 150);
            assert_ne!(
                a[0].0, c[0].0,
                "{kind} on {backend}: seeds 5 and 6 give the same reset state"
            );
        }
    }
}

#[test]
fn reset_noise_stays_within_its_range_and_is_used() {
    for (kind, rel) in STARTING {
        let (setup, sim) = Setup::new(
            kind,
            load(rel),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap();
        let noise = setup.params.reset_noise;
        let mut task = tasks::LocomotionTask::new(setup.clone(), sim);
        let mut max_dev = 0.0f64;
        for seed in 0..200 {
            task.reset(seed).unwrap();
            let (qpos, qvel) = (task.sim().qpos(), task.sim().qvel());
            for (i, (&q, &r)) in qpos.iter().zip(&setup.ref_qpos).enumerate() {
                let dev = (q - r).abs();
                if kind == TaskKind::Ant && i < 7 {
                    // Free joint: z is set exactly (T2A: z := 0.4) and the quaternion is renormalised.
                    if i == 2 {
                        assert_eq!(q, r);
                    }
                    continue;
                }
                assert!(
                    dev <= noise,
                    "{kind} seed {seed}: qpos[{i}] off by {dev} > {noise}"
                );
                max_dev = max_dev.max(dev);
            }
            for (i, &v) in qvel.iter().enumerate() {
                assert!(v.abs() <= noise, "{kind} seed {seed}: qvel[{i}] = {v}");
            }
            if kind == TaskKind::Ant {
                let q = &qpos[3..7];
                let n: f64 = q.iter().map(|v| v * v).sum();
                assert!((n - 1.0).abs() < 1e-12);
            }
        }
        assert!(
            max_dev > 0.9 * noise,
            "{kind}: noise never came near its range ({max_dev} of {noise})"
        );
    }
}

#[test]
fn return_is_forward_displacement_over_dt_plus_alive_minus_ctrl() {
    for (kind, rel) in STARTING {
        let mut task = tasks::make(
            kind,
            load(rel),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap();
        let dt = task.spec().control_dt;
        task.reset(3).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut a = vec![0f32; task.spec().action_dim];
        let (mut ret, mut alive, mut ctrl) = (0.0, 0.0, 0.0);
        let mut last = None;
        for _ in 0..400 {
            a.iter_mut().for_each(|u| *u = rng.random_range(-1.5..=1.5));
            let t = task.step(&a).unwrap();
            ret += t.reward;
            alive += t.info.alive_bonus;
            ctrl += t.info.ctrl_cost;
            // The control cost is weight · mean(u²) of the action as given.
            let mean_sq: f64 =
                a.iter().map(|&u| f64::from(u).powi(2)).sum::<f64>() / a.len() as f64;
            let w = tasks::definition(kind).ctrl_cost_weight;
            assert!((t.info.ctrl_cost - w * mean_sq).abs() < 1e-15);
            last = Some(t);
            if t.terminated || t.truncated {
                break;
            }
        }
        let t = last.unwrap();
        let expected = t.info.forward_displacement / dt + alive - ctrl;
        assert!(
            (ret - expected).abs() < 1e-6 * (1.0 + ret.abs()),
            "{kind}: return {ret}, identity {expected}"
        );
        let bonus = tasks::definition(kind).alive_bonus;
        assert!((alive - bonus * t.info.steps as f64).abs() < 1e-9);
    }
}

#[test]
fn hopper_terminates_exactly_when_it_leaves_its_bounds() {
    for backend in Backend::ALL {
        let (setup, sim) = Setup::new(
            TaskKind::Hopper,
            load("seeds/hopper/gym_hopper.xml"),
            backend,
            &TaskOptions::default(),
        )
        .unwrap();
        let (lo, hi) = setup.health.height.unwrap();
        let max_tilt = setup.health.max_tilt.unwrap();
        let mut task = tasks::LocomotionTask::new(setup.clone(), sim);
        let mut terminations = 0;
        for seed in 0..5 {
            task.reset(seed).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut a = vec![0f32; 3];
            for _ in 0..1000 {
                a.iter_mut().for_each(|u| *u = rng.random_range(-1.0..=1.0));
                let t = task.step(&a).unwrap();
                let sim = task.sim();
                let h = sim.xpos()[1][2] - setup.ground_ref;
                let pitch = sim.qpos()[2] - sim.model().qpos0[2];
                let inside = lo < h && h < hi && pitch.abs() < max_tilt;
                assert_eq!(
                    t.terminated, !inside,
                    "h = {h} in ({lo}, {hi}), pitch = {pitch}"
                );
                if t.terminated {
                    terminations += 1;
                    break;
                }
            }
        }
        assert!(
            terminations >= 3,
            "random actions should topple the hopper ({backend})"
        );
    }
}

#[test]
fn relative_height_bounds_reproduce_t2a_absolute_bounds_on_t2a_robots() {
    let bounds = |kind, rel| {
        let (s, _) = Setup::new(
            kind,
            load(rel),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap();
        let (lo, hi) = s.health.height.unwrap();
        (
            s.ground_ref + lo,
            s.ground_ref + hi,
            s.standing_height,
            s.health.max_tilt.unwrap().to_degrees(),
        )
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    // Hopper: T2A (0.7, 2.0); ours keeps 2.0 and lowers the floor to 0.6 · L = 0.42.
    let (lo, hi, l, tilt) = bounds(TaskKind::Hopper, "robots/hopper.xml");
    assert!(
        close(l, 0.70) && close(lo, 0.42) && close(hi, 2.0) && close(tilt, 20.0),
        "{lo} {hi} {l}"
    );
    // Gap: T2A (1.0, 2.0) with the platforms at 0.5.
    let (lo, hi, _, tilt) = bounds(TaskKind::Gap, "robots/gap.xml");
    assert!(
        close(lo, 1.0) && close(hi, 2.0) && close(tilt, 20.0),
        "{lo} {hi}"
    );
    // Ant: T2A (0, 2.0), torso placed at 0.4.
    let (lo, hi, l, tilt) = bounds(TaskKind::Ant, "robots/ant.xml");
    assert!(
        close(lo, 0.0) && close(hi, 2.0) && close(l, 0.25) && close(tilt, 60.0),
        "{lo} {hi} {l}"
    );
    // T2A's literal rule is available.
    let opts = TaskOptions {
        height_bounds: Some(tasks::HeightBounds::Absolute { min: 0.7, max: 2.0 }),
        ..TaskOptions::default()
    };
    let (s, _) = Setup::new(
        TaskKind::Hopper,
        load("robots/hopper.xml"),
        Backend::Articulated,
        &opts,
    )
    .unwrap();
    assert_eq!(s.health.height, Some((0.7, 2.0)));
}

#[test]
fn a_robot_written_for_the_floor_is_lifted_onto_the_platform() {
    // The gym hopper's foot is 4 cm above z = 0; on the gap task the platform top is at 0.5.
    let (s, sim) = Setup::new(
        TaskKind::Gap,
        load("seeds/hopper/gym_hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    assert_eq!(s.ground_ref, 0.5);
    let lift = s.ref_qpos[1] - s.model.qpos0[1];
    assert!((lift - 0.5).abs() < 1e-9, "lifted by {lift}");
    let mut task = tasks::LocomotionTask::new(s.clone(), sim);
    task.reset(0).unwrap();
    assert!(task.sim().xpos()[1][2] > 1.7);
}
