//! The call log: one JSON object per HTTP attempt appended to `llm_calls.jsonl` (the path is the
//! caller's, normally the run directory), running [`TokenTotals`] for the run summary, and
//! totals per individual (the candidate a call was made for) for `individuals.jsonl`.
//! Reopening an existing log (a resumed run) restores the totals and the call counter;
//! [`CallLog::open_truncated`] first cuts the file back to a checkpointed length.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use serde::{Deserialize, Serialize};

use crate::error::LlmError;
use crate::wire::Message;

/// How one HTTP attempt ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A completion with an answer.
    Ok,
    /// A completion cut off at the token limit (`finish_reason: "length"`).
    Truncated,
    /// A completion whose answer (reasoning removed) is empty.
    Empty,
    /// No response within the total timeout (non-streaming: the whole answer).
    Timeout,
    /// A streamed answer went silent for longer than the idle timeout.
    IdleTimeout,
    /// The connection could not be made.
    ConnectError,
    /// The connection broke (reset, closed mid-answer).
    TransportError,
    /// A non-2xx status.
    HttpError,
    /// A 2xx answer that is not a chat completion.
    Malformed,
}

impl Outcome {
    /// Whether the attempt got a completion (`ok`, `truncated` or `empty`).
    pub fn is_completion(self) -> bool {
        matches!(self, Outcome::Ok | Outcome::Truncated | Outcome::Empty)
    }
}

/// One HTTP attempt, as written to the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CallRecord {
    /// Id shared by all attempts of one chat call (increasing within a log).
    pub call_id: u64,
    /// RFC 3339 UTC time the attempt started.
    pub time: String,
    /// The same time as Unix seconds.
    pub time_unix_s: f64,
    /// Who asked: `mutate`, `crossover`, `critic`, `preflight`, or the caller's own role name.
    pub role: String,
    /// The caller's label, e.g. `generation 3 island 1`.
    pub label: Option<String>,
    /// Id of the individual the call produced, was refused for, or critiques.
    #[serde(default)]
    pub individual: Option<u64>,
    /// Repair-conversation turn (1 = first answer).
    pub turn: u32,
    /// HTTP attempt within this call (1-based; retries and length retries count up).
    pub attempt: u32,
    /// Model requested.
    pub model: String,
    /// Model the server says answered.
    pub server_model: Option<String>,
    /// Whether the answer was requested as a stream (server-sent events).
    #[serde(default)]
    pub stream: bool,
    /// How the attempt ended.
    pub outcome: Outcome,
    /// Why the client retries after this attempt, if it does.
    pub retry: Option<String>,
    /// HTTP status, when a response arrived.
    pub http_status: Option<u16>,
    /// `finish_reason` of the completion.
    pub finish_reason: Option<String>,
    /// Token limit sent.
    pub max_tokens: u32,
    /// `usage.prompt_tokens`.
    pub prompt_tokens: Option<u64>,
    /// `usage.completion_tokens`.
    pub completion_tokens: Option<u64>,
    /// `usage.completion_tokens_details.reasoning_tokens`.
    pub reasoning_tokens: Option<u64>,
    /// Seconds from sending the request to having the whole body (or the failure).
    pub latency_s: f64,
    /// Seconds from sending the request to the first event of a streamed answer.
    #[serde(default)]
    pub first_event_s: Option<f64>,
    /// The failure, when the attempt failed (redacted).
    pub error: Option<String>,
    /// The raw response text: `message.content` on success, the body otherwise (redacted).
    pub response: Option<String>,
    /// The separate `reasoning` / `reasoning_content` field (or its streamed deltas), when
    /// present.
    pub reasoning: Option<String>,
    /// The request messages (first attempt of a call, when prompt logging is on).
    pub messages: Option<Vec<Message>>,
}

/// Token and request counts summed over a log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TokenTotals {
    /// Chat calls (records with `attempt == 1`).
    pub calls: u64,
    /// HTTP attempts.
    pub attempts: u64,
    /// Attempts that got a completion (`ok`, `truncated` or `empty`).
    pub completions: u64,
    /// Attempts that failed (timeouts, connection errors, HTTP errors, malformed bodies).
    pub failed_attempts: u64,
    /// Sum of `prompt_tokens`.
    pub prompt_tokens: u64,
    /// Sum of `completion_tokens`.
    pub completion_tokens: u64,
    /// Sum of `reasoning_tokens`.
    pub reasoning_tokens: u64,
}

impl TokenTotals {
    /// Count one attempt.
    pub fn add(&mut self, rec: &CallRecord) {
        self.calls += u64::from(rec.attempt == 1);
        self.attempts += 1;
        if rec.outcome.is_completion() {
            self.completions += 1;
        } else {
            self.failed_attempts += 1;
        }
        self.prompt_tokens += rec.prompt_tokens.unwrap_or(0);
        self.completion_tokens += rec.completion_tokens.unwrap_or(0);
        self.reasoning_tokens += rec.reasoning_tokens.unwrap_or(0);
    }

