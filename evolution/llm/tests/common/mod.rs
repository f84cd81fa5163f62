//! A real HTTP server on 127.0.0.1 (ephemeral port) that answers from a script, records every
//! request it gets (headers and JSON body), and tracks how many are in flight at once — the
//! counterpart for the fault-path tests. Each scripted step may be delayed; delayed answers run
//! on their own thread so a slow step never blocks the next request. A streamed step sends
//! server-sent events over chunked transfer encoding, each after its own pause.

#![allow(dead_code)]

use std::collections::VecDeque;
use std::io::Write;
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
    /// Server-sent events (pause before each, raw text of each), sent instead of `body`.
    pub events: Option<Vec<(Duration, String)>>,
}

impl Step {
    /// HTTP `status` with a JSON body.
    pub fn json(status: u16, body: Value) -> Self {
        Self {
            status,
            body: body.to_string(),
            headers: vec![],
            delay: Duration::ZERO,
            events: None,
        }
    }

    /// A 200 `text/event-stream` answer: each `(pause, data)` becomes `data: …\n\n` after
    /// the pause (data `None`: a `: keep-alive` comment line instead).
    pub fn stream(events: Vec<(Duration, Option<String>)>) -> Self {
        let events = events
            .into_iter()
            .map(|(pause, data)| {
                let text = match data {
                    Some(d) => format!("data: {d}\n\n"),
                    None => ": keep-alive\n\n".to_string(),
                };
                (pause, text)
            })
            .collect();
        Self {
            events: Some(events),
            ..Self::json(200, json!({}))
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

/// `chat.completion.chunk` data with `delta` (and `finish_reason`, if any).
pub fn chunk(delta: Value, finish: Option<&str>) -> String {
    json!({
        "id": "chatcmpl-test",
        "object": "chat.completion.chunk",
        "model": "scripted-model",
        "choices": [{"index": 0, "delta": delta, "finish_reason": finish}]
    })
    .to_string()
}

/// The usage chunk sent before `[DONE]` when `stream_options.include_usage` is on.
pub fn usage_chunk(prompt: u64, completion: u64) -> String {
    json!({
        "object": "chat.completion.chunk",
        "choices": [],
        "usage": {"prompt_tokens": prompt, "completion_tokens": completion,
                  "total_tokens": prompt + completion}
    })
    .to_string()
}

fn respond(req: tiny_http::Request, step: Step) {
    let header = |n: &str, v: &str| {
        tiny_http::Header::from_bytes(n.as_bytes(), v.as_bytes()).expect("valid header")
    };
    let mut headers: Vec<tiny_http::Header> = Vec::new();
    match step.events {
        // tiny_http buffers chunked bodies (8 KiB), so a paced stream is written by hand on
        // the raw connection: status line, headers, then one flushed chunk per event.
        Some(events) => {
            let mut w = req.into_writer();
            let mut head = format!(
                "HTTP/1.1 {} OK\r\nContent-Type: text/event-stream\r\n\
                 Transfer-Encoding: chunked\r\nConnection: close\r\n",
                step.status
            );
            for (n, v) in &step.headers {
                head.push_str(&format!("{n}: {v}\r\n"));
            }
            head.push_str("\r\n");
            let _ = w.write_all(head.as_bytes()).and_then(|()| w.flush());
            for (pause, text) in events {
                std::thread::sleep(pause);
                let chunk = format!("{:x}\r\n{text}\r\n", text.len());
                if w.write_all(chunk.as_bytes())
                    .and_then(|()| w.flush())
                    .is_err()
                {
                    return; // the client hung up
                }
            }
            let _ = w.write_all(b"0\r\n\r\n").and_then(|()| w.flush());
        }
        None => {
            headers.push(header("Content-Type", "application/json"));
            headers.extend(step.headers.iter().map(|(n, v)| header(n, v)));
            let mut resp =
                tiny_http::Response::from_string(step.body).with_status_code(step.status);
            for h in headers {
                resp.add_header(h);
            }
            let _ = req.respond(resp);
        }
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
                        // Count it done before answering, so the client cannot see the answer first.
                        in_flight.fetch_sub(1, Ordering::SeqCst);
                        respond(req, step);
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
