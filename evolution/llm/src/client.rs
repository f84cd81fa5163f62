//! [`LlmClient`]: one chat call = one or more `POST {base_url}/chat/completions` attempts.
//!
//! Transport: the answer is streamed (server-sent events) unless `stream = false`; a stream
//! silent for `idle_timeout_s` is an idle timeout, an attempt longer than `timeout_s` a
//! timeout. Retry policy: timeouts, idle timeouts, connection errors, 408, 409, 429 and 5xx but
//! 504 are retried up to `max_retries` times with exponential backoff and jitter (or the
//! server's `Retry-After`); a 429 saying the quota is exhausted, a 504 (a gateway gave up on a
//! long generation) and any other 4xx fail at once with the server's message. Format policy: an
//! empty answer or `finish_reason: "length"` gets up to `length_retries` more attempts with a
//! larger token limit, each with the reason logged. After `max_consecutive_failures` calls in
//! a row fail with a setup failure, calls fail at once ([`LlmError::Halted`]). Every attempt
//! is appended to the [`CallLog`], if one is attached. The API key is only ever put in the
//! `Authorization` header; every text that is logged or put into an error is redacted first.

use std::io::BufReader;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Map, Value};

use crate::breaker::Breaker;
use crate::config::LlmConfig;
use crate::error::LlmError;
use crate::key::{ApiKey, redact_opt};
use crate::limiter::Limiter;
use crate::log::{CallLog, CallRecord, Outcome};
use crate::retry::{backoff, parse_retry_after, quota_exhausted, retryable_status};
use crate::sse::SseReader;
use crate::thinking::split_thinking;
use crate::time::{rfc3339, unix_now};
use crate::wire::{
    Completion, Message, StreamAccumulator, Usage, WireError, error_message, parse_completion,
};

/// Longest error body kept in a log record or an error message, in characters.
const BODY_SNIPPET_CHARS: usize = 4000;
/// How long an idle pooled connection may be reused. Below the keep-alive of common servers
/// (llama.cpp's `llama-server` closes idle connections after 5 s): reusing a connection the
/// server is closing at that moment fails the request with "connection closed before message
/// completed" — a spurious transport error and a retry between calls a few seconds apart.
const POOL_IDLE: Duration = Duration::from_secs(2);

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
    /// Free label, e.g. `generation 3 island 1`.
    pub label: Option<String>,
    /// The individual the call is for (the child it makes, or the design it critiques).
    pub individual: Option<u64>,
    /// Repair-conversation turn (1-based).
    pub turn: u32,
}

impl CallContext {
    /// A context for `role`, first turn, no label.
    pub fn new(role: impl Into<String>) -> Self {
        Self {
            role: role.into(),
            label: None,
            individual: None,
            turn: 1,
        }
    }

    /// The same context with a label.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// The same context for individual `id`.
    pub fn with_individual(mut self, id: u64) -> Self {
        self.individual = Some(id);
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
    Failed(Failed),
}

/// An attempt that produced no completion.
enum Failed {
    Status {
        status: u16,
        body: String,
        retry_after: Option<Duration>,
    },
    Timeout(String),
    IdleTimeout(String),
    Connect(String),
    Transport(String),
    Malformed {
        status: u16,
        message: String,
        body: String,
    },
}

/// An attempt with its timing.
struct Sent {
    attempt: Attempt,
    latency_s: f64,
    first_event_s: Option<f64>,
}

/// A failed attempt: what to log, the error if it is the last, whether to try again.
struct Failure {
    outcome: Outcome,
    summary: String,
    http_status: Option<u16>,
    /// The body, for the log.
    response: Option<String>,
    retryable: bool,
    retry_after: Option<Duration>,
    error: LlmError,
}

/// What the call does after an attempt.
enum Next {
    Done(ChatReply),
    Again(Duration),
    Fail(LlmError),
}

/// How persistent a call is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Policy {
    /// Retries and length retries per the config.
    Normal,
    /// One attempt; any completion (empty or cut off) is an answer. For the pre-flight probe.
    Probe,
}

/// One chat call in progress.
struct Call<'a> {
    req: &'a ChatRequest,
    ctx: &'a CallContext,
    policy: Policy,
    model: String,
    body: Map<String, Value>,
    token_field: &'static str,
    max_tokens: u32,
    call_id: Option<u64>,
    started: Instant,
    attempt: u32,
    retries: u32,
    length_retries: u32,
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
    breaker: Breaker,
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

/// Whether an I/O error from reading a response body is reqwest's read timeout.
fn is_read_timeout(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::TimedOut
        || e.get_ref()
            .and_then(|inner| inner.downcast_ref::<reqwest::Error>())
            .is_some_and(reqwest::Error::is_timeout)
}

