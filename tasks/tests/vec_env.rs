//! The vectorized pool: identical results on 1 and 2 threads, auto-reset, episode statistics
//! equal to stepping the same episodes one task at a time.

use std::path::PathBuf;
use std::sync::Arc;

use physics::Backend;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tasks::{EpisodeStats, TaskKind, TaskOptions, VecEnv, VecEnvOptions};

fn load(rel: &str) -> Arc<mjcf::Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(rel);
    Arc::new(mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// Everything a pool produced over a run.
#[derive(Debug, PartialEq)]
struct Record {
    nodes: Vec<Vec<f32>>,
    flat: Vec<Vec<f32>>,
    rewards: Vec<Vec<f64>>,
    done: Vec<Vec<(bool, bool)>>,
    episodes: Vec<EpisodeStats>,
    actions: Vec<Vec<f32>>,
}

fn run_pool(kind: TaskKind, rel: &str, backend: Backend, threads: usize, steps: usize) -> Record {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let opts = VecEnvOptions {
            n_envs: 5,
            seed: 42,
        };
        let mut env =
            VecEnv::new(kind, load(rel), backend, &TaskOptions::default(), &opts).unwrap();
        let n = env.n_envs() * env.spec().action_dim;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut rec = Record {
            nodes: vec![env.obs_nodes().to_vec()],
            flat: vec![env.obs_flat().to_vec()],
            rewards: vec![],
            done: vec![],
            episodes: vec![],
            actions: vec![],
        };
        for _ in 0..steps {
            let a: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..=1.0)).collect();
            env.step(&a).unwrap();
            rec.nodes.push(env.obs_nodes().to_vec());
            rec.flat.push(env.obs_flat().to_vec());
            rec.rewards.push(env.rewards().to_vec());
            rec.done.push(
                env.terminated()
                    .iter()
                    .copied()
                    .zip(env.truncated().iter().copied())
                    .collect(),
            );
            rec.episodes.extend(env.drain_episodes());
            rec.actions.push(a);
        }
        rec
    })
}

#[test]
fn one_and_two_threads_give_identical_runs() {
    for backend in Backend::ALL {
        for (kind, rel) in [
            (TaskKind::Hopper, "seeds/hopper/gym_hopper.xml"),
            (TaskKind::Ant, "robots/ant.xml"),
        ] {
            let one = run_pool(kind, rel, backend, 1, 150);
            let two = run_pool(kind, rel, backend, 2, 150);
            assert!(
                !one.episodes.is_empty(),
                "{kind}: some episodes should end in 150 random steps"
            );
            assert_eq!(one, two, "{kind} on {backend}: 1 and 2 threads differ");
        }
    }
}

