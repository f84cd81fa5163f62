//! [`LlmClient`]: one chat call = one or more `POST {base_url}/chat/completions` attempts.
//!
//! Transport policy: timeouts, connection errors, 408, 409, 429 and 5xx are retried up to
//! `max_retries` times with exponential backoff and jitter (or the server's `Retry-After`); any
//! other 4xx fails at once with the server's message. Format policy: an empty answer or
//! `finish_reason: "length"` gets up to `length_retries` more attempts with a larger token
//! limit, each with the reason logged. Every attempt is appended to the [`CallLog`], if one is
//! attached. The API key is only ever put in the `Authorization` header; every text that is
//! logged or put into an error is redacted first.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Map, Value};

use crate::config::LlmConfig;
use crate::error::LlmError;
use crate::key::{ApiKey, redact_opt};
use crate::limiter::Limiter;
use crate::log::{CallLog, CallRecord};
use crate::retry::{backoff, parse_retry_after, retryable_status};
use crate::thinking::split_thinking;
use crate::time::{rfc3339, unix_now};
use crate::wire::{Completion, Message, Usage, error_message, parse_completion};

/// Longest error body kept in a log record or an error message, in characters.
const BODY_SNIPPET_CHARS: usize = 4000;

/// One chat request; `None` fields take the client's config.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChatRequest {
    /// The conversation.
    pub messages: Vec<Message>,
    /// Model override (e.g. the critic model).
    pub model: Option<String>,
    /// Temperature override.
    pub temperature: Option<f64>,
    /// Token limit override.
    pub max_tokens: Option<u32>,
    /// Sampling seed (overrides the config's).
    pub seed: Option<u64>,
    /// Raw JSON merged into the body after the config's `extra_body` (e.g. a GBNF `grammar`).
    pub extra_body: Map<String, Value>,
}

impl ChatRequest {
    /// A request with these messages and everything else from the config.
    pub fn new(messages: Vec<Message>) -> Self {
        Self {
            messages,
            ..Self::default()
        }
    }
}

/// Who is calling, for the call log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CallContext {
    /// Role name: `mutate`, `crossover`, `critic`, or your own.
    pub role: String,
    /// Free label, e.g. the candidate id.
    pub label: Option<String>,
    /// Repair-conversation turn (1-based).
    pub turn: u32,
}

impl CallContext {
    /// A context for `role`, first turn, no label.
    pub fn new(role: impl Into<String>) -> Self {
        Self {
            role: role.into(),
            label: None,
            turn: 1,
        }
    }

    /// The same context with a label.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
}

/// A successful chat call.
#[derive(Clone, Debug, PartialEq)]
pub struct ChatReply {
    /// `message.content` exactly as received.
    pub content: String,
    /// The content with reasoning removed (see [`crate::split_thinking`]), trimmed.
    pub answer: String,
    /// Reasoning: the separate `reasoning`/`reasoning_content` field and any removed
    /// `<think>` text.
    pub thought: String,
    /// `finish_reason` of the last attempt.
    pub finish_reason: Option<String>,
    /// The model hit the token limit on the last attempt (after the length retries).
    pub truncated: bool,
    /// Token counts of the last attempt.
    pub usage: Usage,
    /// Model the server reports.
    pub model: Option<String>,
    /// HTTP attempts this call took.
    pub attempts: u32,
    /// Seconds the whole call took, retries and waits included.
    pub latency_s: f64,
    /// Call id in the log, when a log is attached.
    pub call_id: Option<u64>,
}

/// What one HTTP attempt produced.
enum Attempt {
    Completion(Completion),
    Status {
        status: u16,
        body: String,
        retry_after: Option<Duration>,
    },
    Timeout(String),
    Connect(String),
    Transport(String),
    Malformed {
        status: u16,
        message: String,
        body: String,
    },
}

