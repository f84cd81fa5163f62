//! `morphogen evolve --operator llm` with a broken LLM setup, end to end with the real binary.
//!
//! Before any training, a closed port, a server refusing the key (401), a model the server
//! does not serve, and a context too small for the run's largest prompt each stop the run
//! before π0 is trained, with one `error:` line naming the cause and the fix. The first three
//! run against a closed port and a scripted HTTP server on 127.0.0.1; the context check runs
//! against a real llama.cpp server (the `xllamacpp` wheel) started with a 512-token context.
//!
//! During a run, a server that starts failing stops the run after `max_consecutive_failures`
//! failed calls at its last checkpoint (exit 2, naming the failure and `--resume`); the resume
//! follows the server to its new URL (recorded in `config_history.jsonl`), cuts the call log
//! back to the checkpoint, redoes the generation, and every call record names the individual
//! it was made for, whose token totals are in `individuals.jsonl`.
//!
//! The llama.cpp case needs `MORPHOGEN_PYTHON` (and `MORPHOGEN_RANDOM_GGUF`, else the random
//! model is written here), as printed by `eval "$(bash tests/llm/setup.sh)"`; without it it
//! prints `SKIPPED` and passes, and under `CI` it fails.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;
use std::time::Instant;

use serde_json::{Value, json};

mod common;

use common::random_gguf;
use llm::local_server::{LocalServer, LocalServerConfig};

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("preflight", name)
}

/// `evolve hopper --operator llm` against `url` with `model`, into `dir`; the output and the
/// seconds it took.
fn evolve(url: &str, model: &str, dir: &Path) -> (Output, f64) {
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .args(["evolve", "hopper", "--operator", "llm", "--llm-url", url])
        .args(["--model", model, "--generations", "1", "--islands", "1"])
        .args(["--pretrain-steps", "2048", "--workers", "1", "-q", "--out"])
        .arg(dir)
        .env_remove("MORPHOGEN_API_KEY")
        .env_remove("OPENAI_API_KEY")
        .output()
        .unwrap();
    (out, t0.elapsed().as_secs_f64())
}

/// The run stopped with exit 2 and one `error:` line holding every `expected` phrase, before
/// π0 was trained (no policy, no checkpoint).
fn assert_stopped_before_training(
    name: &str,
    out: &Output,
    seconds: f64,
    dir: &Path,
    expected: &[&str],
) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{name}: {stderr}");
    let line = errors[0];
    assert!(
        line.contains("LLM pre-flight") && line.contains("Fix:"),
        "{name}: {line}"
    );
    for e in expected {
        assert!(line.contains(e), "{name}: no {e:?} in {line}");
    }
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    assert!(
        !dir.join("state.json").exists(),
        "{name}: a generation was run"
    );
    assert!(
        !dir.join("policies/pi0.ckpt").exists(),
        "{name}: π0 was trained before the check"
    );
    eprintln!("{name}: stopped after {seconds:.2} s: {line}");
}

/// A port nothing listens on.
fn closed_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// What a scripted server answers to its `n`-th request (0-based) for `url` with `body`.
type Script = dyn Fn(usize, &str, &str) -> (u16, Value) + Send + Sync;

