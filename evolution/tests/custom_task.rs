//! A task defined here, outside every library crate, runs end to end: validation (stability
//! rollout), π0 pretraining, stage-1 and stage-2 PPO evaluation all build it through its own
//! `TaskFactory`, and the policies they store are bound to it. The task is the hopper world
//! paying the torso's height instead of forward speed, under its own id `high_jump`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use evolution::progress::NoProgress;
use evolution::rl_evaluator::RlEvaluator;
use evolution::{Engine, EvolutionConfig, setup};
use physics::{Backend, SimError, Simulator};
use tasks::{
    BuiltinTask, EnvSpec, Observation, Task, TaskError, TaskFactory, TaskId, TaskKind, Transition,
};

struct HighJump {
    inner: Box<dyn Task>,
    spec: EnvSpec,
    steps: Arc<AtomicUsize>,
}

impl Task for HighJump {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        self.inner.reset(seed)
    }
    fn observation(&self) -> &Observation {
        self.inner.observation()
    }
    fn step(&mut self, action: &[f32]) -> Result<Transition, SimError> {
        self.steps.fetch_add(1, Ordering::Relaxed);
        let mut t = self.inner.step(action)?;
        t.reward = self.inner.sim().xpos()[1][2];
        Ok(t)
    }
    fn sim(&self) -> &dyn Simulator {
        self.inner.sim()
    }
}

/// Builds `HighJump` and counts what it built and stepped.
struct HighJumpTasks {
    hopper: BuiltinTask,
    made: AtomicUsize,
    steps: Arc<AtomicUsize>,
}

impl TaskFactory for HighJumpTasks {
    fn id(&self) -> TaskId {
        TaskId::custom("high_jump").unwrap()
    }
    fn make(&self, model: Arc<mjcf::Model>) -> Result<Box<dyn Task>, TaskError> {
        self.made.fetch_add(1, Ordering::Relaxed);
        let inner = self.hopper.make(model)?;
        let spec = EnvSpec {
            task: self.id(),
            ..inner.spec().clone()
        };
        Ok(Box::new(HighJump {
            inner,
            spec,
            steps: Arc::clone(&self.steps),
        }))
    }
}

fn config() -> EvolutionConfig {
    let mut c = EvolutionConfig {
        task: TaskId::custom("high_jump").unwrap(),
        islands: 1,
        island_size: 2,
        generations: 1,
        offspring: 2,
        ..Default::default()
    };
    c.fitness.proxy = evolution::config::ProxyKind::Reuse;
    c.fitness.pretrain_steps = 256;
    c.fitness.finetune_steps = 128;
    c.fitness.episodes = 1;
    c.fitness.horizon = 40;
    c.fitness.ppo.num_envs = 2;
    c.fitness.ppo.num_steps = 64;
    c.fitness.ppo.update_epochs = 1;
    c.fitness.ppo.num_minibatches = 2;
    c.validation.stability_steps = 10;
    c.evaluation.subprocess = false;
    c.evaluation.workers = 1;
    c
}

fn seeds() -> Vec<evolution::SeedDesign> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/seeds/hopper");
    setup::load_seeds(&dir)
        .unwrap()
        .into_iter()
        .take(2)
        .collect()
}

#[test]
fn a_task_defined_by_the_program_is_used_for_validation_training_and_evaluation() {
    let config = config();
    let tasks = Arc::new(HighJumpTasks {
        hopper: BuiltinTask::new(TaskKind::Hopper, Backend::Articulated)
            .with_horizon(config.fitness.horizon),
        made: AtomicUsize::new(0),
        steps: Arc::new(AtomicUsize::new(0)),
    });
    let evaluator = RlEvaluator::new(config.fitness.ppo.clone(), tasks.clone());
    let parts = setup::components_with(&config, tasks.clone(), Arc::new(evaluator)).unwrap();
    let out: PathBuf =
        std::env::temp_dir().join(format!("morphogen-custom-task-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut engine = Engine::create(config, &out, parts).unwrap();
    let state = engine.run(&seeds(), &NoProgress).unwrap().clone();

    assert_eq!(state.generation, 1);
    let all = engine.dir().read_individuals().unwrap();
    let accepted: Vec<_> = all.iter().filter(|i| i.accepted()).collect();
    assert!(!accepted.is_empty(), "nothing was accepted: {all:?}");
    // every task was this test's: the PPO trainer, the evaluations and the validator stepped it
    assert!(tasks.made.load(Ordering::Relaxed) >= 4);
    assert!(tasks.steps.load(Ordering::Relaxed) > 256);
    // and the stored policies are bound to it
    let pi0 = engine
        .dir()
        .load_policy(state.pi0.as_ref().unwrap())
        .unwrap();
    assert_eq!(pi0.meta.task, TaskId::custom("high_jump").unwrap());
    // (policies of individuals that left the islands are deleted: check the members')
    let mut members = 0;
    for ind in state.population.members() {
        let policy = engine
            .dir()
            .load_policy(ind.policy.as_ref().unwrap())
            .unwrap();
        assert_eq!(
            policy.meta.task.name(),
            "high_jump",
            "individual {}",
            ind.id
        );
        members += 1;
    }
    assert!(members > 0);
    // a factory for another task than the run's is refused when the run is assembled
    let wrong = Arc::new(BuiltinTask::new(TaskKind::Hopper, Backend::Articulated));
    let evaluator = RlEvaluator::new(Default::default(), wrong.clone());
    let err = setup::components_with(&engine.config().clone(), wrong, Arc::new(evaluator))
        .err()
        .unwrap();
    assert!(err.to_string().contains("builds the hopper task"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}