#[test]
fn episodes_match_stepping_one_task_with_the_same_seed_and_actions() {
    let rec = run_pool(
        TaskKind::Hopper,
        "seeds/hopper/gym_hopper.xml",
        Backend::Articulated,
        2,
        200,
    );
    let model = load("seeds/hopper/gym_hopper.xml");
    let mut checked = 0;
    for env in 0..5 {
        // The env's episode seeds are its own ChaCha8 stream.
        let mut stream = ChaCha8Rng::seed_from_u64(42);
        stream.set_stream(env as u64);
        let first_seed = stream.next_u64();
        let mut task = tasks::make(
            TaskKind::Hopper,
            model.clone(),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap();
        task.reset(first_seed).unwrap();
        assert_eq!(
            task.observation().flat,
            rec.flat[0][env * 11..(env + 1) * 11]
        );
        let mut ret = 0.0;
        for (t, actions) in rec.actions.iter().enumerate() {
            let tr = task.step(&actions[env * 3..(env + 1) * 3]).unwrap();
            ret += tr.reward;
            assert_eq!(tr.reward, rec.rewards[t][env]);
            if tr.terminated || tr.truncated {
                let ep = rec
                    .episodes
                    .iter()
                    .find(|e| e.env == env)
                    .expect("the pool reported the episode");
                assert_eq!(ep.seed, first_seed);
                assert_eq!(ep.length, tr.info.steps);
                assert_eq!(ep.episode_return, ret);
                assert_eq!(ep.distance, tr.info.distance);
                assert_eq!(
                    (ep.terminated, ep.truncated, ep.unstable),
                    (tr.terminated, tr.truncated, false)
                );
                // After the auto-reset the pool shows the next episode, seeded from the stream.
                task.reset(stream.next_u64()).unwrap();
                assert_eq!(
                    task.observation().flat,
                    rec.flat[t + 1][env * 11..(env + 1) * 11]
                );
                checked += 1;
                break;
            }
        }
    }
    assert!(checked >= 3, "{checked}");
}

#[test]
fn final_observation_is_the_last_of_the_ended_episode() {
    let opts = VecEnvOptions { n_envs: 3, seed: 1 };
    let mut env = VecEnv::new(
        TaskKind::Hopper,
        load("robots/hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
        &opts,
    )
    .unwrap();
    let mut single = tasks::make(
        TaskKind::Hopper,
        load("robots/hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    let mut stream = ChaCha8Rng::seed_from_u64(1);
    single.reset(stream.next_u64()).unwrap();
    let a = vec![0.3f32; 3];
    for _ in 0..1000 {
        env.step(&a).unwrap();
        let t = single.step(&a[..1]).unwrap();
        if t.terminated || t.truncated {
            assert!(env.terminated()[0] || env.truncated()[0]);
            assert_eq!(
                &env.final_obs_flat()[..env.spec().flat_dim],
                &single.observation().flat[..]
            );
            let nd = env.spec().graph.n_nodes * env.spec().graph.node_dim;
            assert_eq!(
                &env.final_obs_nodes()[..nd],
                &single.observation().nodes[..]
            );
            assert_ne!(
                &env.obs_flat()[..env.spec().flat_dim],
                &single.observation().flat[..]
            );
            return;
        }
    }
    panic!("the hopper never ended an episode");
}

#[test]
fn malformed_input_is_an_error() {
    let mut env = VecEnv::new(
        TaskKind::Hopper,
        load("robots/hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
        &VecEnvOptions::default(),
    )
    .unwrap();
    assert!(env.step(&[0.0; 3]).is_err());
    let mut a = vec![0.0f32; env.n_envs()];
    a[2] = f32::NAN;
    assert!(env.step(&a).is_err());
    let zero = VecEnvOptions { n_envs: 0, seed: 0 };
    assert!(
        VecEnv::new(
            TaskKind::Hopper,
            load("robots/hopper.xml"),
            Backend::Articulated,
            &TaskOptions::default(),
            &zero
        )
        .is_err()
    );
    // Tasks with different specs cannot share a pool.
    let a = tasks::make(
        TaskKind::Hopper,
        load("robots/hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    let b = tasks::make(
        TaskKind::Hopper,
        load("seeds/hopper/gym_hopper.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    assert!(VecEnv::from_tasks(vec![a, b], 0).is_err());
}

#[test]
fn a_task_steps_only_after_reset() {
    let mut t = tasks::make(
        TaskKind::Swimmer,
        load("robots/swimmer.xml"),
        Backend::Articulated,
        &TaskOptions::default(),
    )
    .unwrap();
    assert!(t.step(&[0.0]).is_err());
    t.reset(0).unwrap();
    assert!(t.step(&[0.0]).is_ok());
    assert!(t.step(&[0.0, 1.0]).is_err());
    assert!(t.step(&[f32::INFINITY]).is_err());
    // The swimmer only ends by the horizon.
    let short = TaskOptions {
        horizon: 5,
        ..TaskOptions::default()
    };
    let mut t = tasks::make(
        TaskKind::Swimmer,
        load("robots/swimmer.xml"),
        Backend::Articulated,
        &short,
    )
    .unwrap();
    t.reset(0).unwrap();
    for i in 1..=5 {
        let tr = t.step(&[1.0]).unwrap();
        assert!(!tr.terminated);
        assert_eq!(tr.truncated, i == 5);
    }
    assert!(t.step(&[1.0]).is_err());
}