    /// Prompt plus completion tokens.
    pub fn tokens(&self) -> u64 {
        self.prompt_tokens + self.completion_tokens
    }
}

struct Inner {
    file: File,
    totals: TokenTotals,
    /// Totals of this session's records, by individual (taken out as individuals are written).
    by_individual: HashMap<u64, TokenTotals>,
    next_call_id: u64,
    /// Length of the file in bytes (every record ends in a newline).
    bytes: u64,
}

/// An append-only JSONL log of LLM calls, shareable between threads.
pub struct CallLog {
    path: PathBuf,
    inner: Mutex<Inner>,
}

impl std::fmt::Debug for CallLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CallLog")
            .field("path", &self.path)
            .field("totals", &self.totals())
            .finish()
    }
}

fn log_err(path: &Path, e: impl std::fmt::Display) -> LlmError {
    LlmError::Log {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl CallLog {
    /// Open (creating if needed) the log at `path` for appending. Records already in it count
    /// towards [`CallLog::totals`]; lines that do not parse (a write cut off by a kill) are
    /// skipped.
    pub fn open(path: impl Into<PathBuf>) -> Result<Self, LlmError> {
        Self::open_at(path.into(), None)
    }

    /// Like [`CallLog::open`], after cutting the file to its first `bytes` bytes (a resumed run
    /// drops the calls made after its last checkpoint, as it does with its other logs). A file
    /// shorter than `bytes` is kept whole.
    pub fn open_truncated(path: impl Into<PathBuf>, bytes: u64) -> Result<Self, LlmError> {
        Self::open_at(path.into(), Some(bytes))
    }

    fn open_at(path: PathBuf, cut: Option<u64>) -> Result<Self, LlmError> {
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(&path)
            .map_err(|e| log_err(&path, e))?;
        if let Some(bytes) = cut {
            let len = file.metadata().map_err(|e| log_err(&path, e))?.len();
            if bytes < len {
                file.set_len(bytes).map_err(|e| log_err(&path, e))?;
            }
        }
        let mut text = String::new();
        file.read_to_string(&mut text)
            .map_err(|e| log_err(&path, e))?;
        let mut totals = TokenTotals::default();
        let mut max_id: Option<u64> = None;
        for rec in text
            .lines()
            .filter_map(|l| serde_json::from_str::<CallRecord>(l).ok())
        {
            totals.add(&rec);
            max_id = max_id.max(Some(rec.call_id));
        }
        let mut bytes = text.len() as u64;
        if !text.is_empty() && !text.ends_with('\n') {
            file.seek(SeekFrom::End(0)).map_err(|e| log_err(&path, e))?;
            file.write_all(b"\n").map_err(|e| log_err(&path, e))?;
            bytes += 1;
        }
        let next_call_id = max_id.map_or(0, |m| m + 1);
        Ok(Self {
            path,
            inner: Mutex::new(Inner {
                file,
                totals,
                by_individual: HashMap::new(),
                next_call_id,
                bytes,
            }),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Where the log is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A fresh call id.
    pub(crate) fn next_call_id(&self) -> u64 {
        let mut inner = self.lock();
        let id = inner.next_call_id;
        inner.next_call_id += 1;
        id
    }

    /// Append one record (one `write` of one line) and update the totals.
    pub fn append(&self, rec: &CallRecord) -> Result<(), LlmError> {
        let mut line = serde_json::to_string(rec).map_err(|e| log_err(&self.path, e))?;
        line.push('\n');
        let mut inner = self.lock();
        inner
            .file
            .write_all(line.as_bytes())
            .map_err(|e| log_err(&self.path, e))?;
        inner.file.flush().map_err(|e| log_err(&self.path, e))?;
        inner.bytes += line.len() as u64;
        inner.totals.add(rec);
        if let Some(id) = rec.individual {
            inner.by_individual.entry(id).or_default().add(rec);
        }
        Ok(())
    }

    /// Totals over every record in the file (including those from before it was reopened).
    pub fn totals(&self) -> TokenTotals {
        self.lock().totals
    }

    /// The file's length in bytes: what a checkpoint records, to cut the log back to on resume.
    pub fn byte_len(&self) -> u64 {
        self.lock().bytes
    }

    /// Totals of the records appended since opening for individual `id`, removed from the
    /// log's memory (call it once, when the individual is written).
    pub fn take_totals_for(&self, id: u64) -> Option<TokenTotals> {
        self.lock().by_individual.remove(&id)
    }

    /// Read every parsable record of the log at `path`.
    pub fn read_records(path: &Path) -> Result<Vec<CallRecord>, LlmError> {
        let text = std::fs::read_to_string(path).map_err(|e| log_err(path, e))?;
        Ok(text
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect())
    }
}
