//! The `morphogen` command-line tool: parses arguments, calls one library function per
//! subcommand, prints the result. All the work lives in the library crates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;

/// Design robot bodies: MJCF genotypes evolved by LLM or built-in operators, scored by PPO.
#[derive(Parser)]
#[command(name = "morphogen", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate MJCF files: one line per file, exit 1 if any failed.
    Check(cmd::check::Args),
    /// Print the canonical XML of an MJCF file.
    Canon(cmd::canon::Args),
    /// Print the structure tree of an MJCF file (as used in LLM prompts).
    Tree(cmd::tree::Args),
    /// Replay a MuJoCo reference rollout and compare our simulation with it.
    Crosscheck(cmd::crosscheck::Args),
    /// Measure throughput.
    Bench(cmd::bench::Args),
    /// Roll out a policy (or random/zero actions) and write the trajectory as JSON.
    Rollout(cmd::rollout::Args),
    /// Train a controller with PPO.
    Train(cmd::train::Args),
    /// Evaluate a trained controller.
    Eval(cmd::eval::Args),
    /// Run a trained controller in real MuJoCo beside our simulator (needs MORPHOGEN_PYTHON).
    ReplayMujoco(cmd::replay_mujoco::Args),
    /// Tree edit distance between two robots, or between bracket-notation trees on stdin.
    Ted(cmd::ted::Args),
    /// Pairwise structural (TED) and parameter (JSD) diversity of a set of robots.
    Diversity(cmd::diversity::Args),
    /// Evolve robot morphologies (the main job).
    Evolve(cmd::evolve::Args),
    /// Retrain a run's top designs from scratch over several seeds.
    Final(cmd::final_eval::Args),
    /// How well the proxy fitness ranks designs compared with training from scratch.
    Calibrate(Box<cmd::calibrate::Args>),
    /// Compare operators under the same evaluation budget.
    Experiment(Box<cmd::experiment::Args>),
    /// Write plots, morphology pictures and a Markdown report for a run.
    Report(cmd::report::Args),
    /// Write a self-contained HTML viewer for a run, a robot or a trajectory.
    View(cmd::view::Args),
    /// Internal: serve one training job of a final evaluation on stdin/stdout.
    #[command(hide = true)]
    TrainWorker,
}

fn main() -> ExitCode {
    restore_default_sigpipe();
    let cli = Cli::parse();
    // a worker keeps the default actions (it is killed with its group) and its threads for work
    let worker = match &cli.command {
        Command::Evolve(args) => args.is_worker(),
        Command::TrainWorker => true,
        _ => false,
    };
    if !worker {
        stop_workers_on_interrupt();
    }
    let result = match cli.command {
        Command::Check(args) => cmd::check::run(args),
        Command::Canon(args) => cmd::canon::run(args),
        Command::Tree(args) => cmd::tree::run(args),
        Command::Crosscheck(args) => cmd::crosscheck::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Rollout(args) => cmd::rollout::run(args),
        Command::Train(args) => cmd::train::run(args),
        Command::Eval(args) => cmd::eval::run(args),
        Command::ReplayMujoco(args) => cmd::replay_mujoco::run(args),
        Command::Ted(args) => cmd::ted::run(args),
        Command::Diversity(args) => cmd::diversity::run(args),
        Command::Evolve(args) => cmd::evolve::run(args),
        Command::Final(args) => cmd::final_eval::run(args),
        Command::Calibrate(args) => cmd::calibrate::run(*args),
        Command::Experiment(args) => cmd::experiment::run(*args),
        Command::Report(args) => cmd::report::run(args),
        Command::View(args) => cmd::view::run(args),
        Command::TrainWorker => cmd::final_eval::serve_training(),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            if is_broken_pipe(&err) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// Rust ignores SIGPIPE, so `println!` panics when stdout is a closed pipe
/// (`morphogen canon x.xml | head`). Command-line tools conventionally die quietly instead;
/// restoring the default action does that for every subcommand at once.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread exists; installing SIG_DFL for
    // SIGPIPE has no other effect on the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Ctrl-C (SIGINT), SIGTERM and SIGHUP stop this process's workers before it exits: local
/// evaluation workers lead their own process groups (so a timeout can kill what they started),
/// so the terminal's SIGINT does not reach them, and cluster jobs live outside the machine.
/// A thread waits for the signal, kills every worker group and cancels the run's cluster jobs
/// ([`evolution::evaluate::process::interrupt`]), then exits with 128 + the signal number as
/// the default action would. A run directory is consistent at every moment (checkpoints are
/// atomic), so `--resume` continues from the last finished generation.
fn stop_workers_on_interrupt() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        // the handlers are installed by the thread that waits for them: if either cannot be
        // had, the default actions stay (and the kernel's death signal still ends workers)
        let waiter = std::thread::Builder::new()
            .name("signals".into())
            .spawn(|| {
                let Ok(mut signals) =
                    signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
                else {
                    return;
                };
                if let Some(sig) = signals.forever().next() {
                    evolution::evaluate::process::interrupt();
                    std::process::exit(128 + sig);
                }
            });
        drop(waiter);
    }
}

/// `morphogen canon x.xml | head` must not report an error when the pipe closes.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
