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
