//! The OpenAI chat-completions wire format: request messages, and a tolerant reading of the
//! response (`content` as string, null or parts; `reasoning_content` *and* vLLM's newer
//! `reasoning`; optional `usage`; `choices` possibly null), whole or streamed as
//! `chat.completion.chunk` deltas ([`StreamAccumulator`]).

use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

/// Why a 2xx body (or a stream) is not a chat completion.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub(crate) enum WireError {
    /// The body (or one event of the stream) is not JSON of the expected shape.
    #[error("invalid JSON ({0})")]
    Json(String),
    /// The server put an `error` object into a 2xx answer or into the stream.
    #[error("error object in a 2xx response: {0}")]
    ErrorObject(String),
    /// No `choices`.
    #[error("no choices in the response")]
    NoChoices,
    /// `choices[0]` without a `message`.
    #[error("choices[0] has no message")]
    NoMessage,
    /// The stream ended before `data: [DONE]` and before any `finish_reason`.
    #[error("the stream ended after {0} event(s) without a finish_reason or [DONE]")]
    Unfinished(u64),
}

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
struct RawChunk {
    choices: Option<Vec<RawDeltaChoice>>,
    usage: Option<RawUsage>,
    model: Option<String>,
    error: Option<Value>,
}

#[derive(Deserialize)]
struct RawDeltaChoice {
    delta: Option<RawMessage>,
    finish_reason: Option<String>,
}

/// A message or a streamed delta: the same three text fields.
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

/// `reasoning` and `reasoning_content` as one text (joined if both are present and differ).
fn join_reasoning(a: String, b: String) -> String {
    if a.is_empty() || a == b {
        b
    } else if b.is_empty() {
        a
    } else {
        format!("{a}\n{b}")
    }
}

fn error_object(err: &Value) -> WireError {
    WireError::ErrorObject(
        err.get("message")
            .and_then(Value::as_str)
            .map(str::to_string)
            .unwrap_or_else(|| err.to_string()),
    )
}

impl From<RawUsage> for Usage {
    fn from(u: RawUsage) -> Self {
        Usage {
            prompt_tokens: u.prompt_tokens,
            completion_tokens: u.completion_tokens,
            total_tokens: u.total_tokens,
            reasoning_tokens: u.completion_tokens_details.and_then(|d| d.reasoning_tokens),
        }
    }
}

/// Parse a 2xx body.
pub(crate) fn parse_completion(body: &str) -> Result<Completion, WireError> {
    let raw: RawCompletion =
        serde_json::from_str(body).map_err(|e| WireError::Json(e.to_string()))?;
    if let Some(err) = raw.error {
        return Err(error_object(&err));
    }
    let choice = raw
        .choices
        .and_then(|c| c.into_iter().next())
        .ok_or(WireError::NoChoices)?;
    let m = choice.message.ok_or(WireError::NoMessage)?;
    Ok(Completion {
        reasoning: join_reasoning(
            m.reasoning.unwrap_or_default(),
            m.reasoning_content.unwrap_or_default(),
        ),
        content: content_text(m.content),
        finish_reason: choice.finish_reason,
        usage: raw.usage.map(Usage::from).unwrap_or_default(),
        model: raw.model,
    })
}

/// A streamed completion being put together from the `data:` payloads of its events:
/// `choices[0].delta` content and reasoning (`reasoning_content` and `reasoning` deltas kept
/// apart, as in a whole message), the last `finish_reason`, the `usage` chunk
/// (`stream_options.include_usage`, whose `choices` is empty or null), and `[DONE]`.
#[derive(Debug, Default)]
pub(crate) struct StreamAccumulator {
    content: String,
    reasoning: String,
    reasoning_content: String,
    finish_reason: Option<String>,
    usage: Option<Usage>,
    model: Option<String>,
    events: u64,
    done: bool,
}

