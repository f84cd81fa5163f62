//! Child processes that never outlive their run. Every worker (a local evaluation worker, or
//! the `srun` client of a cluster job) is started here:
//!
//! * in a process group of its own, so a timeout or an interrupt kills the worker and
//!   whatever it started;
//! * on Linux with a death signal (`PR_SET_PDEATHSIG`): when the engine dies, even by SIGKILL,
//!   the kernel signals the worker, so a killed run leaves no worker racing a resumed one for
//!   the same policy file;
//! * with its thread budget (`RAYON_NUM_THREADS`; rayon is the only thread pool a worker has —
//!   burn's flex backend and gemm run on it too), so `workers` workers on `cores` cores start
//!   `cores ÷ workers` threads each instead of `cores` each;
//! * registered while it runs, so [`interrupt`] (called by the binary on Ctrl-C or SIGTERM)
//!   can kill every worker group and run the executors' cancel hooks (`scancel`).
//!
//! The death signal is tied to the thread that started the child: a worker must be waited
//! for by the thread that spawned it ([`run`] does exactly that).

use std::collections::BTreeSet;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

/// A worker program and what it may use.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerCommand {
    /// The program.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<String>,
    /// Threads of the worker's rayon pool (`RAYON_NUM_THREADS`); `None`: inherited.
    pub threads: Option<usize>,
    /// The signal the worker gets when the engine dies (Linux): SIGKILL for a worker that
    /// holds nothing but its own computation, SIGTERM for a client such as `srun` that
    /// forwards it to the job it runs.
    pub death_signal: DeathSignal,
}

/// The signal a worker receives when its engine dies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeathSignal {
    /// Killed at once.
    #[default]
    Kill,
    /// Asked to terminate (it may clean up, e.g. cancel its cluster job).
    Terminate,
}

impl WorkerCommand {
    /// `program args…` with inherited threads and SIGKILL on the engine's death.
    pub fn new(program: impl Into<PathBuf>, args: Vec<String>) -> Self {
        WorkerCommand {
            program: program.into(),
            args,
            threads: None,
            death_signal: DeathSignal::Kill,
        }
    }
}

/// How a finished child ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// The exit status; `None` when it ran out of its budget and was killed.
    pub status: Option<ExitStatus>,
    /// Everything it wrote on stdout.
    pub stdout: String,
    /// Everything it wrote on stderr.
    pub stderr: String,
}

impl Finished {
    /// The last `n` lines of stderr joined with ` | ` (for rejection reasons).
    pub fn stderr_tail(&self, n: usize) -> String {
        let t: Vec<&str> = self.stderr.lines().rev().take(n).collect();
        t.into_iter().rev().collect::<Vec<_>>().join(" | ")
    }
}

/// Process groups of the workers running now.
static LIVE: Mutex<BTreeSet<u32>> = Mutex::new(BTreeSet::new());
/// Set by [`interrupt`]: no new worker starts after it.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// What [`interrupt`] cancels besides the local workers.
static HOOKS: Mutex<Vec<Weak<dyn Cancel>>> = Mutex::new(Vec::new());

/// Something that holds work outside this process (cluster jobs) and can cancel it.
pub trait Cancel: Send + Sync {
    /// Cancels everything this holds (called once, from [`interrupt`]).
    fn cancel(&self);
}

/// Registers `hook` to be cancelled by [`interrupt`] for as long as it lives.
pub fn on_interrupt(hook: &Arc<dyn Cancel>) {
    if let Ok(mut hooks) = HOOKS.lock() {
        hooks.retain(|h| h.strong_count() > 0);
        hooks.push(Arc::downgrade(hook));
    }
}

/// Whether [`interrupt`] has been called.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Stops all work of this process before it exits: runs every cancel hook (cluster jobs),
/// then kills every running worker's process group. No worker starts afterwards. Call it
/// from a signal-handling thread (the `morphogen` binary does on SIGINT, SIGTERM and SIGHUP),
/// then exit.
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
    let hooks: Vec<Arc<dyn Cancel>> = HOOKS
        .lock()
        .map(|h| h.iter().filter_map(Weak::upgrade).collect())
        .unwrap_or_default();
    for h in hooks {
        h.cancel();
    }
    let live: Vec<u32> = LIVE
        .lock()
        .map(|l| l.iter().copied().collect())
        .unwrap_or_default();
    for pid in live {
        kill_group(pid);
    }
}

