//! Evaluations in child processes with a wall-clock budget. A thread cannot be stopped from
//! outside, so an in-process timeout would leave a hung evaluation running forever (the
//! OpenEvolve failure in `evo_frameworks.md` §2.5); a process can be killed. Each evaluation
//! spawns the worker command, sends the request on stdin, and waits for the response on
//! stdout until the budget runs out; then the child is killed and the candidate rejected with
//! the reason. A crash (non-zero exit, no answer) is a rejection too, with the tail of stderr.

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::worker::{WorkerRequest, WorkerResponse};
use super::{EvalRequest, EvalResult, Evaluator, PretrainRequest};

/// Runs every job in a fresh child process: `program args…`, speaking the
/// [`super::worker`] protocol.
#[derive(Debug, Clone)]
pub struct SubprocessEvaluator {
    /// The worker program.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<String>,
    /// Wall-clock budget of one evaluation.
    pub timeout: Duration,
    /// Wall-clock budget of pretraining π0 (`None`: unlimited).
    pub pretrain_timeout: Option<Duration>,
    /// Threads of each evaluation worker's pool (`RAYON_NUM_THREADS`; `None`: the worker's
    /// default, one per core). With one worker per core, 1 keeps the workers from competing
    /// for each other's cores. Pretraining π0 runs alone and keeps every core.
    pub threads: Option<usize>,
}

/// How a child process ended.
enum Outcome {
    Answer(String),
    Failed(String),
}

impl SubprocessEvaluator {
    fn run(&self, request: &WorkerRequest, timeout: Option<Duration>) -> Outcome {
        let body = match serde_json::to_string(request) {
            Ok(b) => b,
            Err(e) => return Outcome::Failed(format!("cannot encode the request: {e}")),
        };
        let mut cmd = Command::new(&self.program);
        if let (WorkerRequest::Evaluate(_), Some(n)) = (request, self.threads) {
            cmd.env("RAYON_NUM_THREADS", n.max(1).to_string());
        }
        // its own process group, so a timeout can kill whatever the worker started too
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let mut child = match cmd
            .args(&self.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
        {
            Ok(c) => c,
            Err(e) => {
                return Outcome::Failed(format!(
                    "cannot start worker {}: {e}",
                    self.program.display()
                ));
            }
        };
        // feed stdin and drain stdout/stderr on their own threads so no pipe can fill up and
        // block the child (or us)
        let stdin = child.stdin.take();
        let writer = std::thread::spawn(move || {
            if let Some(mut s) = stdin {
                let _ = s.write_all(body.as_bytes());
            }
        });
        // the drains report through channels so that a grandchild still holding a pipe open
        // after a kill can never make us wait (we stop listening after a grace period)
        let drain = |pipe: Option<Box<dyn Read + Send>>| {
            let (tx, rx) = std::sync::mpsc::channel::<String>();
            std::thread::spawn(move || {
                let mut buf = Vec::new();
                if let Some(mut p) = pipe {
                    let _ = p.read_to_end(&mut buf);
                }
                let _ = tx.send(String::from_utf8_lossy(&buf).into_owned());
            });
            rx
        };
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
        // std has no wait-with-timeout; poll try_wait (cheap: evaluations take seconds)
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break Some(status),
                Ok(None) => {}
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Outcome::Failed(format!("waiting for the worker failed: {e}"));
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
        let tail = |s: &str| {
            let t: Vec<&str> = s.lines().rev().take(5).collect();
            t.into_iter().rev().collect::<Vec<_>>().join(" | ")
        };
        match status {
            None => Outcome::Failed(format!(
                "evaluation exceeded its wall-clock budget of {:.0} s and was killed",
                timeout.map_or(0.0, |t| t.as_secs_f64())
            )),
            Some(s) if !s.success() && stdout.trim().is_empty() => Outcome::Failed(format!(
                "worker process failed ({s}){}",
                if stderr.trim().is_empty() {
                    String::new()
                } else {
                    format!(": {}", tail(&stderr))
                }
            )),
            Some(s) => {
                if stdout.trim().is_empty() {
                    Outcome::Failed(format!("worker process ({s}) gave no answer"))
                } else {
                    Outcome::Answer(stdout)
                }
            }
        }
    }
}

/// Sends SIGKILL to the worker's process group (the worker leads its own group). std has no
/// signal API and this is the only signal we send, so the system `kill` command does it;
/// where it is missing, the leader is still killed by `Child::kill`.
fn kill_group(pid: u32) {
    #[cfg(unix)]
    {
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{pid}")])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
    #[cfg(not(unix))]
    let _ = pid;
}

impl Evaluator for SubprocessEvaluator {
    fn pretrain(&self, req: &PretrainRequest) -> Result<PathBuf, String> {
        match self.run(&WorkerRequest::Pretrain(req.clone()), self.pretrain_timeout) {
            Outcome::Failed(e) => Err(e),
            Outcome::Answer(text) => match serde_json::from_str::<WorkerResponse>(&text) {
                Ok(WorkerResponse::Pretrain { result }) => result,
                Ok(WorkerResponse::Evaluate(r)) => Err(r
                    .error
                    .unwrap_or_else(|| "worker answered the wrong job".into())),
                Err(e) => Err(format!("worker answer is not valid: {e}")),
            },
        }
    }

    fn evaluate(&self, req: &EvalRequest) -> EvalResult {
        match self.run(&WorkerRequest::Evaluate(req.clone()), Some(self.timeout)) {
            Outcome::Failed(e) => EvalResult::failed(e),
            Outcome::Answer(text) => match serde_json::from_str::<WorkerResponse>(&text) {
                Ok(WorkerResponse::Evaluate(r)) => *r,
                Ok(WorkerResponse::Pretrain { .. }) => {
                    EvalResult::failed("worker answered the wrong job")
                }
                Err(e) => EvalResult::failed(format!("worker answer is not valid: {e}")),
            },
        }
    }
}
