//! A real llama.cpp server for tests and offline use: `python -c <tests/llm/serve.py>` from the
//! prebuilt `xllamacpp` wheel, on 127.0.0.1 at a free port, with the model you give it (a random
//! GGUF from [`make_random_gguf`], SmolLM2-135M as `tests/llm/setup.sh` fetches it, or any GGUF).
//!
//! [`LocalServer::start`] returns once `/health` answers 200; dropping the [`LocalServer`] kills
//! the process, and the script itself exits if its parent dies, so no server outlives its user.
//! Which interpreter and model to use is the caller's choice; the tests find them with the
//! workspace's `testkit` crate (`MORPHOGEN_PYTHON`, `MORPHOGEN_SMOLLM2_GGUF`).

use std::collections::{BTreeMap, VecDeque};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::key::ApiKey;

/// The server script (also usable by hand: `python tests/llm/serve.py MODEL --port 8080`).
pub const SERVE_SCRIPT: &str = include_str!("../../../tests/llm/serve.py");
/// The random-GGUF writer (`python tests/llm/make_random_gguf.py OUT [SEED]`).
pub const RANDOM_GGUF_SCRIPT: &str = include_str!("../../../tests/llm/make_random_gguf.py");

/// Lines of the server's stderr kept for error messages.
const STDERR_TAIL_LINES: usize = 40;

/// A local server problem.
#[derive(Debug, Error)]
pub enum LocalServerError {
    /// The interpreter could not be started.
    #[error("cannot run {python}: {message}")]
    Spawn {
        /// Interpreter path.
        python: String,
        /// The OS error.
        message: String,
    },
    /// The process ended before it was ready.
    #[error(
        "the llama.cpp server exited before it was ready ({status}); its stderr ends:\n{stderr}"
    )]
    Exited {
        /// Exit status.
        status: String,
        /// Last lines of stderr.
        stderr: String,
    },
    /// It did not become healthy in time.
    #[error(
        "the llama.cpp server was not healthy after {seconds} s ({stage}); its stderr ends:\n{stderr}"
    )]
    NotReady {
        /// The timeout.
        seconds: f64,
        /// What it was waiting for.
        stage: String,
        /// Last lines of stderr.
        stderr: String,
    },
    /// A helper script failed.
    #[error("{what} failed ({status}): {stderr}")]
    Script {
        /// Which script.
        what: String,
        /// Exit status.
        status: String,
        /// Its stderr.
        stderr: String,
    },
    /// `MORPHOGEN_PYTHON` is unset where it is required.
    #[error("{0}")]
    NoPython(String),
    /// `GET /metrics` failed.
    #[error("cannot read the llama.cpp server's /metrics: {0}")]
    Metrics(String),
}

/// How to start the server.
#[derive(Clone, Debug)]
pub struct LocalServerConfig {
    /// Python interpreter with `xllamacpp` installed (default: `"python3"`).
    pub python: PathBuf,
    /// The `.gguf` model (default: empty, must be set).
    pub model: PathBuf,
    /// CPU threads; use 1 on a 2-core machine (default: `1`).
    pub threads: u32,
    /// Context size in tokens (default: `4096`).
    pub ctx: u32,
    /// Parallel slots (default: `1`).
    pub parallel: u32,
    /// Model name the server reports (default: `"local"`).
    pub alias: String,
    /// Require this key from clients (default: `None`).
    pub api_key: Option<ApiKey>,
    /// Seconds to wait for `/health` to answer 200 (default: `120.0`).
    pub startup_timeout_s: f64,
}

impl Default for LocalServerConfig {
    fn default() -> Self {
        Self {
            python: PathBuf::from("python3"),
            model: PathBuf::new(),
            threads: 1,
            ctx: 4096,
            parallel: 1,
            alias: "local".to_string(),
            api_key: None,
            startup_timeout_s: 120.0,
        }
    }
}

/// A running llama.cpp server; killed on drop.
pub struct LocalServer {
    child: Child,
    base_url: String,
    api_key: Option<ApiKey>,
    stderr: Arc<Mutex<VecDeque<String>>>,
}

impl std::fmt::Debug for LocalServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalServer")
            .field("pid", &self.child.id())
            .field("base_url", &self.base_url)
            .finish()
    }
}

fn tail(lines: &Mutex<VecDeque<String>>) -> String {
    lines
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .iter()
        .cloned()
        .collect::<Vec<_>>()
        .join("\n")
}