/// A blocking OpenAI-compatible chat client, shareable between threads (`&self` everywhere).
pub struct LlmClient {
    config: LlmConfig,
    url: String,
    http: reqwest::blocking::Client,
    key: Option<ApiKey>,
    limiter: Limiter,
    log: Option<Arc<CallLog>>,
    rng: Mutex<ChaCha8Rng>,
}

impl std::fmt::Debug for LlmClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LlmClient")
            .field("url", &self.url)
            .field("model", &self.config.model)
            .field("api_key", &self.key)
            .field("log", &self.log.as_ref().map(|l| l.path().to_path_buf()))
            .finish()
    }
}

/// `e` and its sources, joined (reqwest's top-level message alone hides the cause).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut parts = vec![e.to_string()];
    let mut src = e.source();
    while let Some(s) = src {
        let text = s.to_string();
        if !parts.iter().any(|p| p.contains(&text)) {
            parts.push(text);
        }
        src = s.source();
    }
    parts.join(": ")
}

/// At most `max` characters of `s`, with a marker when cut.
fn snippet(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((cut, _)) => format!("{}… [{} more bytes]", &s[..cut], s.len() - cut),
        None => s.to_string(),
    }
}

fn is_loopback(url: &str) -> bool {
    let rest = url.split("://").nth(1).unwrap_or("");
    ["127.", "localhost", "[::1]"]
        .iter()
        .any(|p| rest.starts_with(p))
}

impl LlmClient {
    /// A client for `config`, with the API key from the first non-empty variable in
    /// `config.api_key_env` (none is fine for local servers).
    pub fn new(config: LlmConfig) -> Result<Self, LlmError> {
        let key = ApiKey::from_env(&config.api_key_env).map(|(k, _)| k);
        Self::with_key(config, key)
    }

