//! Pre-flight: before a run spends minutes training, check that the server answers, the key is
//! accepted, the model is served and its context holds the run's largest prompt plus an answer.
//! Each failure is one [`PreflightError`] naming the cause and the fix.
//!
//! Steps: `GET {base_url}/models` (a 404 there is fine: not every server lists models), the
//! model and critic model looked up in that list (llama.cpp answers to any name, so its list is
//! not binding), the context size read from the listing (llama.cpp `meta.n_ctx`, vLLM
//! `max_model_len`, OpenRouter/LM Studio `context_length`), then one real 1-token chat request
//! with the prompt, whose `usage.prompt_tokens` is the prompt's size in the server's own
//! tokenizer (logged with role `preflight`).

use std::time::Instant;

use serde_json::Value;
use thiserror::Error;

use crate::client::{CallContext, ChatRequest, LlmClient};
use crate::error::LlmError;
use crate::wire::Message;

/// One model in `GET /models`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelEntry {
    /// `id`.
    pub id: String,
    /// `owned_by` (`llamacpp` for llama.cpp's server).
    pub owned_by: Option<String>,
    /// Context window in tokens, when the listing states it.
    pub context: Option<u64>,
}

impl ModelEntry {
    fn from_json(v: &Value) -> Option<Self> {
        let id = v.get("id")?.as_str()?.to_string();
        let num = |path: &[&str]| {
            path.iter()
                .try_fold(v, |node, key| node.get(key))
                .and_then(Value::as_u64)
        };
        let context = num(&["meta", "n_ctx"])
            .or_else(|| num(&["max_model_len"]))
            .or_else(|| num(&["context_length"]))
            .or_else(|| num(&["meta", "n_ctx_train"]));
        Some(Self {
            id,
            owned_by: v
                .get("owned_by")
                .and_then(Value::as_str)
                .map(str::to_string),
            context,
        })
    }

    /// Whether the entry is llama.cpp's, which answers to any model name.
    pub fn any_name_accepted(&self) -> bool {
        self.owned_by.as_deref() == Some("llamacpp")
    }
}

/// What the pre-flight found.
#[derive(Clone, Debug, PartialEq)]
pub struct Preflight {
    /// The models listed (empty when the server has no listing).
    pub models: Vec<ModelEntry>,
    /// The context window, when known.
    pub context: Option<u64>,
    /// The probe prompt's size in tokens, as the server counted it.
    pub prompt_tokens: Option<u64>,
    /// Seconds the checks took.
    pub seconds: f64,
}

/// Why the run cannot start; each message says the cause and the fix.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PreflightError {
    /// No connection (wrong URL or port, server down).
    #[error(
        "cannot reach the LLM server at {url}: {message}. Fix: start the server, or pass the \
         right --llm-url (the base URL ending in /v1)"
    )]
    Unreachable {
        /// What was asked.
        url: String,
        /// The transport error.
        message: String,
    },
    /// 401/403.
    #[error(
        "the LLM server at {url} refused the API key (HTTP {status}: {message}). Fix: export \
         MORPHOGEN_API_KEY (or OPENAI_API_KEY) with a key it accepts"
    )]
    Unauthorized {
        /// What was asked.
        url: String,
        /// 401 or 403.
        status: u16,
        /// The server's message.
        message: String,
    },
    /// The model is not served.
    #[error(
        "model {model:?} is not served by {url} ({available}). Fix: pass --model with one of \
         the served ids"
    )]
    UnknownModel {
        /// The model asked for.
        model: String,
        /// The server.
        url: String,
        /// What it serves, or the server's message.
        available: String,
    },
    /// The context cannot hold the prompt plus an answer.
    #[error(
        "the context of model {model:?} ({context} tokens) cannot hold the run's largest prompt \
         ({prompt_tokens} tokens) plus an answer of max_tokens = {max_tokens}. Fix: restart the \
         server with a larger context (llama.cpp -c, Ollama num_ctx, vLLM --max-model-len) or \
         lower max_tokens"
    )]
    ContextTooSmall {
        /// The model.
        model: String,
        /// Its context window.
        context: u64,
        /// The prompt's size.
        prompt_tokens: u64,
        /// The answer's token limit.
        max_tokens: u32,
    },
    /// The quota is used up.
    #[error("{0}. Fix: add credit or raise the limit, or use another server")]
    Quota(String),
    /// Any other failure of the checks.
    #[error("the LLM pre-flight check failed: {0}")]
    Failed(LlmError),
}

/// Phrases of a 400 that mean the prompt does not fit the context.
const CONTEXT_PHRASES: &[&str] = &[
    "exceed_context_size",
    "exceeds the available context",
    "context_length_exceeded",
    "maximum context length",
    "context window",
];

impl PreflightError {
    /// The pre-flight verdict on a failed listing or probe.
    fn from_llm(e: LlmError, model: &str) -> Self {
        match e {
            LlmError::Connect { url, message, .. } => Self::Unreachable { url, message },
            LlmError::Timeout { url, timeout_s, .. } => Self::Unreachable {
                url,
                message: format!("no answer within {timeout_s} s"),
            },
            LlmError::Rejected {
                url,
                status: status @ (401 | 403),
                message,
            } => Self::Unauthorized {
                url,
                status,
                message,
            },
            LlmError::Rejected {
                url,
                status: 404,
                message,
            } => Self::UnknownModel {
                model: model.to_string(),
                url,
                available: format!("HTTP 404: {message}"),
            },
            e @ LlmError::QuotaExhausted { .. } => Self::Quota(e.to_string()),
            other => Self::Failed(other),
        }
    }
}

