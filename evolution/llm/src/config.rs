//! [`LlmConfig`]: everything about how to reach the chat-completions server and how hard to
//! retry. One serde section of the run's config file (every field optional there; unknown
//! fields are an error so typos are caught).

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::error::LlmError;

/// Connection, sampling, retry and logging settings for the LLM client.
///
/// The API key is deliberately not a field: it is read from the variables named in
/// [`LlmConfig::api_key_env`] so that it never lands in a config file or a run directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmConfig {
    /// Base URL ending in `/v1`; requests go to `{base_url}/chat/completions`
    /// (default: `"http://127.0.0.1:8080/v1"`, llama.cpp's usual port).
    pub base_url: String,
    /// Model name sent as `"model"`; llama.cpp accepts any name, Ollama/vLLM/hosted APIs need
    /// the served id (see `GET {base_url}/models`) (default: `""`, which is rejected: set it).
    pub model: String,
    /// Model for the critic role, when it differs from [`LlmConfig::model`] (default: `None`).
    pub critic_model: Option<String>,
    /// Environment variables searched, in order, for the API key; a local server needs none
    /// (default: `["MORPHOGEN_API_KEY", "OPENAI_API_KEY"]`).
    pub api_key_env: Vec<String>,
    /// Sampling temperature; not sent when [`LlmConfig::reasoning_model`] is set (default: `0.7`).
    pub temperature: f64,
    /// Nucleus sampling `top_p`; not sent when `None` or for reasoning models (default: `None`).
    pub top_p: Option<f64>,
    /// Completion token limit per request (default: `4096`).
    pub max_tokens: u32,
    /// OpenAI reasoning models (o-series, gpt-5): send `max_completion_tokens` instead of
    /// `max_tokens` and omit `temperature`/`top_p` (default: `false`).
    pub reasoning_model: bool,
    /// `reasoning_effort` sent when set, e.g. `"low"` or (Ollama) `"none"` (default: `None`).
    pub reasoning_effort: Option<String>,
    /// Sampling seed sent with every request that does not carry its own (default: `None`).
    pub seed: Option<u64>,
    /// Ask for the answer as a stream of server-sent events (`"stream": true`), so long
    /// answers keep data flowing through proxies with idle timeouts, and a stalled server is
    /// noticed after [`LlmConfig::idle_timeout_s`] (default: `true`).
    pub stream: bool,
    /// Total time one attempt may take, in seconds: the whole answer, streamed or not
    /// (default: `1800.0`).
    pub timeout_s: f64,
    /// Longest silence in a streamed answer, in seconds; the wait for the response headers
    /// (while the server reads the prompt) counts too (default: `300.0`).
    pub idle_timeout_s: f64,
    /// TCP connect timeout in seconds (default: `10.0`).
    pub connect_timeout_s: f64,
    /// Most requests in flight at once across all threads sharing the client (default: `4`).
    pub max_concurrency: usize,
    /// Retries after a timeout, connection error, 408, 409, 429 or 5xx (default: `5`).
    pub max_retries: u32,
    /// First backoff delay in seconds; doubles per retry, with jitter (default: `1.0`).
    pub backoff_base_s: f64,
    /// Largest backoff delay in seconds (default: `30.0`).
    pub backoff_max_s: f64,
    /// Largest `Retry-After` honoured, in seconds; longer waits are cut to this (default: `120.0`).
    pub retry_after_max_s: f64,
    /// Extra attempts when the model stops at the token limit (`finish_reason: "length"`) or
    /// answers with empty content (default: `1`).
    pub length_retries: u32,
    /// Factor applied to the token limit on each such retry (default: `2.0`).
    pub length_retry_growth: f64,
    /// Consecutive chat calls that fail with a setup failure (unreachable server, rejected
    /// key, unknown model, exhausted quota, retries exhausted; see
    /// [`crate::LlmError::is_setup_failure`]) after which the client stops calling and every
    /// further call fails at once with [`crate::LlmError::Halted`]; `0` never stops
    /// (default: `5`).
    pub max_consecutive_failures: u32,
    /// Answers per candidate in the repair conversation, the first included (default: `3`).
    pub repair_attempts: u32,
    /// Longest critique kept as a child's focus areas, in characters (default: `2000`).
    pub critic_max_chars: usize,
    /// Write the request messages into the call log (first attempt of each call) (default: `true`).
    pub log_prompts: bool,
    /// Seed of the backoff jitter (default: `0`).
    pub jitter_seed: u64,
    /// Raw JSON merged into the top level of every request body (the SDKs' `extra_body`), e.g.
    /// `{"chat_template_kwargs": {"enable_thinking": false}, "top_k": 20}` (default: empty).
    pub extra_body: Map<String, Value>,
}

impl Default for LlmConfig {
    fn default() -> Self {
        Self {
            base_url: "http://127.0.0.1:8080/v1".to_string(),
            model: String::new(),
            critic_model: None,
            api_key_env: vec![
                "MORPHOGEN_API_KEY".to_string(),
                "OPENAI_API_KEY".to_string(),
            ],
            temperature: 0.7,
            top_p: None,
            max_tokens: 4096,
            reasoning_model: false,
            reasoning_effort: None,
            seed: None,
            stream: true,
            timeout_s: 1800.0,
            idle_timeout_s: 300.0,
            connect_timeout_s: 10.0,
            max_concurrency: 4,
            max_retries: 5,
            backoff_base_s: 1.0,
            backoff_max_s: 30.0,
            retry_after_max_s: 120.0,
            length_retries: 1,
            length_retry_growth: 2.0,
            max_consecutive_failures: 5,
            repair_attempts: 3,
            critic_max_chars: 2000,
            log_prompts: true,
            jitter_seed: 0,
            extra_body: Map::new(),
        }
    }
}