    /// A client for `config` with an explicit key (or none), ignoring the environment.
    pub fn with_key(config: LlmConfig, key: Option<ApiKey>) -> Result<Self, LlmError> {
        config.validate()?;
        let base = config.normalized_base_url();
        let mut builder = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs_f64(config.timeout_s))
            .connect_timeout(Duration::from_secs_f64(config.connect_timeout_s))
            .user_agent(concat!("morphogen-llm/", env!("CARGO_PKG_VERSION")));
        if is_loopback(&base) {
            builder = builder.no_proxy();
        }
        let http = builder.build().map_err(|e| {
            LlmError::Config(format!("cannot build the HTTP client: {}", error_chain(&e)))
        })?;
        Ok(Self {
            url: format!("{base}/chat/completions"),
            http,
            key,
            limiter: Limiter::new(config.max_concurrency),
            log: None,
            rng: Mutex::new(ChaCha8Rng::seed_from_u64(config.jitter_seed)),
            config,
        })
    }

    /// Append every attempt to `log` from now on.
    pub fn with_call_log(mut self, log: Arc<CallLog>) -> Self {
        self.log = Some(log);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &LlmConfig {
        &self.config
    }

    /// `{base_url}/chat/completions`.
    pub fn endpoint(&self) -> &str {
        &self.url
    }

    /// Whether a key will be sent.
    pub fn has_api_key(&self) -> bool {
        self.key.is_some()
    }

    /// The attached call log.
    pub fn call_log(&self) -> Option<&Arc<CallLog>> {
        self.log.as_ref()
    }

    fn redact(&self, text: &str) -> String {
        redact_opt(self.key.as_ref(), text)
    }

    /// Model ids served at `GET {base_url}/models` — a quick check that the server is up and the
    /// key is accepted, before a run starts. Not retried.
    pub fn list_models(&self) -> Result<Vec<String>, LlmError> {
        let url = format!("{}/models", self.config.normalized_base_url());
        let mut req = self.http.get(&url);
        if let Some(key) = &self.key {
            req = req.bearer_auth(key.expose());
        }
        let resp = req.send().map_err(|e| {
            let message = self.redact(&error_chain(&e));
            if e.is_timeout() {
                LlmError::Timeout {
                    url: url.clone(),
                    attempts: 1,
                    timeout_s: self.config.timeout_s,
                }
            } else {
                LlmError::Connect {
                    url: url.clone(),
                    attempts: 1,
                    message,
                }
            }
        })?;
        let status = resp.status().as_u16();
        let body = resp.text().map_err(|e| LlmError::Malformed {
            url: url.clone(),
            message: self.redact(&error_chain(&e)),
        })?;
        let body = self.redact(&body);
        if !(200..300).contains(&status) {
            let message =
                error_message(&body).unwrap_or_else(|| snippet(&body, BODY_SNIPPET_CHARS));
            return Err(LlmError::Rejected {
                url,
                status,
                message,
            });
        }
        let value: Value = serde_json::from_str(&body).map_err(|e| LlmError::Malformed {
            url: url.clone(),
            message: format!("invalid JSON ({e}): {}", snippet(&body, 200)),
        })?;
        let ids = value
            .get("data")
            .and_then(Value::as_array)
            .map(|d| {
                d.iter()
                    .filter_map(|m| m.get("id").and_then(Value::as_str))
                    .map(str::to_string)
                    .collect()
            })
            .ok_or_else(|| LlmError::Malformed {
                url,
                message: "no \"data\" list of models".to_string(),
            })?;
        Ok(ids)
    }

    /// The JSON body for `req`, and the name of its token-limit field.
    fn body(&self, req: &ChatRequest, model: &str) -> (Map<String, Value>, &'static str) {
        let c = &self.config;
        let mut body = Map::new();
        body.insert("model".into(), Value::from(model));
        body.insert(
            "messages".into(),
            serde_json::to_value(&req.messages).unwrap_or(Value::Null),
        );
        body.insert("stream".into(), Value::Bool(false));
        let token_field = if c.reasoning_model {
            "max_completion_tokens"
        } else {
            "max_tokens"
        };
        body.insert(
            token_field.into(),
            Value::from(req.max_tokens.unwrap_or(c.max_tokens)),
        );
        if !c.reasoning_model {
            body.insert(
                "temperature".into(),
                Value::from(req.temperature.unwrap_or(c.temperature)),
            );
            if let Some(p) = c.top_p {
                body.insert("top_p".into(), Value::from(p));
            }
        }
        if let Some(effort) = &c.reasoning_effort {
            body.insert("reasoning_effort".into(), Value::from(effort.as_str()));
        }
        if let Some(seed) = req.seed.or(c.seed) {
            body.insert("seed".into(), Value::from(seed));
        }
        for (k, v) in c.extra_body.iter().chain(req.extra_body.iter()) {
            body.insert(k.clone(), v.clone());
        }
        (body, token_field)
    }

    /// One HTTP attempt (the caller holds a concurrency permit).
    fn send_once(&self, body: &Map<String, Value>) -> Attempt {
        let mut req = self.http.post(&self.url).json(body);
        if let Some(key) = &self.key {
            req = req.bearer_auth(key.expose());
        }
        let classify = |e: reqwest::Error| {
            let message = self.redact(&error_chain(&e));
            if e.is_timeout() {
                Attempt::Timeout(message)
            } else if e.is_connect() {
                Attempt::Connect(message)
            } else {
                Attempt::Transport(message)
            }
        };
        let resp = match req.send() {
            Ok(r) => r,
            Err(e) => return classify(e),
        };
        let status = resp.status().as_u16();
        let retry_after = resp
            .headers()
            .get(reqwest::header::RETRY_AFTER)
            .and_then(|v| v.to_str().ok())
            .and_then(parse_retry_after);
        let text = match resp.text() {
            Ok(t) => self.redact(&t),
            Err(e) => return classify(e),
        };
        if !(200..300).contains(&status) {
            return Attempt::Status {
                status,
                body: text,
                retry_after,
            };
        }
        match parse_completion(&text) {
            Ok(c) => Attempt::Completion(c),
            Err(message) => Attempt::Malformed {
                status,
                message,
                body: text,
            },
        }
    }

    fn record(&self, rec: &CallRecord) -> Result<(), LlmError> {
        match &self.log {
            Some(log) => log.append(rec),
            None => Ok(()),
        }
    }

    /// Send `req` and return the model's reply, retrying per the config (see the module doc).
    pub fn chat(&self, req: &ChatRequest, ctx: &CallContext) -> Result<ChatReply, LlmError> {
        let c = &self.config;
        let model = req.model.clone().unwrap_or_else(|| c.model.clone());
        let (mut body, token_field) = self.body(req, &model);
        let mut max_tokens = body
            .get(token_field)
            .and_then(Value::as_u64)
            .map_or(c.max_tokens, |v| u32::try_from(v).unwrap_or(u32::MAX));
        let call_id = self.log.as_ref().map(|l| l.next_call_id());
        let started = Instant::now();
        let (mut attempt, mut retries, mut length_retries) = (0u32, 0u32, 0u32);
        loop {
            attempt += 1;
            body.insert(token_field.into(), Value::from(max_tokens));
            let start_unix = unix_now();
            let t0 = Instant::now();
            let result = {
                let _permit = self.limiter.acquire();
                self.send_once(&body)
            };
            let mut rec = CallRecord {
                call_id: call_id.unwrap_or(0),
                time: rfc3339(start_unix),
                time_unix_s: start_unix,
                role: ctx.role.clone(),
                label: ctx.label.clone(),
                turn: ctx.turn,
                attempt,
                model: model.clone(),
                server_model: None,
                outcome: String::new(),
                retry: None,
                http_status: None,
                finish_reason: None,
                max_tokens,
                prompt_tokens: None,
                completion_tokens: None,
                reasoning_tokens: None,
                latency_s: t0.elapsed().as_secs_f64(),
                error: None,
                response: None,
                reasoning: None,
                messages: (attempt == 1 && c.log_prompts).then(|| {
                    req.messages
                        .iter()
                        .map(|m| Message {
                            role: m.role,
                            content: self.redact(&m.content),
                        })
                        .collect()
                }),
            };
            // A failed attempt: what to say, whether it may be retried, how long to wait.
            let failure: (String, bool, Option<Duration>, LlmError) = match result {
                Attempt::Completion(comp) => {
                    let split = split_thinking(&comp.content);
                    let empty = split.answer.is_empty();
                    let length = comp.finish_reason.as_deref() == Some("length");
                    rec.http_status = Some(200);
                    rec.server_model = comp.model.clone();
                    rec.finish_reason = comp.finish_reason.clone();
                    rec.prompt_tokens = comp.usage.prompt_tokens;
                    rec.completion_tokens = comp.usage.completion_tokens;
                    rec.reasoning_tokens = comp.usage.reasoning_tokens;
                    rec.response = Some(comp.content.clone());
                    rec.reasoning = (!comp.reasoning.is_empty()).then(|| comp.reasoning.clone());
                    rec.outcome = if empty {
                        "empty"
                    } else if length {
                        "truncated"
                    } else {
                        "ok"
                    }
                    .into();
                    if (empty || length) && length_retries < c.length_retries {
                        length_retries += 1;
                        let grown = ((f64::from(max_tokens) * c.length_retry_growth).ceil() as u32)
                            .max(max_tokens);
                        let why = if empty {
                            "empty answer"
                        } else {
                            "finish_reason \"length\""
                        };
                        rec.retry = Some(format!(
                            "{why} (finish_reason {:?}): retrying with {token_field} {grown}",
                            comp.finish_reason.as_deref().unwrap_or("none")
                        ));
                        self.record(&rec)?;
                        max_tokens = grown;
                        continue;
                    }
                    self.record(&rec)?;
                    if empty {
                        return Err(LlmError::EmptyContent {
                            attempts: attempt,
                            finish_reason: comp.finish_reason.unwrap_or_else(|| "none".into()),
                        });
                    }
                    let mut thought = comp.reasoning;
                    if !split.thought.is_empty() {
                        if !thought.is_empty() {
                            thought.push('\n');
                        }
                        thought.push_str(&split.thought);
                    }
                    return Ok(ChatReply {
                        content: comp.content,
                        answer: split.answer,
                        thought,
                        finish_reason: comp.finish_reason,
                        truncated: length,
                        usage: comp.usage,
                        model: comp.model,
                        attempts: attempt,
                        latency_s: started.elapsed().as_secs_f64(),
                        call_id,
                    });
                }
                Attempt::Status {
                    status,
                    body: text,
                    retry_after,
                } => {
                    let message =
                        error_message(&text).unwrap_or_else(|| snippet(&text, BODY_SNIPPET_CHARS));
                    rec.outcome = "http_error".into();
                    rec.http_status = Some(status);
                    rec.response = Some(snippet(&text, BODY_SNIPPET_CHARS));
                    let summary = format!("HTTP {status}: {message}");
                    let err = if retryable_status(status) {
                        LlmError::RetriesExhausted {
                            url: self.url.clone(),
                            attempts: attempt,
                            last: summary.clone(),
                        }
                    } else {
                        LlmError::Rejected {
                            url: self.url.clone(),
                            status,
                            message,
                        }
                    };
                    (summary, retryable_status(status), retry_after, err)
                }
                Attempt::Timeout(message) => {
                    rec.outcome = "timeout".into();
                    let err = LlmError::Timeout {
                        url: self.url.clone(),
                        attempts: attempt,
                        timeout_s: c.timeout_s,
                    };
                    (
                        format!("timed out after {} s: {message}", c.timeout_s),
                        true,
                        None,
                        err,
                    )
                }
                Attempt::Connect(message) => {
                    rec.outcome = "connect_error".into();
                    let err = LlmError::Connect {
                        url: self.url.clone(),
                        attempts: attempt,
                        message: message.clone(),
                    };
                    (message, true, None, err)
                }
                Attempt::Transport(message) => {
                    rec.outcome = "transport_error".into();
                    let err = LlmError::RetriesExhausted {
                        url: self.url.clone(),
                        attempts: attempt,
                        last: message.clone(),
                    };
                    (message, true, None, err)
                }
                Attempt::Malformed {
                    status,
                    message,
                    body: text,
                } => {
                    rec.outcome = "malformed".into();
                    rec.http_status = Some(status);
                    rec.response = Some(snippet(&text, BODY_SNIPPET_CHARS));
                    let err = LlmError::Malformed {
                        url: self.url.clone(),
                        message: format!("{message}; body: {}", snippet(&text, 200)),
                    };
                    (message, false, None, err)
                }
            };
            let (summary, retryable, retry_after, err) = failure;
            rec.error = Some(summary.clone());
            if retryable && retries < c.max_retries {
                retries += 1;
                let (delay, source) = match retry_after {
                    Some(d) => (
                        d.min(Duration::from_secs_f64(c.retry_after_max_s)),
                        "Retry-After",
                    ),
                    None => {
                        let mut rng = self.rng.lock().unwrap_or_else(PoisonError::into_inner);
                        (
                            backoff(retries, c.backoff_base_s, c.backoff_max_s, &mut rng),
                            "backoff",
                        )
                    }
                };
                rec.retry = Some(format!(
                    "{summary}: retry {retries}/{} after {:.3} s ({source})",
                    c.max_retries,
                    delay.as_secs_f64()
                ));
                self.record(&rec)?;
                std::thread::sleep(delay);
                continue;
            }
            self.record(&rec)?;
            return Err(err);
        }
    }
}