impl LlmClient {
    /// The models at `GET {base_url}/models`, with their context windows when listed.
    pub fn models(&self) -> Result<Vec<ModelEntry>, LlmError> {
        let url = format!("{}/models", self.config().normalized_base_url());
        let value = self.get_json(&url)?;
        value
            .get("data")
            .and_then(Value::as_array)
            .map(|d| d.iter().filter_map(ModelEntry::from_json).collect())
            .ok_or_else(|| LlmError::Malformed {
                url,
                message: "no \"data\" list of models".to_string(),
            })
    }

    /// Model ids served at `GET {base_url}/models`. Not retried.
    pub fn list_models(&self) -> Result<Vec<String>, LlmError> {
        Ok(self.models()?.into_iter().map(|m| m.id).collect())
    }

    /// Check the server, the key, the model (and critic model) and the context against
    /// `prompt`, the largest prompt the run will send (see the module doc).
    pub fn preflight(&self, prompt: &[Message]) -> Result<Preflight, PreflightError> {
        let t0 = Instant::now();
        let c = self.config();
        let models = match self.models() {
            Ok(m) => m,
            Err(LlmError::Rejected { status: 404, .. }) => Vec::new(),
            Err(e) => return Err(PreflightError::from_llm(e, &c.model)),
        };
        let mut context = None;
        for name in [c.model.as_str(), c.critic_model()] {
            context = context.or(check_listed(&models, name, &self.config().base_url)?);
        }
        let probe = ChatRequest {
            max_tokens: Some(1),
            ..ChatRequest::new(prompt.to_vec())
        };
        let reply = match self.probe(&probe, &CallContext::new("preflight")) {
            Ok(r) => r,
            Err(LlmError::Rejected {
                status: 400,
                message,
                ..
            }) if is_context_error(&message) => {
                return Err(PreflightError::ContextTooSmall {
                    model: c.model.clone(),
                    context: context.unwrap_or(0),
                    prompt_tokens: number_after(&message, "request (").unwrap_or(0),
                    max_tokens: c.max_tokens,
                });
            }
            Err(e) => return Err(PreflightError::from_llm(e, &c.model)),
        };
        let prompt_tokens = reply.usage.prompt_tokens;
        if let (Some(ctx), Some(p)) = (context, prompt_tokens)
            && p + u64::from(c.max_tokens) > ctx
        {
            return Err(PreflightError::ContextTooSmall {
                model: c.model.clone(),
                context: ctx,
                prompt_tokens: p,
                max_tokens: c.max_tokens,
            });
        }
        Ok(Preflight {
            models,
            context,
            prompt_tokens,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

/// The listed context of `name`; an error when a binding list lacks it.
fn check_listed(
    models: &[ModelEntry],
    name: &str,
    url: &str,
) -> Result<Option<u64>, PreflightError> {
    if models.is_empty() {
        return Ok(None);
    }
    if let Some(m) = models.iter().find(|m| m.id == name) {
        return Ok(m.context);
    }
    if let [only] = models
        && only.any_name_accepted()
    {
        return Ok(only.context);
    }
    let ids: Vec<&str> = models.iter().map(|m| m.id.as_str()).collect();
    Err(PreflightError::UnknownModel {
        model: name.to_string(),
        url: url.to_string(),
        available: format!("it serves: {}", ids.join(", ")),
    })
}

fn is_context_error(message: &str) -> bool {
    let lower = message.to_ascii_lowercase();
    CONTEXT_PHRASES.iter().any(|p| lower.contains(p))
}

/// The number right after `marker` in `text` (llama.cpp: "request (11435 tokens) exceeds…").
fn number_after(text: &str, marker: &str) -> Option<u64> {
    let rest = &text[text.find(marker)? + marker.len()..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn context_is_read_from_each_servers_listing() {
        let ctx = |v: Value| ModelEntry::from_json(&v).and_then(|m| m.context);
        assert_eq!(
            ctx(
                json!({"id": "a", "owned_by": "llamacpp", "meta": {"n_ctx": 4096, "n_ctx_train": 8192}})
            ),
            Some(4096)
        );
        assert_eq!(ctx(json!({"id": "a", "max_model_len": 32768})), Some(32768));
        assert_eq!(
            ctx(json!({"id": "a", "context_length": 128000})),
            Some(128000)
        );
        assert_eq!(ctx(json!({"id": "a"})), None);
        assert!(ModelEntry::from_json(&json!({"name": "no id"})).is_none());
    }

    #[test]
    fn listed_models_bind_except_llama_cpp() {
        let entry = |id: &str, owner: &str| ModelEntry {
            id: id.into(),
            owned_by: Some(owner.into()),
            context: Some(10),
        };
        let vllm = [entry("qwen", "vllm"), entry("llama", "vllm")];
        assert_eq!(check_listed(&vllm, "qwen", "u"), Ok(Some(10)));
        let err = check_listed(&vllm, "qwne", "u").unwrap_err().to_string();
        assert!(
            err.contains("\"qwne\"") && err.contains("qwen, llama"),
            "{err}"
        );
        assert_eq!(
            check_listed(&[entry("local", "llamacpp")], "anything", "u"),
            Ok(Some(10))
        );
        assert_eq!(check_listed(&[], "x", "u"), Ok(None));
    }

    #[test]
    fn context_errors_are_recognised() {
        let m = "request (11435 tokens) exceeds the available context size (4096 tokens), try increasing it";
        assert!(is_context_error(m));
        assert_eq!(number_after(m, "request ("), Some(11435));
        assert!(is_context_error(
            "This model's maximum context length is 4096 tokens."
        ));
        assert!(!is_context_error("Expected 'messages' to be an array"));
    }
}