/// Body keys the client owns; `extra_body` may not set them.
const RESERVED_BODY_KEYS: &[&str] = &["messages", "stream", "stream_options", "n"];

impl LlmConfig {
    /// The config for `base_url` and `model`, everything else default.
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> Self {
        Self {
            base_url: base_url.into(),
            model: model.into(),
            ..Self::default()
        }
    }

    /// `base_url` without a trailing `/` or a pasted `/chat/completions`.
    pub fn normalized_base_url(&self) -> String {
        let mut url = self.base_url.trim().trim_end_matches('/').to_string();
        if let Some(stripped) = url.strip_suffix("/chat/completions") {
            url = stripped.trim_end_matches('/').to_string();
        }
        url
    }

    /// The model for the critic role.
    pub fn critic_model(&self) -> &str {
        self.critic_model.as_deref().unwrap_or(&self.model)
    }

    /// Check every field; the error names the field and what is wrong with it.
    pub fn validate(&self) -> Result<(), LlmError> {
        let bad = |msg: String| Err(LlmError::Config(msg));
        let url = self.normalized_base_url();
        if !(url.starts_with("http://") || url.starts_with("https://")) {
            return bad(format!(
                "base_url {:?} must start with http:// or https:// (e.g. http://127.0.0.1:8080/v1)",
                self.base_url
            ));
        }
        if self.model.trim().is_empty() {
            return bad(
                "model is empty: set it (--model NAME); llama.cpp accepts any name, Ollama/vLLM \
                 and hosted APIs need the served id listed by GET {base_url}/models"
                    .to_string(),
            );
        }
        if !(0.0..=2.0).contains(&self.temperature) {
            return bad(format!(
                "temperature {} must be within 0..=2",
                self.temperature
            ));
        }
        if let Some(p) = self.top_p
            && !(p > 0.0 && p <= 1.0)
        {
            return bad(format!("top_p {p} must be within (0, 1]"));
        }
        if self.max_tokens == 0 {
            return bad("max_tokens must be at least 1".to_string());
        }
        for (name, value) in [
            ("timeout_s", self.timeout_s),
            ("connect_timeout_s", self.connect_timeout_s),
            ("idle_timeout_s", self.idle_timeout_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return bad(format!(
                    "{name} {value} must be a positive number of seconds"
                ));
            }
        }
        for (name, value) in [
            ("backoff_base_s", self.backoff_base_s),
            ("backoff_max_s", self.backoff_max_s),
            ("retry_after_max_s", self.retry_after_max_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return bad(format!(
                    "{name} {value} must be a non-negative number of seconds"
                ));
            }
        }
        if self.max_concurrency == 0 {
            return bad("max_concurrency must be at least 1".to_string());
        }
        if !(self.length_retry_growth.is_finite() && self.length_retry_growth >= 1.0) {
            return bad(format!(
                "length_retry_growth {} must be at least 1",
                self.length_retry_growth
            ));
        }
        if self.repair_attempts == 0 {
            return bad("repair_attempts must be at least 1".to_string());
        }
        if self.critic_max_chars == 0 {
            return bad("critic_max_chars must be at least 1".to_string());
        }
        if let Some(key) = RESERVED_BODY_KEYS
            .iter()
            .find(|k| self.extra_body.contains_key(**k))
        {
            return bad(format!(
                "extra_body may not set {key:?}: the client owns it"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_need_a_model_and_everything_else_is_valid() {
        let err = LlmConfig::default().validate().unwrap_err().to_string();
        assert!(err.contains("model is empty"), "{err}");
        LlmConfig::new("http://localhost:11434/v1", "qwen3:8b")
            .validate()
            .unwrap();
    }

    #[test]
    fn bad_fields_are_named() {
        let mut c = LlmConfig::new("localhost:8080", "m");
        assert!(c.validate().unwrap_err().to_string().contains("base_url"));
        c.base_url = "http://x/v1".into();
        c.temperature = 3.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("temperature")
        );
        c.temperature = 0.5;
        c.extra_body.insert("stream".into(), Value::Bool(true));
        assert!(c.validate().unwrap_err().to_string().contains("\"stream\""));
    }

    #[test]
    fn base_url_is_normalized_and_config_loads_from_json_with_unknown_fields_rejected() {
        let c: LlmConfig = serde_json::from_str(
            r#"{"base_url": "http://h:1/v1/chat/completions/", "model": "m", "max_retries": 2}"#,
        )
        .unwrap();
        assert_eq!(c.normalized_base_url(), "http://h:1/v1");
        assert_eq!(c.max_retries, 2);
        assert_eq!(c.max_tokens, 4096);
        let err = serde_json::from_str::<LlmConfig>(r#"{"modle": "m"}"#).unwrap_err();
        assert!(err.to_string().contains("modle"), "{err}");
    }
}