/// Keeps a worker's group in [`LIVE`] while it runs.
struct Registered(u32);

impl Registered {
    fn new(pid: u32) -> Self {
        if let Ok(mut l) = LIVE.lock() {
            l.insert(pid);
        }
        Registered(pid)
    }
}

impl Drop for Registered {
    fn drop(&mut self) {
        if let Ok(mut l) = LIVE.lock() {
            l.remove(&self.0);
        }
    }
}

/// The [`Command`] for a worker: own process group, death signal, thread budget.
fn command(worker: &WorkerCommand) -> Command {
    let mut cmd = Command::new(&worker.program);
    cmd.args(&worker.args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(n) = worker.threads {
        cmd.env("RAYON_NUM_THREADS", n.max(1).to_string());
    }
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    #[cfg(target_os = "linux")]
    set_death_signal(&mut cmd, worker.death_signal);
    cmd
}

#[cfg(target_os = "linux")]
fn set_death_signal(cmd: &mut Command, signal: DeathSignal) {
    use std::os::unix::process::CommandExt;
    let sig = match signal {
        DeathSignal::Kill => libc::SIGKILL,
        DeathSignal::Terminate => libc::SIGTERM,
    };
    // SAFETY: getpid is async-signal-safe and called before the fork.
    let engine = unsafe { libc::getpid() };
    // SAFETY: the closure runs in the forked child before exec and calls only the
    // async-signal-safe prctl and getppid; it allocates nothing on success.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, sig as libc::c_ulong, 0, 0, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // the engine may have died between fork and prctl: then nobody is waiting
            if libc::getppid() != engine {
                return Err(std::io::Error::other("the engine exited"));
            }
            Ok(())
        });
    }
}

/// Sends SIGKILL to a worker's process group (the worker leads its own group).
fn kill_group(pid: u32) {
    #[cfg(unix)]
    if let Ok(pid) = libc::pid_t::try_from(pid) {
        // SAFETY: kill has no memory-safety preconditions; a negative pid names a group.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
    }
    #[cfg(not(unix))]
    let _ = pid;
}

/// Reads a pipe to its end on its own thread; the answer comes through a channel, so a
/// grandchild still holding the pipe open after a kill can never make the caller wait.
fn drain(pipe: Option<Box<dyn Read + Send>>) -> std::sync::mpsc::Receiver<String> {
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        let mut buf = Vec::new();
        if let Some(mut p) = pipe {
            let _ = p.read_to_end(&mut buf);
        }
        let _ = tx.send(String::from_utf8_lossy(&buf).into_owned());
    });
    rx
}

/// Runs `worker` with `input` on its stdin and waits until it exits or `timeout` runs out;
/// then its whole process group is killed. `Err` only when it could not be started or waited
/// for (the reason, for a rejection).
pub fn run(
    worker: &WorkerCommand,
    input: &str,
    timeout: Option<Duration>,
) -> Result<Finished, String> {
    if interrupted() {
        return Err("the run was interrupted".into());
    }
    let mut child = command(worker)
        .spawn()
        .map_err(|e| format!("cannot start worker {}: {e}", worker.program.display()))?;
    let _live = Registered::new(child.id());
    // feed stdin and drain stdout/stderr on their own threads so no pipe can fill up and
    // block the child (or us)
    let stdin = child.stdin.take();
    let body = input.to_string();
    let writer = std::thread::spawn(move || {
        if let Some(mut s) = stdin {
            let _ = s.write_all(body.as_bytes());
        }
    });
    let out = drain(
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    );
    let start = Instant::now();
    // std has no wait-with-timeout; poll try_wait (cheap: jobs take seconds)
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) => {}
            Err(e) => {
                kill_group(child.id());
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("waiting for the worker failed: {e}"));
            }
        }
        if timeout.is_some_and(|t| start.elapsed() >= t) {
            kill_group(child.id());
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let grace = Duration::from_secs(2);
    let stdout = out.recv_timeout(grace).unwrap_or_default();
    let stderr = err.recv_timeout(grace).unwrap_or_default();
    if status.is_some() {
        let _ = writer.join();
    }
    Ok(Finished {
        status,
        stdout,
        stderr,
    })
}

/// Threads for each of `workers` parallel workers on this machine: cores ÷ workers, at
/// least one.
pub fn threads_per_worker(workers: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (cores / workers.max(1)).max(1)
}
