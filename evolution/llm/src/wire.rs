//! The OpenAI chat-completions wire format: request messages, and a tolerant reading of the
//! response (`content` as string, null or parts; `reasoning_content` *and* vLLM's newer
//! `reasoning`; optional `usage`; `choices` possibly null).

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Who speaks a chat message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Instructions.
    System,
    /// The caller.
    User,
    /// The model.
    Assistant,
}

/// One chat message.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Message {
    /// Speaker.
    pub role: Role,
    /// Text.
    pub content: String,
}

impl Message {
    /// A system message.
    pub fn system(content: impl Into<String>) -> Self {
        Self {
            role: Role::System,
            content: content.into(),
        }
    }
    /// A user message.
    pub fn user(content: impl Into<String>) -> Self {
        Self {
            role: Role::User,
            content: content.into(),
        }
    }
    /// An assistant message.
    pub fn assistant(content: impl Into<String>) -> Self {
        Self {
            role: Role::Assistant,
            content: content.into(),
        }
    }
}

/// Token counts reported by the server (`usage`); absent counts are `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Usage {
    /// `usage.prompt_tokens`.
    pub prompt_tokens: Option<u64>,
    /// `usage.completion_tokens` (reasoning included, as the servers count it).
    pub completion_tokens: Option<u64>,
    /// `usage.total_tokens`.
    pub total_tokens: Option<u64>,
    /// `usage.completion_tokens_details.reasoning_tokens`.
    pub reasoning_tokens: Option<u64>,
}

/// The parts of one chat completion the client uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Completion {
    /// `choices[0].message.content`, parts joined, `""` when null.
    pub content: String,
    /// `reasoning` or `reasoning_content` (both read; joined if both are present and differ).
    pub reasoning: String,
    /// `choices[0].finish_reason`.
    pub finish_reason: Option<String>,
    /// `usage`.
    pub usage: Usage,
    /// The model name the server reports.
    pub model: Option<String>,
}

#[derive(Deserialize)]
struct RawCompletion {
    choices: Option<Vec<RawChoice>>,
    usage: Option<RawUsage>,
    model: Option<String>,
    error: Option<Value>,
}

#[derive(Deserialize)]
struct RawChoice {
    message: Option<RawMessage>,
    finish_reason: Option<String>,
}

#[derive(Deserialize)]
struct RawMessage {
    content: Option<Value>,
    reasoning_content: Option<String>,
    reasoning: Option<String>,
}

#[derive(Deserialize)]
struct RawUsage {
    prompt_tokens: Option<u64>,
    completion_tokens: Option<u64>,
    total_tokens: Option<u64>,
    completion_tokens_details: Option<RawDetails>,
}

#[derive(Deserialize)]
struct RawDetails {
    reasoning_tokens: Option<u64>,
}

/// Text of a `content` value: a string, or an array of `{"type":"text","text":…}` parts.
fn content_text(value: Option<Value>) -> String {
    match value {
        Some(Value::String(s)) => s,
        Some(Value::Array(parts)) => parts
            .iter()
            .filter_map(|p| p.get("text").and_then(Value::as_str))
            .collect::<Vec<_>>()
            .join(""),
        _ => String::new(),
    }
}

/// The human-readable message of an OpenAI-style error body, if it has one.
pub(crate) fn error_message(body: &str) -> Option<String> {
    let value: Value = serde_json::from_str(body).ok()?;
    let err = value.get("error")?;
    match err {
        Value::String(s) => Some(s.clone()),
        other => other
            .get("message")
            .and_then(Value::as_str)
            .map(str::to_string)
            .or_else(|| Some(other.to_string())),
    }
}

/// Parse a 2xx body; `Err` says what is wrong.
pub(crate) fn parse_completion(body: &str) -> Result<Completion, String> {
    let raw: RawCompletion =
        serde_json::from_str(body).map_err(|e| format!("invalid JSON ({e})"))?;
    if let Some(err) = raw.error {
        let msg = err
            .get("message")
            .and_then(Value::as_str)
            .map(str::to_string)
            .unwrap_or_else(|| err.to_string());
        return Err(format!("error object in a 2xx response: {msg}"));
    }
    let choice = raw
        .choices
        .and_then(|c| c.into_iter().next())
        .ok_or_else(|| "no choices in the response".to_string())?;
    let (content, reasoning) = match choice.message {
        Some(m) => {
            let a = m.reasoning.unwrap_or_default();
            let b = m.reasoning_content.unwrap_or_default();
            let reasoning = if a.is_empty() || a == b {
                b
            } else if b.is_empty() {
                a
            } else {
                format!("{a}\n{b}")
            };
            (content_text(m.content), reasoning)
        }
        None => return Err("choices[0] has no message".to_string()),
    };
    let usage = raw
        .usage
        .map(|u| Usage {
            prompt_tokens: u.prompt_tokens,
            completion_tokens: u.completion_tokens,
            total_tokens: u.total_tokens,
            reasoning_tokens: u.completion_tokens_details.and_then(|d| d.reasoning_tokens),
        })
        .unwrap_or_default();
    Ok(Completion {
        content,
        reasoning,
        finish_reason: choice.finish_reason,
        usage,
        model: raw.model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_both_reasoning_fields_null_content_and_usage_details() {
        let c = parse_completion(
            r#"{"choices":[{"message":{"role":"assistant","content":null,"reasoning":"r1"},
                "finish_reason":"length"}],
                "usage":{"prompt_tokens":5,"completion_tokens":7,"total_tokens":12,
                "completion_tokens_details":{"reasoning_tokens":7}}}"#,
        )
        .unwrap();
        assert_eq!(c.content, "");
        assert_eq!(c.reasoning, "r1");
        assert_eq!(c.finish_reason.as_deref(), Some("length"));
        assert_eq!(c.usage.reasoning_tokens, Some(7));
        let c = parse_completion(
            r#"{"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text","text":"b"}],
                "reasoning_content":"rc"}}]}"#,
        )
        .unwrap();
        assert_eq!((c.content.as_str(), c.reasoning.as_str()), ("ab", "rc"));
        assert_eq!(c.usage, Usage::default());
    }

    #[test]
    fn malformed_bodies_say_why() {
        assert!(
            parse_completion("<html>")
                .unwrap_err()
                .contains("invalid JSON")
        );
        assert!(
            parse_completion(r#"{"choices":null}"#)
                .unwrap_err()
                .contains("no choices")
        );
        assert!(
            parse_completion(r#"{"error":{"message":"boom"}}"#)
                .unwrap_err()
                .contains("boom")
        );
        assert_eq!(
            error_message(r#"{"error":{"message":"bad model"}}"#).as_deref(),
            Some("bad model")
        );
        assert_eq!(error_message("plain"), None);
    }
}