impl StreamAccumulator {
    /// Take one event's data; `Ok(true)` once `[DONE]` arrived (nothing more is read).
    pub fn push(&mut self, data: &str) -> Result<bool, WireError> {
        let data = data.trim();
        if data == "[DONE]" {
            self.done = true;
            return Ok(true);
        }
        self.events += 1;
        let chunk: RawChunk =
            serde_json::from_str(data).map_err(|e| WireError::Json(e.to_string()))?;
        if let Some(err) = chunk.error {
            return Err(error_object(&err));
        }
        if chunk.model.is_some() {
            self.model = chunk.model;
        }
        if let Some(u) = chunk.usage {
            self.usage = Some(u.into());
        }
        if let Some(choice) = chunk.choices.and_then(|c| c.into_iter().next()) {
            if let Some(d) = choice.delta {
                self.content.push_str(&content_text(d.content));
                self.reasoning
                    .push_str(d.reasoning.as_deref().unwrap_or(""));
                self.reasoning_content
                    .push_str(d.reasoning_content.as_deref().unwrap_or(""));
            }
            if choice.finish_reason.is_some() {
                self.finish_reason = choice.finish_reason;
            }
        }
        Ok(false)
    }

    /// Events taken so far (`[DONE]` not counted).
    pub fn events(&self) -> u64 {
        self.events
    }

    /// The completion, once the stream has ended (`[DONE]`, or a `finish_reason` before the
    /// connection closed).
    pub fn finish(self) -> Result<Completion, WireError> {
        if !self.done && self.finish_reason.is_none() {
            return Err(WireError::Unfinished(self.events));
        }
        if self.events == 0 {
            return Err(WireError::NoChoices);
        }
        Ok(Completion {
            content: self.content,
            reasoning: join_reasoning(self.reasoning, self.reasoning_content),
            finish_reason: self.finish_reason,
            usage: self.usage.unwrap_or_default(),
            model: self.model,
        })
    }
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
        assert!(matches!(
            parse_completion("<html>"),
            Err(WireError::Json(_))
        ));
        assert_eq!(
            parse_completion(r#"{"choices":null}"#),
            Err(WireError::NoChoices)
        );
        assert_eq!(
            parse_completion(r#"{"error":{"message":"boom"}}"#),
            Err(WireError::ErrorObject("boom".into()))
        );
        assert_eq!(
            error_message(r#"{"error":{"message":"bad model"}}"#).as_deref(),
            Some("bad model")
        );
        assert_eq!(error_message("plain"), None);
    }
}

#[cfg(test)]
mod stream_tests {
    use super::*;

    #[test]
    fn deltas_usage_chunk_and_done_make_one_completion() {
        let mut acc = StreamAccumulator::default();
        for data in [
            r#"{"model":"m","choices":[{"delta":{"role":"assistant","content":null}}]}"#,
            r#"{"choices":[{"delta":{"reasoning_content":"th"}}]}"#,
            r#"{"choices":[{"delta":{"reasoning_content":"ink"}}]}"#,
            r#"{"choices":[{"delta":{"content":"<mu"}}]}"#,
            r#"{"choices":[{"delta":{"content":"joco/>"},"finish_reason":"stop"}]}"#,
            r#"{"choices":null,"usage":{"prompt_tokens":3,"completion_tokens":4,"total_tokens":7}}"#,
        ] {
            assert!(!acc.push(data).unwrap());
        }
        assert!(acc.push("[DONE]").unwrap());
        assert_eq!(acc.events(), 6);
        let c = acc.finish().unwrap();
        assert_eq!(
            (c.content.as_str(), c.reasoning.as_str()),
            ("<mujoco/>", "think")
        );
        assert_eq!(c.finish_reason.as_deref(), Some("stop"));
        assert_eq!(
            (c.usage.prompt_tokens, c.usage.completion_tokens),
            (Some(3), Some(4))
        );
        assert_eq!(c.model.as_deref(), Some("m"));
    }

    #[test]
    fn a_cut_stream_and_an_error_event_are_errors() {
        let mut acc = StreamAccumulator::default();
        acc.push(r#"{"choices":[{"delta":{"content":"half"}}]}"#)
            .unwrap();
        assert_eq!(acc.finish(), Err(WireError::Unfinished(1)));
        let mut acc = StreamAccumulator::default();
        assert_eq!(
            acc.push(r#"{"error":{"message":"slot crashed"}}"#),
            Err(WireError::ErrorObject("slot crashed".into()))
        );
        assert!(matches!(
            StreamAccumulator::default().push("not json"),
            Err(WireError::Json(_))
        ));
        let mut acc = StreamAccumulator::default();
        acc.push("[DONE]").unwrap();
        assert_eq!(acc.finish(), Err(WireError::NoChoices));
    }
}
