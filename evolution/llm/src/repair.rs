//! The bounded repair conversation: ask, validate the answer with the caller's closure, and on
//! failure send the validator's message back as a new user turn ("The previous answer failed:
//! …", the `repair_user.txt` template) — up to `repair_attempts` answers. A final rejection
//! carries every reason, so the candidate can be recorded as rejected with all of them.
//! An empty answer (after the client's own length retries) also costs a turn and is asked
//! again; any other call failure (connection, timeout, 4xx, retries exhausted) ends the
//! conversation at once.

use thiserror::Error;

use crate::client::{CallContext, ChatReply, ChatRequest, LlmClient};
use crate::error::LlmError;
use crate::prompts::{Fields, PromptKind, PromptSet};
use crate::wire::Message;

/// An answer that passed validation.
#[derive(Clone, Debug, PartialEq)]
pub struct Repaired<T> {
    /// What the validator made of the answer.
    pub value: T,
    /// The accepted reply.
    pub reply: ChatReply,
    /// Answers it took (1 = accepted at once).
    pub turns: u32,
    /// Why the earlier answers failed, one line each.
    pub failures: Vec<String>,
}

/// No acceptable answer within the allowed turns, or a call failed.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("rejected after {turns} answer(s): {}", reasons.join("; "))]
pub struct Rejected {
    /// Every reason, in order (`turn N: …`).
    pub reasons: Vec<String>,
    /// Turns used.
    pub turns: u32,
    /// The transport/API error that ended the conversation, if that is what ended it.
    pub llm_error: Option<LlmError>,
}

/// Run `request` through `client`, validating each reply with `validate` (whose error, shown
/// with `Display`, is the reason sent back) and repairing up to `client.config().repair_attempts` answers in all.
///
/// `expected_output` ends each repair turn (e.g. "Return only the complete, valid MuJoCo XML.").
/// Each turn is logged with its turn number in `ctx.turn`.
pub fn converse<T, E: std::fmt::Display>(
    client: &LlmClient,
    prompts: &PromptSet,
    mut request: ChatRequest,
    ctx: &CallContext,
    expected_output: &str,
    mut validate: impl FnMut(&ChatReply) -> Result<T, E>,
) -> Result<Repaired<T>, Rejected> {
    let max = client.config().repair_attempts.max(1);
    let mut reasons = Vec::new();
    let mut ctx = ctx.clone();
    for turn in 1..=max {
        ctx.turn = turn;
        let reply = match client.chat(&request, &ctx) {
            Ok(r) => r,
            // Nothing to repair: count the turn and ask again with the same conversation.
            Err(e @ LlmError::EmptyContent { .. }) => {
                reasons.push(format!("turn {turn}: {e}"));
                if turn == max {
                    return Err(Rejected {
                        reasons,
                        turns: turn,
                        llm_error: Some(e),
                    });
                }
                continue;
            }
            Err(e) => {
                reasons.push(format!("turn {turn}: LLM call failed: {e}"));
                return Err(Rejected {
                    reasons,
                    turns: turn,
                    llm_error: Some(e),
                });
            }
        };
        match validate(&reply) {
            Ok(value) => {
                return Ok(Repaired {
                    value,
                    reply,
                    turns: turn,
                    failures: reasons,
                });
            }
            Err(reason) => {
                let reason = reason.to_string();
                let reason = if reply.truncated {
                    format!("{reason} (the answer was cut off at the token limit)")
                } else {
                    reason
                };
                reasons.push(format!("turn {turn}: {reason}"));
                if turn == max {
                    break;
                }
                let fields = Fields::new()
                    .with("failure_reason", reason)
                    .with("attempt", (turn + 1).to_string())
                    .with("max_attempts", max.to_string())
                    .with("expected_output", expected_output);
                let repair = match prompts.render(PromptKind::RepairUser, &fields) {
                    Ok(text) => text,
                    Err(e) => {
                        reasons.push(format!("repair prompt: {e}"));
                        return Err(Rejected {
                            reasons,
                            turns: turn,
                            llm_error: None,
                        });
                    }
                };
                let said = if reply.answer.is_empty() {
                    reply.content
                } else {
                    reply.answer
                };
                request.messages.push(Message::assistant(said));
                request.messages.push(Message::user(repair));
            }
        }
    }
    Err(Rejected {
        reasons,
        turns: max,
        llm_error: None,
    })
}
