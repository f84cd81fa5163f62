//! `llm`: everything MorphoGen needs to use a coding LLM and a critic LLM over any
//! OpenAI-compatible chat-completions server (llama.cpp, Ollama, vLLM, SGLang, LM Studio, hosted
//! APIs).
//!
//! Layers, bottom up:
//! - [`LlmConfig`] (serde-loadable config section) and [`ApiKey`] (read from the environment,
//!   never printed, logged or serialized);
//! - [`LlmClient`]: one blocking `POST {base_url}/chat/completions`, streamed (server-sent
//!   events, with an idle timeout apart from the total one) unless turned off, with a
//!   concurrency limit, exponential backoff with jitter on timeouts, connection errors,
//!   408/409/429/5xx (honouring `Retry-After`), fail-fast on other 4xx, exhausted quotas and
//!   gateway timeouts, a retry when the model stops at the token limit or answers nothing, and
//!   a stop after too many consecutive setup failures ([`LlmError::Halted`]);
//! - [`LlmClient::preflight`]: server, key, model and context checked before a run starts,
//!   each failure a [`PreflightError`] naming the cause and the fix;
//! - [`split_thinking`] and [`extract_xml`]: the answer without `<think>…</think>`-style
//!   reasoning, and the `<mujoco>…</mujoco>` document inside it;
//! - [`CallLog`]: every HTTP attempt appended to `llm_calls.jsonl` with its [`Outcome`], the
//!   individual it was for, token usage and latency, plus running [`TokenTotals`] (in all and
//!   per individual);
//! - [`PromptSet`]: the paper's Appendix C prompts as templates with named fields, built in or
//!   loaded from a directory;
//! - [`converse`]: the bounded repair conversation ("the previous answer failed: …");
//! - [`LlmOperator`]: mutation, crossover and critique in one call each — what the evolution
//!   engine's operator and critic adapters call;
//! - [`local_server`]: start a real llama.cpp server (the `xllamacpp` wheel) for tests and
//!   offline use.
//!
//! ```no_run
//! use std::sync::Arc;
//! use llm::{CallLog, CallTag, LlmClient, LlmConfig, LlmOperator, MorphologyInfo, PromptSet};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let config = LlmConfig::new("http://127.0.0.1:8080/v1", "qwen3-32b");
//! let log = Arc::new(CallLog::open("runs/demo/llm_calls.jsonl")?);
//! let client = Arc::new(LlmClient::new(config)?.with_call_log(log.clone()));
//! let op = LlmOperator::new(client, Arc::new(PromptSet::builtin()?), "hopper: hop forward");
//! let parent = MorphologyInfo { xml: "<mujoco model=\"h\">…</mujoco>".into(), fitness: Some(812.3), ..Default::default() };
//! let tag = CallTag { label: Some("generation 3 island 0".into()), individual: Some(17), seed: Some(17) };
//! match op.mutate(&parent, "none yet", &tag, |xml| if xml.contains("<actuator") { Ok(()) } else { Err("no <actuator>") }) {
//!     Ok(child) => println!("accepted after {} turn(s): {} bytes", child.turns, child.xml.len()),
//!     Err(rejected) => println!("rejected: {}", rejected.reasons.join("; ")),
//! }
//! println!("tokens so far: {:?}", log.totals());
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

mod breaker;
mod client;
mod config;
mod error;
mod extract;
mod key;
mod limiter;
pub mod local_server;
mod log;
mod operator;
mod preflight;
mod prompts;
mod repair;
mod retry;
mod sse;
mod thinking;
mod time;
mod wire;

pub use client::{CallContext, ChatReply, ChatRequest, LlmClient};
pub use config::LlmConfig;
pub use error::LlmError;
pub use extract::{ExtractError, extract_xml};
pub use key::ApiKey;
pub use log::{CallLog, CallRecord, Outcome, TokenTotals};
pub use operator::{
    Accepted, CallTag, CriticInput, HistoryEntry, LlmOperator, MorphologyInfo, format_history,
};
pub use preflight::{ModelEntry, Preflight, PreflightError};
pub use prompts::{Fields, PromptError, PromptKind, PromptSet, Template};
pub use repair::{Rejected, Repaired, converse};
pub use thinking::{SplitAnswer, split_thinking};
pub use wire::{Message, Role, Usage};

#[cfg(test)]
mod tests {
    fn assert_send_sync<T: Send + Sync>() {}

    #[test]
    fn shared_types_are_send_and_sync() {
        assert_send_sync::<crate::LlmClient>();
        assert_send_sync::<crate::CallLog>();
        assert_send_sync::<crate::LlmOperator>();
        assert_send_sync::<crate::PromptSet>();
    }
}
