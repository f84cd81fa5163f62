//! PPO learns: on the hopper task's starting robot, ~100 k steps of training raise the mean
//! episode length and return clearly above a random policy's (both measured here, with the
//! same evaluation seeds).

mod common;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rl::evaluate::{EpisodeResult, EvalStats, episode_seed};
use rl::{Flow, PolicyKind, PpoConfig, evaluate_robot, train_new};

const EPISODES: usize = 16;
const EVAL_SEED: u64 = 2024;

/// Uniformly random actions in [−1, 1] (the ctrlrange of every motor of the robot).
fn random_policy(robot: &rl::RobotSetup) -> EvalStats {
    let mut tasks = robot.tasks(1).expect("task");
    let task = &mut tasks[0];
    let nu = task.spec().action_dim;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut episodes = Vec::new();
    for j in 0..EPISODES {
        task.reset(episode_seed(EVAL_SEED, j)).expect("reset");
        let mut ret = 0.0;
        loop {
            let a: Vec<f32> = (0..nu).map(|_| rng.random_range(-1.0f32..=1.0)).collect();
            let t = task.step(&a).expect("step");
            ret += t.reward;
            if t.terminated || t.truncated {
                episodes.push(EpisodeResult {
                    episode_return: ret,
                    distance: t.info.distance,
                    forward_displacement: t.info.forward_displacement,
                    length: t.info.steps,
                    unstable: false,
                });
                break;
            }
        }
    }
    EvalStats::from_episodes(episodes)
}

fn learns(kind: PolicyKind, steps: u64) {
    let robot = common::hopper();
    let random = random_policy(&robot);
    let config = PpoConfig::default();
    let (policy, report) = train_new(&robot, kind, &config, steps, 1, &mut |_, _| {
        Ok(Flow::Continue)
    })
    .expect("training runs");
    assert!(report.steps >= steps);
    let trained = evaluate_robot(&policy, &robot, EPISODES, 8, EVAL_SEED).expect("evaluates");
    eprintln!(
        "{kind}: random policy: return {:.1} ± {:.1}, length {:.1}; trained ({} steps): return \
         {:.1} ± {:.1}, length {:.1}, distance {:.2}",
        random.return_mean,
        random.return_std,
        random.length_mean,
        report.steps,
        trained.return_mean,
        trained.return_std,
        trained.length_mean,
        trained.distance_mean
    );
    assert!(
        trained.length_mean >= 2.0 * random.length_mean,
        "episode length {:.1} is not clearly above random's {:.1}",
        trained.length_mean,
        random.length_mean
    );
    assert!(
        trained.return_mean >= 2.0 * random.return_mean,
        "return {:.1} is not clearly above random's {:.1}",
        trained.return_mean,
        random.return_mean
    );
}

#[test]
fn mlp_ppo_beats_random_on_hopper() {
    learns(PolicyKind::Mlp, 100_000);
}

#[test]
fn graph_ppo_beats_random_on_hopper() {
    learns(PolicyKind::Graph, 100_000);
}
