//! [`LlmError`]: why a chat call failed, worded for the person running the evolution. Every
//! message is built from redacted text, so the API key never appears in one.

use thiserror::Error;

/// A failed chat call (after any retries), a bad configuration or an unwritable call log.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum LlmError {
    /// The configuration is unusable; the message names the field.
    #[error("invalid LLM configuration: {0}")]
    Config(String),
    /// Every attempt failed to connect.
    #[error(
        "could not connect to {url} after {attempts} attempt(s): {message} \
         (is the server running and is --llm-url right?)"
    )]
    Connect {
        /// The endpoint.
        url: String,
        /// HTTP attempts made.
        attempts: u32,
        /// The last transport error.
        message: String,
    },
    /// Every attempt timed out.
    #[error("request to {url} timed out after {timeout_s} s on each of {attempts} attempt(s)")]
    Timeout {
        /// The endpoint.
        url: String,
        /// HTTP attempts made.
        attempts: u32,
        /// The per-attempt timeout.
        timeout_s: f64,
    },
    /// A streamed answer went silent for longer than the idle timeout on every attempt.
    #[error(
        "the stream from {url} went silent for more than {idle_s} s on each of {attempts} \
         attempt(s) (raise idle_timeout_s if the server takes that long to read the prompt)"
    )]
    IdleTimeout {
        /// The endpoint.
        url: String,
        /// HTTP attempts made.
        attempts: u32,
        /// The idle timeout.
        idle_s: f64,
    },
    /// HTTP 429 saying the account's quota or credit is used up: not retried, since waiting
    /// does not refill it.
    #[error(
        "server at {url} says the quota is exhausted (HTTP 429: {message}); not retried: add \
         credit or raise the limit, or point --llm-url/--model elsewhere, then --resume the run"
    )]
    QuotaExhausted {
        /// The endpoint.
        url: String,
        /// The server's message.
        message: String,
    },
    /// HTTP 504 from a proxy or gateway in front of the server: not retried, since the same
    /// long generation would time out again (and may still be running on the server).
    #[error(
        "a gateway in front of {url} gave up after {after_s:.1} s (HTTP 504: {message}); not \
         retried: keep stream = true so data keeps flowing, or raise the proxy's timeout"
    )]
    GatewayTimeout {
        /// The endpoint.
        url: String,
        /// Seconds the attempt took.
        after_s: f64,
        /// The body's message.
        message: String,
    },
    /// The client stopped calling after too many consecutive setup failures (see
    /// [`LlmError::is_setup_failure`]); no request was sent.
    #[error(
        "stopped calling the LLM after {failures} consecutive failed calls \
         (max_consecutive_failures); the last: {last}"
    )]
    Halted {
        /// Consecutive failed calls.
        failures: u32,
        /// The last failure.
        last: String,
    },
    /// A client error other than 408/409/429: not retried, since the same request would fail again.
    #[error("server at {url} refused the request with HTTP {status}: {message}")]
    Rejected {
        /// The endpoint.
        url: String,
        /// HTTP status.
        status: u16,
        /// The server's `error.message` (or body).
        message: String,
    },
    /// A retryable status (408, 409, 429, 5xx) or transport error persisted through every retry.
    #[error("server at {url} kept failing after {attempts} attempt(s); last: {last}")]
    RetriesExhausted {
        /// The endpoint.
        url: String,
        /// HTTP attempts made.
        attempts: u32,
        /// The last failure, e.g. `HTTP 503: loading model`.
        last: String,
    },
    /// A 2xx answer that is not a chat completion (or carries an `error` object).
    #[error("server at {url} sent something that is not a chat completion: {message}")]
    Malformed {
        /// The endpoint.
        url: String,
        /// What was wrong, with a snippet of the body.
        message: String,
    },
    /// The model produced no content even after the empty/length retries.
    #[error(
        "the model returned empty content on {attempts} attempt(s) (last finish_reason: \
         {finish_reason}); a thinking model may have spent max_tokens on reasoning: raise \
         max_tokens or turn thinking off via extra_body"
    )]
    EmptyContent {
        /// HTTP attempts made.
        attempts: u32,
        /// The last `finish_reason` (or `none`).
        finish_reason: String,
    },
    /// The call log could not be opened or written.
    #[error("call log {path}: {message}")]
    Log {
        /// The log file.
        path: String,
        /// The I/O error.
        message: String,
    },
}

impl LlmError {
    /// Whether the failure says the server, the network, the key or the model is unusable (as
    /// opposed to one bad answer or one bad request): connection failures, timeouts, retries
    /// exhausted, 401/403/404, exhausted quota, gateway timeouts, answers that are not chat
    /// completions. These count towards `max_consecutive_failures`.
    pub fn is_setup_failure(&self) -> bool {
        match self {
            LlmError::Connect { .. }
            | LlmError::Timeout { .. }
            | LlmError::IdleTimeout { .. }
            | LlmError::RetriesExhausted { .. }
            | LlmError::QuotaExhausted { .. }
            | LlmError::GatewayTimeout { .. }
            | LlmError::Malformed { .. }
            | LlmError::Halted { .. } => true,
            LlmError::Rejected { status, .. } => matches!(status, 401 | 403 | 404),
            LlmError::Config(_) | LlmError::EmptyContent { .. } | LlmError::Log { .. } => false,
        }
    }
}