impl LocalServer {
    /// Start the server and wait until it is healthy.
    pub fn start(config: &LocalServerConfig) -> Result<Self, LocalServerError> {
        let mut cmd = Command::new(&config.python);
        cmd.arg("-c")
            .arg(SERVE_SCRIPT)
            .arg(&config.model)
            .args(["--port", "0", "--exit-with-parent"])
            .args(["--threads", &config.threads.to_string()])
            .args(["--ctx", &config.ctx.to_string()])
            .args(["--parallel", &config.parallel.to_string()])
            .args(["--alias", &config.alias])
            .env_remove("MORPHOGEN_SERVE_API_KEY")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(key) = &config.api_key {
            cmd.env("MORPHOGEN_SERVE_API_KEY", key.expose());
        }
        let mut child = cmd.spawn().map_err(|e| LocalServerError::Spawn {
            python: config.python.display().to_string(),
            message: e.to_string(),
        })?;
        let stderr = Arc::new(Mutex::new(VecDeque::new()));
        if let Some(err) = child.stderr.take() {
            let sink = stderr.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(err).lines().map_while(Result::ok) {
                    let mut q = sink.lock().unwrap_or_else(PoisonError::into_inner);
                    if q.len() == STDERR_TAIL_LINES {
                        q.pop_front();
                    }
                    q.push_back(line);
                }
            });
        }
        let (tx, rx) = mpsc::channel::<String>();
        if let Some(out) = child.stdout.take() {
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines().map_while(Result::ok) {
                    if let Some(url) = line.strip_prefix("listening ") {
                        let _ = tx.send(url.trim().to_string());
                    }
                }
            });
        }
        let mut server = Self {
            child,
            base_url: String::new(),
            api_key: config.api_key.clone(),
            stderr,
        };
        let deadline = Instant::now() + Duration::from_secs_f64(config.startup_timeout_s);
        let not_ready = |s: &Self, stage: &str| LocalServerError::NotReady {
            seconds: config.startup_timeout_s,
            stage: stage.to_string(),
            stderr: tail(&s.stderr),
        };
        let root = loop {
            server.check_alive()?;
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok(url) => break url,
                Err(_) if Instant::now() > deadline => {
                    return Err(not_ready(&server, "no listening line"));
                }
                Err(_) => continue,
            }
        };
        let http = reqwest::blocking::Client::builder()
            .no_proxy()
            .timeout(Duration::from_secs(5))
            .build()
            .map_err(|e| LocalServerError::NoPython(format!("cannot build an HTTP client: {e}")))?;
        loop {
            server.check_alive()?;
            let healthy = http
                .get(format!("{root}/health"))
                .send()
                .map(|r| r.status().as_u16() == 200)
                .unwrap_or(false);
            if healthy {
                break;
            }
            if Instant::now() > deadline {
                return Err(not_ready(&server, "/health never answered 200"));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        server.base_url = format!("{}/v1", root.trim_end_matches('/'));
        Ok(server)
    }

    fn check_alive(&mut self) -> Result<(), LocalServerError> {
        match self.child.try_wait() {
            Ok(Some(status)) => {
                // Give the stderr reader a moment to collect the last lines.
                std::thread::sleep(Duration::from_millis(200));
                Err(LocalServerError::Exited {
                    status: status.to_string(),
                    stderr: tail(&self.stderr),
                })
            }
            _ => Ok(()),
        }
    }

    /// `http://127.0.0.1:PORT/v1`.
    pub fn base_url(&self) -> &str {
        &self.base_url
    }

    /// The server's counters from `GET /metrics` (Prometheus text), by name, e.g.
    /// `llamacpp:tokens_predicted_total` (completion tokens generated),
    /// `llamacpp:prompt_tokens_total` and `llamacpp:prompt_tokens_cached_total` (prompt tokens
    /// evaluated and reused from the cache): what the server itself saw, to compare with a call
    /// log. The script starts the server with the metrics endpoint on.
    pub fn metrics(&self) -> Result<BTreeMap<String, f64>, LocalServerError> {
        let err = |e: &dyn std::fmt::Display| LocalServerError::Metrics(e.to_string());
        let root = self.base_url.trim_end_matches("/v1");
        let mut request = reqwest::blocking::Client::builder()
            .no_proxy()
            .timeout(Duration::from_secs(10))
            .build()
            .map_err(|e| err(&e))?
            .get(format!("{root}/metrics"));
        if let Some(key) = &self.api_key {
            // the server guards /metrics with its API key too
            request = request.bearer_auth(key.expose());
        }
        let text = request
            .send()
            .and_then(|r| r.error_for_status())
            .and_then(|r| r.text())
            .map_err(|e| err(&e))?;
        Ok(parse_metrics(&text))
    }

    /// The server's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The last lines the server wrote to stderr.
    pub fn stderr_tail(&self) -> String {
        tail(&self.stderr)
    }

    /// Stop the server (same as dropping it).
    pub fn stop(self) {}
}

impl Drop for LocalServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `name value` lines of the Prometheus text format (comments and unparsable lines skipped; the
/// server's counters carry no labels or timestamps). Hand-written: two fields per line do not
/// need a Prometheus client crate.
fn parse_metrics(text: &str) -> BTreeMap<String, f64> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let mut fields = l.split_whitespace();
            let name = fields.next()?;
            let value = fields.next()?.parse().ok()?;
            Some((name.to_string(), value))
        })
        .collect()
}

/// Write a random-weights GGUF to `out` with `python` (which needs `gguf==0.19.0`).
pub fn make_random_gguf(python: &Path, out: &Path, seed: u64) -> Result<(), LocalServerError> {
    let output = Command::new(python)
        .arg("-c")
        .arg(RANDOM_GGUF_SCRIPT)
        .arg(out)
        .arg(seed.to_string())
        .stdin(Stdio::null())
        .output()
        .map_err(|e| LocalServerError::Spawn {
            python: python.display().to_string(),
            message: e.to_string(),
        })?;
    if output.status.success() {
        Ok(())
    } else {
        Err(LocalServerError::Script {
            what: "make_random_gguf.py".to_string(),
            status: output.status.to_string(),
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_text_is_parsed_into_counters() {
        let m = parse_metrics(
            "# HELP llamacpp:prompt_tokens_total Number of prompt tokens processed\n\
             # TYPE llamacpp:prompt_tokens_total counter\n\
             llamacpp:prompt_tokens_total 18253\n\
             llamacpp:prompt_seconds_total 1.80323\n\
             garbage\n\
             llamacpp:bad x\n",
        );
        assert_eq!(m.len(), 2, "{m:?}");
        assert_eq!(m["llamacpp:prompt_tokens_total"], 18253.0);
        assert_eq!(m["llamacpp:prompt_seconds_total"], 1.80323);
    }
}