/// The `error.message` of a body, else a snippet of it.
fn body_message(body: &str) -> String {
    error_message(body).unwrap_or_else(|| snippet(body, BODY_SNIPPET_CHARS))
}

impl LlmClient {
    /// A client for `config`, with the API key from the first non-empty variable in
    /// `config.api_key_env` (none is fine for local servers).
    pub fn new(config: LlmConfig) -> Result<Self, LlmError> {
        let key = ApiKey::from_env(&config.api_key_env).map(|(k, _)| k);
        Self::with_key(config, key)
    }

    /// A client for `config` with an explicit key (or none), ignoring the environment.
    ///
    /// The HTTP client's own timeout is the idle timeout: reqwest's blocking client applies it
    /// to the wait for the response headers and to every read of the body, so it bounds each
    /// silence of a stream. Non-streaming requests and listings set their own total timeout.
    pub fn with_key(config: LlmConfig, key: Option<ApiKey>) -> Result<Self, LlmError> {
        config.validate()?;
        let base = config.normalized_base_url();
        let mut builder = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs_f64(config.idle_timeout_s))
            .connect_timeout(Duration::from_secs_f64(config.connect_timeout_s))
            .pool_idle_timeout(POOL_IDLE)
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
            breaker: Breaker::new(config.max_consecutive_failures),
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

    /// [`LlmError::Halted`] once `max_consecutive_failures` calls in a row failed with a setup
    /// failure: the caller should stop (a run checkpoints and exits).
    pub fn halted(&self) -> Option<LlmError> {
        self.breaker.check().err()
    }

    /// Calls in a row that ended in a setup failure.
    pub fn consecutive_failures(&self) -> u32 {
        self.breaker.failures()
    }

    pub(crate) fn redact(&self, text: &str) -> String {
        redact_opt(self.key.as_ref(), text)
    }

    /// `GET {url}` with the key and a total timeout of `idle_timeout_s`: the JSON body, or the
    /// failure as an [`LlmError`]. Not retried.
    pub(crate) fn get_json(&self, url: &str) -> Result<Value, LlmError> {
        let mut req = self
            .http
            .get(url)
            .timeout(Duration::from_secs_f64(self.config.idle_timeout_s));
        if let Some(key) = &self.key {
            req = req.bearer_auth(key.expose());
        }
        let malformed = |message: String| LlmError::Malformed {
            url: url.to_string(),
            message,
        };
        let resp = req.send().map_err(|e| {
            let message = self.redact(&error_chain(&e));
            if e.is_timeout() {
                LlmError::Timeout {
                    url: url.to_string(),
                    attempts: 1,
                    timeout_s: self.config.idle_timeout_s,
                }
            } else {
                LlmError::Connect {
                    url: url.to_string(),
                    attempts: 1,
                    message,
                }
            }
        })?;
        let status = resp.status().as_u16();
        let body = resp
            .text()
            .map_err(|e| malformed(self.redact(&error_chain(&e))))?;
        let body = self.redact(&body);
        if !(200..300).contains(&status) {
            return Err(LlmError::Rejected {
                url: url.to_string(),
                status,
                message: body_message(&body),
            });
        }
        serde_json::from_str(&body)
            .map_err(|e| malformed(format!("invalid JSON ({e}): {}", snippet(&body, 200))))
    }

    /// Send `req` and return the model's reply, retrying per the config (see the module doc).
    pub fn chat(&self, req: &ChatRequest, ctx: &CallContext) -> Result<ChatReply, LlmError> {
        self.breaker.check()?;
        let result = self.run(req, ctx, Policy::Normal);
        self.breaker.observe(&result);
        result
    }

    /// One attempt, no retries; an empty or cut-off completion is still an answer.
    pub(crate) fn probe(
        &self,
        req: &ChatRequest,
        ctx: &CallContext,
    ) -> Result<ChatReply, LlmError> {
        self.run(req, ctx, Policy::Probe)
    }

    /// The attempt loop of one call.
    fn run(
        &self,
        req: &ChatRequest,
        ctx: &CallContext,
        policy: Policy,
    ) -> Result<ChatReply, LlmError> {
        let mut call = self.start(req, ctx, policy);
        loop {
            call.attempt += 1;
            call.body
                .insert(call.token_field.into(), Value::from(call.max_tokens));
            let start_unix = unix_now();
            let sent = {
                let _permit = self.limiter.acquire();
                self.send_once(&call.body)
            };
            let mut rec = self.record_for(&call, start_unix, &sent);
            let next = match sent.attempt {
                Attempt::Completion(comp) => self.on_completion(&mut call, &mut rec, comp),
                Attempt::Failed(failed) => {
                    let failure = self.failure(failed, sent.latency_s);
                    self.on_failure(&mut call, &mut rec, failure)
                }
            };
            self.record(&rec)?;
            match next {
                Next::Done(reply) => return Ok(reply),
                Next::Fail(e) => return Err(e),
                Next::Again(delay) => std::thread::sleep(delay),
            }
        }
    }

