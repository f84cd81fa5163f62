//! A real HTTP server on 127.0.0.1 (ephemeral port) that answers from a script, records every
//! request it gets (headers and JSON body), and tracks how many are in flight at once — the
//! counterpart for the fault-path tests. Each scripted step may be delayed; delayed answers run
//! on their own thread so a slow step never blocks the next request.

#![allow(dead_code)]

use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use llm::{ApiKey, LlmClient, LlmConfig};
use serde_json::{Value, json};

/// One scripted answer.
#[derive(Clone, Debug)]
pub struct Step {
    pub status: u16,
    pub body: String,
    pub headers: Vec<(String, String)>,
    pub delay: Duration,
}

impl Step {
    /// HTTP `status` with a JSON body.
    pub fn json(status: u16, body: Value) -> Self {
        Self {
            status,
            body: body.to_string(),
            headers: vec![],
            delay: Duration::ZERO,
        }
    }

    /// A 200 chat completion with `content` and `finish_reason`.
    pub fn completion(content: &str, finish: &str) -> Self {
        Self::json(
            200,
            completion_body(json!({"role": "assistant", "content": content}), finish),
        )
    }

    /// A 200 chat completion with a full `message` object.
    pub fn message(message: Value, finish: &str) -> Self {
        Self::json(200, completion_body(message, finish))
    }

    /// An OpenAI-style error.
    pub fn error(status: u16, message: &str) -> Self {
        Self::json(
            status,
            json!({"error": {"message": message, "type": "test_error", "code": status}}),
        )
    }

    pub fn header(mut self, name: &str, value: &str) -> Self {
        self.headers.push((name.to_string(), value.to_string()));
        self
    }

    pub fn delayed(mut self, delay: Duration) -> Self {
        self.delay = delay;
        self
    }
}

pub fn completion_body(message: Value, finish: &str) -> Value {
    json!({
        "id": "chatcmpl-test",
        "object": "chat.completion",
        "created": 1,
        "model": "scripted-model",
        "choices": [{"index": 0, "message": message, "finish_reason": finish}],
        "usage": {"prompt_tokens": 11, "completion_tokens": 22, "total_tokens": 33}
    })
}

/// What the server received.
#[derive(Clone, Debug)]
pub struct Recorded {
    pub method: String,
    pub path: String,
    pub headers: Vec<(String, String)>,
    pub body: Value,
}

impl Recorded {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    /// `messages[i].content`.
    pub fn message(&self, i: usize) -> &str {
        self.body["messages"][i]["content"].as_str().unwrap_or("")
    }

    pub fn role(&self, i: usize) -> &str {
        self.body["messages"][i]["role"].as_str().unwrap_or("")
    }

    pub fn message_count(&self) -> usize {
        self.body["messages"].as_array().map_or(0, Vec::len)
    }
}

pub struct ScriptedServer {
    pub base_url: String,
    server: Arc<tiny_http::Server>,
    recorded: Arc<Mutex<Vec<Recorded>>>,
    peak: Arc<AtomicUsize>,
    thread: Option<JoinHandle<()>>,
}

impl ScriptedServer {
    pub fn start(steps: Vec<Step>) -> Self {
        let server = Arc::new(tiny_http::Server::http("127.0.0.1:0").expect("bind 127.0.0.1:0"));
        let port = server.server_addr().to_ip().expect("ip listener").port();
        let recorded = Arc::new(Mutex::new(Vec::new()));
        let in_flight = Arc::new(AtomicUsize::new(0));
        let peak = Arc::new(AtomicUsize::new(0));
        let script = Arc::new(Mutex::new(VecDeque::from(steps)));
        let thread = {
            let (server, recorded, peak) = (server.clone(), recorded.clone(), peak.clone());
            std::thread::spawn(move || {
                for mut req in server.incoming_requests() {
                    let n = in_flight.fetch_add(1, Ordering::SeqCst) + 1;
                    peak.fetch_max(n, Ordering::SeqCst);
                    let mut raw = String::new();
                    let _ = req.as_reader().read_to_string(&mut raw);
                    recorded.lock().unwrap().push(Recorded {
                        method: req.method().to_string(),
                        path: req.url().to_string(),
                        headers: req
                            .headers()
                            .iter()
                            .map(|h| (h.field.to_string(), h.value.to_string()))
                            .collect(),
                        body: serde_json::from_str(&raw).unwrap_or(Value::String(raw)),
                    });
                    let step = script.lock().unwrap().pop_front().unwrap_or_else(|| {
                        Step::error(500, "script exhausted: unexpected request")
                    });
                    let in_flight = in_flight.clone();
                    std::thread::spawn(move || {
                        std::thread::sleep(step.delay);
                        let mut resp = tiny_http::Response::from_string(step.body)
                            .with_status_code(step.status);
                        resp.add_header(
                            tiny_http::Header::from_bytes(
                                &b"Content-Type"[..],
                                &b"application/json"[..],
                            )
                            .unwrap(),
                        );
                        for (n, v) in &step.headers {
                            resp.add_header(
                                tiny_http::Header::from_bytes(n.as_bytes(), v.as_bytes()).unwrap(),
                            );
                        }
                        // Count it done before answering, so the client cannot see the answer first.
                        in_flight.fetch_sub(1, Ordering::SeqCst);
                        let _ = req.respond(resp);
                    });
                }
            })
        };
        Self {
            base_url: format!("http://127.0.0.1:{port}/v1"),
            server,
            recorded,
            peak,
            thread: Some(thread),
        }
    }

    pub fn requests(&self) -> Vec<Recorded> {
        self.recorded.lock().unwrap().clone()
    }

    /// Most requests the server was handling at the same moment.
    pub fn peak_in_flight(&self) -> usize {
        self.peak.load(Ordering::SeqCst)
    }
}

impl Drop for ScriptedServer {
    fn drop(&mut self) {
        self.server.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Fast settings for tests: short timeouts and backoffs.
pub fn fast_config(base_url: &str) -> LlmConfig {
    LlmConfig {
        timeout_s: 2.0,
        connect_timeout_s: 1.0,
        max_retries: 2,
        backoff_base_s: 0.01,
        backoff_max_s: 0.05,
        max_tokens: 256,
        seed: Some(7),
        ..LlmConfig::new(base_url, "test-model")
    }
}

pub const SECRET: &str = "sk-test-SECRET-0123456789";

pub fn client_with_key(config: LlmConfig) -> LlmClient {
    LlmClient::with_key(config, ApiKey::new(SECRET)).expect("valid config")
}

/// A hopper-like parent document.
pub const PARENT_XML: &str = r#"<mujoco model="hopper"><worldbody><body name="torso"><joint name="hip" type="hinge"/><geom type="capsule" fromto="0 0 0 0 0 1" size="0.05"/></body></worldbody><actuator><motor joint="hip"/></actuator></mujoco>"#;

/// The child the scripted model proposes.
pub const CHILD_XML: &str = r#"<mujoco model="hopper2"><worldbody><body name="torso"><joint name="hip" type="hinge" range="-60 60"/><geom type="capsule" fromto="0 0 0 0 0 1.2" size="0.05"/></body></worldbody><actuator><motor joint="hip"/></actuator></mujoco>"#;

/// A fresh, empty directory for test `name` under cargo's per-target temp dir (reused, not
/// accumulated, across runs).
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("llm-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}