/// An HTTP server on 127.0.0.1 answering from a script, until dropped.
struct Fault {
    server: Arc<tiny_http::Server>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Fault {
    fn start(script: Box<Script>) -> Fault {
        let server = Arc::new(tiny_http::Server::http("127.0.0.1:0").unwrap());
        let s = server.clone();
        let thread = std::thread::spawn(move || {
            for (n, mut req) in s.incoming_requests().enumerate() {
                let mut body = String::new();
                let _ = req.as_reader().read_to_string(&mut body);
                let (status, answer) = script(n, req.url(), &body);
                let resp = tiny_http::Response::from_string(answer.to_string())
                    .with_status_code(status)
                    .with_header(
                        "Content-Type: application/json"
                            .parse::<tiny_http::Header>()
                            .unwrap(),
                    );
                let _ = req.respond(resp);
            }
        });
        Fault {
            server,
            thread: Some(thread),
        }
    }

    /// A server answering every request with `status` and `body`.
    fn constant(status: u16, body: Value) -> Fault {
        Fault::start(Box::new(move |_, _, _| (status, body.clone())))
    }

    fn url(&self) -> String {
        format!("http://{}/v1", self.server.server_addr().to_ip().unwrap())
    }
}

impl Drop for Fault {
    fn drop(&mut self) {
        self.server.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[test]
fn a_closed_port_stops_the_run_before_training() {
    let dir = scratch("closed");
    let url = format!("http://127.0.0.1:{}/v1", closed_port());
    let (out, s) = evolve(&url, "m", &dir.join("run"));
    assert_stopped_before_training(
        "closed port",
        &out,
        s,
        &dir.join("run"),
        &["cannot reach the LLM server", &url, "--llm-url"],
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_refused_key_stops_the_run_before_training() {
    let server = Fault::constant(
        401,
        json!({"error": {"message": "Invalid API Key", "type": "authentication_error"}}),
    );
    let dir = scratch("401");
    let (out, s) = evolve(&server.url(), "m", &dir.join("run"));
    assert_stopped_before_training(
        "401",
        &out,
        s,
        &dir.join("run"),
        &["refused the API key", "HTTP 401", "MORPHOGEN_API_KEY"],
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_unknown_model_stops_the_run_before_training() {
    let server = Fault::constant(
        200,
        json!({"object": "list", "data": [
            {"id": "qwen3-8b", "object": "model", "owned_by": "vllm", "max_model_len": 32768}
        ]}),
    );
    let dir = scratch("model");
    let (out, s) = evolve(&server.url(), "qwen3-8", &dir.join("run"));
    assert_stopped_before_training(
        "unknown model",
        &out,
        s,
        &dir.join("run"),
        &["\"qwen3-8\" is not served", "qwen3-8b", "--model"],
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_context_too_small_for_the_largest_prompt_stops_the_run_before_training() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let dir = scratch("context");
    let model = random_gguf(&python, &dir);
    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        ctx: 512,
        ..Default::default()
    })
    .unwrap();
    let (out, s) = evolve(server.base_url(), "local", &dir.join("run"));
    assert_stopped_before_training(
        "llama.cpp 512-token context",
        &out,
        s,
        &dir.join("run"),
        &[
            "cannot hold the run's largest prompt",
            "(512 tokens)",
            "llama.cpp -c",
        ],
    );
    drop(server);
    let _ = std::fs::remove_dir_all(dir);
}

/// A chat completion answering `content`.
fn completion(content: &str) -> Value {
    json!({
        "id": "x", "object": "chat.completion", "model": "m",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 50, "completion_tokens": 7, "total_tokens": 57}
    })
}

/// A llama.cpp-style listing (any model name is served).
fn listing() -> Value {
    json!({"object": "list", "data": [{"id": "m", "object": "model", "owned_by": "llamacpp"}]})
}

/// Answers the model listing, then the first `healthy` chat requests with `content`, then
/// every chat request with 503.
fn failing_after(healthy: usize, content: String) -> Fault {
    let chats = std::sync::atomic::AtomicUsize::new(0);
    Fault::start(Box::new(move |_, url, _| {
        if url.ends_with("/models") {
            return (200, listing());
        }
        if chats.fetch_add(1, std::sync::atomic::Ordering::SeqCst) < healthy {
            (200, completion(&content))
        } else {
            (503, json!({"error": {"message": "server overloaded"}}))
        }
    }))
}

fn lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn run_evolve(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .args(args)
        .env_remove("MORPHOGEN_API_KEY")
        .env_remove("OPENAI_API_KEY")
        .output()
        .unwrap()
}

#[test]
fn a_server_failing_mid_run_stops_it_at_its_checkpoint_and_resume_follows_the_server() {
    let root = scratch("halt");
    let seed = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper/gym_hopper.xml"),
    )
    .unwrap();
    let seeds = root.join("seeds");
    std::fs::create_dir_all(&seeds).unwrap();
    std::fs::write(seeds.join("gym_hopper.xml"), &seed).unwrap();
    let cfg = root.join("config.json");
    let config = json!({
        "llm": {"client": {"stream": false, "max_retries": 0, "max_consecutive_failures": 2,
                            "repair_attempts": 1}},
        "fitness": {"horizon": 200, "episodes": 1},
        "validation": {"stability_steps": 20}
    });
    std::fs::write(&cfg, config.to_string()).unwrap();
    let dir = root.join("run");
    let d = dir.to_str().unwrap();
    // healthy for the pre-flight probe and the seed's critique, then 503 for every child
    let broken = failing_after(2, "Lengthen the leg by 10 % for a longer stride.".into());
    let out = run_evolve(&[
        "evolve",
        "hopper",
        "--operator",
        "llm",
        "--llm-url",
        &broken.url(),
        "--model",
        "m",
        "--generations",
        "1",
        "--islands",
        "1",
        "--offspring",
        "3",
        "--pretrain-steps",
        "256",
        "--finetune-steps",
        "128",
        "--workers",
        "1",
        "-q",
        "--seeds-dir",
        seeds.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or("");
    for phrase in [
        "stopped calling the LLM after",
        "server overloaded",
        "checkpoint after generation 0",
        &format!("morphogen evolve --resume {d}"),
    ] {
        assert!(error.contains(phrase), "no {phrase:?} in {stderr}");
    }
    let state: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("state.json")).unwrap()).unwrap();
    assert_eq!(state["generation"], 0);
    let logged = lines(&dir.join("individuals.jsonl"));
    assert!(logged.iter().all(|i| i["generation"] == 0), "{logged:?}");
    let calls = lines(&dir.join("llm_calls.jsonl"));
    assert!(calls.iter().any(|c| c["http_status"] == 503), "{calls:?}");
    // the checkpoint recorded where the log ended; the failed calls came after it
    let checkpointed = state["llm_calls_bytes"].as_u64().unwrap();
    let log_len = std::fs::metadata(dir.join("llm_calls.jsonl"))
        .unwrap()
        .len();
    assert!(
        0 < checkpointed && checkpointed < log_len,
        "{checkpointed} vs {log_len}"
    );

    // A flag that changes what the run is, is refused before anything runs.
    let out = run_evolve(&["evolve", "--resume", d, "--islands", "2", "-q"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--islands 2 conflicts with the resumed run's islands = 1")
            && stderr.contains("llm.client.base_url"),
        "{stderr}"
    );

    // The server moved and works again: the resume follows it and redoes generation 1.
    let child = seed.replace(
        r#"<motor name="thigh_joint" joint="thigh_joint" gear="200"/>"#,
        r#"<motor name="thigh_joint" joint="thigh_joint" gear="240"/>"#,
    );
    let healthy = failing_after(usize::MAX, format!("```xml\n{child}\n```"));
    let out = run_evolve(&["evolve", "--resume", d, "--llm-url", &healthy.url(), "-q"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let history = lines(&dir.join("config_history.jsonl"));
    assert_eq!(history.len(), 1, "{history:?}");
    assert_eq!(history[0]["flag"], "--llm-url");
    assert_eq!(history[0]["from"], broken.url().as_str());
    assert_eq!(history[0]["to"], healthy.url().as_str());
    assert_eq!(history[0]["generation"], 0);
    let stored: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(stored["llm"]["client"]["base_url"], healthy.url().as_str());

    // The failed generation's calls are gone; every call names its individual, and each
    // individual's totals count exactly its calls.
    let calls = lines(&dir.join("llm_calls.jsonl"));
    assert!(calls.iter().all(|c| c["http_status"] == 200), "{calls:?}");
    let individuals = lines(&dir.join("individuals.jsonl"));
    let children: Vec<&Value> = individuals
        .iter()
        .filter(|i| i["generation"] == 1)
        .collect();
    assert_eq!(children.len(), 3, "{individuals:?}");
    for c in &calls {
        if c["role"] == "preflight" {
            assert!(c["individual"].is_null(), "{c}");
        } else {
            assert!(
                individuals.iter().any(|i| i["id"] == c["individual"]),
                "a call for no individual: {c}"
            );
        }
    }
    for ind in &individuals {
        let mine = calls
            .iter()
            .filter(|c| c["individual"] == ind["id"])
            .count();
        let roles: Vec<&Value> = calls
            .iter()
            .filter(|c| c["individual"] == ind["id"])
            .map(|c| &c["role"])
            .collect();
        assert_eq!(
            ind["llm"]["attempts"].as_u64().unwrap_or(0),
            mine as u64,
            "individual {}: {roles:?} vs {}",
            ind["id"],
            ind["llm"]
        );
        assert_eq!(
            ind["llm"]["prompt_tokens"].as_u64().unwrap_or(0),
            50 * mine as u64
        );
        if ind["generation"] == 1 {
            assert!(
                roles.iter().any(|r| *r == "mutate" || *r == "crossover"),
                "{ind}"
            );
        }
        // an accepted design was critiqued once, under its own id
        let critiques = roles.iter().filter(|r| **r == "critic").count();
        assert_eq!(
            critiques,
            usize::from(ind["rejection_reason"].is_null()),
            "{ind}"
        );
    }
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn an_experiment_with_the_llm_operator_checks_the_setup_before_training() {
    let dir = scratch("experiment");
    let url = format!("http://127.0.0.1:{}/v1", closed_port());
    let out_dir = dir.join("exp");
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_morphogen"))
        .args([
            "experiment",
            "hopper",
            "--operators",
            "builtin,llm",
            "--model",
            "m",
            "--llm-url",
        ])
        .arg(&url)
        .args([
            "--budget", "2", "--seeds", "2", "--steps", "512", "-q", "--out",
        ])
        .arg(&out_dir)
        .env_remove("MORPHOGEN_API_KEY")
        .env_remove("OPENAI_API_KEY")
        .output()
        .unwrap();
    let seconds = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("no error line: {stderr}"));
    assert!(
        line.contains("LLM pre-flight") && line.contains("cannot reach the LLM server"),
        "{line}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    for op in ["builtin", "llm"] {
        let pi0 = out_dir.join(op).join("policies/pi0.ckpt");
        assert!(
            !pi0.exists(),
            "{} was trained before the check",
            pi0.display()
        );
    }
    eprintln!("experiment stopped after {seconds:.2} s: {line}");
    let _ = std::fs::remove_dir_all(dir);
}