    /// The body, model and token limit of a new call.
    fn start<'a>(&self, req: &'a ChatRequest, ctx: &'a CallContext, policy: Policy) -> Call<'a> {
        let model = req
            .model
            .clone()
            .unwrap_or_else(|| self.config.model.clone());
        let (body, token_field) = self.body(req, &model);
        Call {
            req,
            ctx,
            policy,
            model,
            body,
            token_field,
            max_tokens: req.max_tokens.unwrap_or(self.config.max_tokens),
            call_id: self.log.as_ref().map(|l| l.next_call_id()),
            started: Instant::now(),
            attempt: 0,
            retries: 0,
            length_retries: 0,
        }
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
        body.insert("stream".into(), Value::Bool(c.stream));
        if c.stream {
            body.insert(
                "stream_options".into(),
                serde_json::json!({"include_usage": true}),
            );
        }
        let token_field = if c.reasoning_model {
            "max_completion_tokens"
        } else {
            "max_tokens"
        };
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
    fn send_once(&self, body: &Map<String, Value>) -> Sent {
        let t0 = Instant::now();
        let done = |attempt, first_event_s| Sent {
            attempt,
            latency_s: t0.elapsed().as_secs_f64(),
            first_event_s,
        };
        let mut req = self.http.post(&self.url).json(body);
        if !self.config.stream {
            req = req.timeout(Duration::from_secs_f64(self.config.timeout_s));
        }
        if let Some(key) = &self.key {
            req = req.bearer_auth(key.expose());
        }
        let resp = match req.send() {
            Ok(r) => r,
            Err(e) => return done(Attempt::Failed(self.transport_failure(&e)), None),
        };
        let status = resp.status().as_u16();
        let retry_after = resp
            .headers()
            .get(reqwest::header::RETRY_AFTER)
            .and_then(|v| v.to_str().ok())
            .and_then(parse_retry_after);
        let is_sse = resp
            .headers()
            .get(reqwest::header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.starts_with("text/event-stream"));
        if (200..300).contains(&status) && is_sse {
            let (attempt, first) = self.read_stream(resp, status, t0);
            return done(attempt, first);
        }
        let text = match resp.text() {
            Ok(t) => self.redact(&t),
            Err(e) => return done(Attempt::Failed(self.transport_failure(&e)), None),
        };
        if !(200..300).contains(&status) {
            let failed = Failed::Status {
                status,
                body: text,
                retry_after,
            };
            return done(Attempt::Failed(failed), None);
        }
        // A server that ignores `stream: true` answers with one JSON body: take it.
        let attempt = match parse_completion(&text) {
            Ok(c) => Attempt::Completion(c),
            Err(e) => Attempt::Failed(Failed::Malformed {
                status,
                message: e.to_string(),
                body: text,
            }),
        };
        done(attempt, None)
    }

    /// A failed send or body read. With streaming on, reqwest's timeout is the idle timeout.
    fn transport_failure(&self, e: &reqwest::Error) -> Failed {
        let message = self.redact(&error_chain(e));
        if e.is_timeout() && self.config.stream {
            Failed::IdleTimeout(message)
        } else if e.is_timeout() {
            Failed::Timeout(message)
        } else if e.is_connect() {
            Failed::Connect(message)
        } else {
            Failed::Transport(message)
        }
    }

    /// Read a streamed answer to its end; also returns the seconds to its first event.
    fn read_stream(
        &self,
        resp: reqwest::blocking::Response,
        status: u16,
        t0: Instant,
    ) -> (Attempt, Option<f64>) {
        let total = Duration::from_secs_f64(self.config.timeout_s);
        let mut events = SseReader::new(BufReader::new(resp));
        let mut acc = StreamAccumulator::default();
        let mut first = None;
        loop {
            let data = match events.next_data() {
                Ok(Some(data)) => data,
                Ok(None) => break,
                Err(e) => {
                    let message = format!(
                        "{} after {} streamed event(s)",
                        self.redact(&error_chain(&e)),
                        acc.events()
                    );
                    let failed = if is_read_timeout(&e) {
                        Failed::IdleTimeout(message)
                    } else {
                        Failed::Transport(message)
                    };
                    return (Attempt::Failed(failed), first);
                }
            };
            first.get_or_insert_with(|| t0.elapsed().as_secs_f64());
            match acc.push(&data) {
                Ok(true) => break,
                Ok(false) => {}
                Err(e) => {
                    let body = self.redact(&data);
                    let message = e.to_string();
                    let failed = Failed::Malformed {
                        status,
                        message,
                        body,
                    };
                    return (Attempt::Failed(failed), first);
                }
            }
            if t0.elapsed() > total {
                let message = format!(
                    "the stream was still going after {} s ({} events)",
                    self.config.timeout_s,
                    acc.events()
                );
                return (Attempt::Failed(Failed::Timeout(message)), first);
            }
        }
        let attempt = match acc.finish() {
            Ok(c) => Attempt::Completion(c),
            Err(e @ WireError::Unfinished(_)) => Attempt::Failed(Failed::Transport(e.to_string())),
            Err(e) => Attempt::Failed(Failed::Malformed {
                status,
                message: e.to_string(),
                body: String::new(),
            }),
        };
        (attempt, first)
    }

    /// The log record of an attempt, before its outcome is known.
    fn record_for(&self, call: &Call<'_>, start_unix: f64, sent: &Sent) -> CallRecord {
        let log_messages = call.attempt == 1 && self.config.log_prompts;
        CallRecord {
            call_id: call.call_id.unwrap_or(0),
            time: rfc3339(start_unix),
            time_unix_s: start_unix,
            role: call.ctx.role.clone(),
            label: call.ctx.label.clone(),
            individual: call.ctx.individual,
            turn: call.ctx.turn,
            attempt: call.attempt,
            model: call.model.clone(),
            server_model: None,
            stream: self.config.stream,
            outcome: Outcome::Ok,
            retry: None,
            http_status: None,
            finish_reason: None,
            max_tokens: call.max_tokens,
            prompt_tokens: None,
            completion_tokens: None,
            reasoning_tokens: None,
            latency_s: sent.latency_s,
            first_event_s: sent.first_event_s,
            error: None,
            response: None,
            reasoning: None,
            messages: log_messages.then(|| {
                call.req
                    .messages
                    .iter()
                    .map(|m| Message {
                        role: m.role,
                        content: self.redact(&m.content),
                    })
                    .collect()
            }),
        }
    }

    /// A completion: the answer, a length retry, or an empty answer.
    fn on_completion(&self, call: &mut Call<'_>, rec: &mut CallRecord, comp: Completion) -> Next {
        let c = &self.config;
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
        rec.outcome = match (empty, length) {
            (true, _) => Outcome::Empty,
            (false, true) => Outcome::Truncated,
            (false, false) => Outcome::Ok,
        };
        let probe = call.policy == Policy::Probe;
        if (empty || length) && !probe && call.length_retries < c.length_retries {
            rec.retry = Some(self.grow_token_limit(call, empty, comp.finish_reason.as_deref()));
            return Next::Again(Duration::ZERO);
        }
        if empty && !probe {
            return Next::Fail(LlmError::EmptyContent {
                attempts: call.attempt,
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
        Next::Done(ChatReply {
            content: comp.content,
            answer: split.answer,
            thought,
            finish_reason: comp.finish_reason,
            truncated: length,
            usage: comp.usage,
            model: comp.model,
            attempts: call.attempt,
            latency_s: call.started.elapsed().as_secs_f64(),
            call_id: call.call_id,
        })
    }

    /// Raise the call's token limit for a length retry; says why, for the log.
    fn grow_token_limit(&self, call: &mut Call<'_>, empty: bool, finish: Option<&str>) -> String {
        call.length_retries += 1;
        let grown = ((f64::from(call.max_tokens) * self.config.length_retry_growth).ceil() as u32)
            .max(call.max_tokens);
        call.max_tokens = grown;
        let why = if empty {
            "empty answer"
        } else {
            "finish_reason \"length\""
        };
        format!(
            "{why} (finish_reason {:?}): retrying with {} {grown}",
            finish.unwrap_or("none"),
            call.token_field
        )
    }

    /// What a failed attempt means: its outcome, message, error and whether to retry.
    fn failure(&self, failed: Failed, latency_s: f64) -> Failure {
        let (url, c) = (self.url.clone(), &self.config);
        let (outcome, summary, error) = match failed {
            Failed::Status {
                status,
                body,
                retry_after,
            } => return self.status_failure(status, &body, retry_after, latency_s),
            Failed::Malformed {
                status,
                message,
                body,
            } => return malformed_failure(url, status, message, &body),
            Failed::Timeout(m) => (
                Outcome::Timeout,
                format!("timed out after {} s: {m}", c.timeout_s),
                LlmError::Timeout {
                    url,
                    attempts: 0,
                    timeout_s: c.timeout_s,
                },
            ),
            Failed::IdleTimeout(m) => (
                Outcome::IdleTimeout,
                format!("silent for {} s: {m}", c.idle_timeout_s),
                LlmError::IdleTimeout {
                    url,
                    attempts: 0,
                    idle_s: c.idle_timeout_s,
                },
            ),
            Failed::Connect(m) => (
                Outcome::ConnectError,
                m.clone(),
                LlmError::Connect {
                    url,
                    attempts: 0,
                    message: m,
                },
            ),
            Failed::Transport(m) => (
                Outcome::TransportError,
                m.clone(),
                LlmError::RetriesExhausted {
                    url,
                    attempts: 0,
                    last: m,
                },
            ),
        };
        Failure {
            outcome,
            summary,
            http_status: None,
            response: None,
            retryable: true,
            retry_after: None,
            error,
        }
    }

    /// A non-2xx answer: retried (408, 409, 429 rate limits, 5xx but 504) or not.
    fn status_failure(
        &self,
        status: u16,
        body: &str,
        retry_after: Option<Duration>,
        latency_s: f64,
    ) -> Failure {
        let url = self.url.clone();
        let message = body_message(body);
        let summary = format!("HTTP {status}: {message}");
        let error = if quota_exhausted(status, body, retry_after) {
            LlmError::QuotaExhausted { url, message }
        } else if status == 504 {
            LlmError::GatewayTimeout {
                url,
                after_s: latency_s,
                message,
            }
        } else if retryable_status(status) {
            LlmError::RetriesExhausted {
                url,
                attempts: 0,
                last: summary.clone(),
            }
        } else {
            LlmError::Rejected {
                url,
                status,
                message,
            }
        };
        Failure {
            outcome: Outcome::HttpError,
            http_status: Some(status),
            response: Some(snippet(body, BODY_SNIPPET_CHARS)),
            retryable: matches!(error, LlmError::RetriesExhausted { .. }),
            summary,
            retry_after,
            error,
        }
    }

    /// Log a failed attempt and retry it (after a delay) or give up.
    fn on_failure(&self, call: &mut Call<'_>, rec: &mut CallRecord, f: Failure) -> Next {
        let c = &self.config;
        rec.outcome = f.outcome;
        rec.error = Some(f.summary.clone());
        rec.http_status = f.http_status;
        rec.response = f.response;
        if f.retryable && call.policy == Policy::Normal && call.retries < c.max_retries {
            call.retries += 1;
            let (delay, source) = match f.retry_after {
                Some(d) => (
                    d.min(Duration::from_secs_f64(c.retry_after_max_s)),
                    "Retry-After",
                ),
                None => {
                    let mut rng = self.rng.lock().unwrap_or_else(PoisonError::into_inner);
                    (
                        backoff(call.retries, c.backoff_base_s, c.backoff_max_s, &mut rng),
                        "backoff",
                    )
                }
            };
            rec.retry = Some(format!(
                "{}: retry {}/{} after {:.3} s ({source})",
                f.summary,
                call.retries,
                c.max_retries,
                delay.as_secs_f64()
            ));
            return Next::Again(delay);
        }
        Next::Fail(with_attempts(f.error, call.attempt))
    }

    fn record(&self, rec: &CallRecord) -> Result<(), LlmError> {
        match &self.log {
            Some(log) => log.append(rec),
            None => Ok(()),
        }
    }
}

/// A 2xx answer that is not a chat completion: not retried.
fn malformed_failure(url: String, status: u16, message: String, body: &str) -> Failure {
    Failure {
        outcome: Outcome::Malformed,
        summary: message.clone(),
        http_status: Some(status),
        response: Some(snippet(body, BODY_SNIPPET_CHARS)),
        retryable: false,
        retry_after: None,
        error: LlmError::Malformed {
            url,
            message: format!("{message}; body: {}", snippet(body, 200)),
        },
    }
}

/// The error with the number of attempts the call made.
fn with_attempts(mut e: LlmError, n: u32) -> LlmError {
    match &mut e {
        LlmError::Timeout { attempts, .. }
        | LlmError::IdleTimeout { attempts, .. }
        | LlmError::Connect { attempts, .. }
        | LlmError::RetriesExhausted { attempts, .. } => *attempts = n,
        _ => {}
    }
    e
}
