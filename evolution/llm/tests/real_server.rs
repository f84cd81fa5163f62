//! The client against a real llama.cpp server (the `xllamacpp` wheel) on 127.0.0.1, serving a
//! random-weights GGUF made here and, when present, SmolLM2-135M. These assert protocol and
//! shape, never content: the random model writes bytes, SmolLM2 does not follow instructions.
//!
//! Needs `MORPHOGEN_PYTHON` (a Python with `xllamacpp==2026.10.11549` and `gguf==0.19.0`, see
//! `tests/llm/setup.sh`), found by `testkit`: under `CI` a missing interpreter or model is a
//! failure; elsewhere each test prints one SKIPPED line.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use common::{PARENT_XML, SECRET, temp_dir};
use llm::local_server::{LocalServer, LocalServerConfig, make_random_gguf};
use llm::{
    ApiKey, CallContext, CallLog, CallTag, ChatRequest, LlmClient, LlmConfig, LlmError,
    LlmOperator, Message, MorphologyInfo, Outcome, PreflightError, PromptSet, extract_xml,
};
use serde_json::json;

const GRAMMAR: &str = r#"root ::= "<mujoco model=\"" [a-z]{1,8} "\"><worldbody>" body{1,3} "</worldbody></mujoco>"
body ::= "<body name=\"" [a-z]{1,6} "\"><joint type=\"hinge\" range=\"" num " " num "\"/></body>"
num ::= "-"? [0-9]{1,3}
"#;

fn config(url: &str) -> LlmConfig {
    LlmConfig {
        max_tokens: 24,
        temperature: 1.0,
        seed: Some(1),
        timeout_s: 60.0,
        max_retries: 2,
        backoff_base_s: 0.05,
        backoff_max_s: 0.2,
        length_retries: 0,
        repair_attempts: 2,
        ..LlmConfig::new(url, "random-tiny")
    }
}

fn parent() -> MorphologyInfo {
    MorphologyInfo {
        xml: PARENT_XML.to_string(),
        fitness: Some(100.0),
        structure_tree: "torso\n  hip (hinge)".into(),
        critic_output: "Widen the hip range.".into(),
    }
}

#[test]
fn random_gguf_server_speaks_the_protocol() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let dir = temp_dir("real-random");
    let model = dir.join("random-tiny.gguf");
    make_random_gguf(&python, &model, 0).unwrap();
    let key = ApiKey::new(SECRET);
    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        alias: "random-tiny".into(),
        api_key: key.clone(),
        ctx: 8192,
        ..LocalServerConfig::default()
    })
    .unwrap();
    let url = server.base_url().to_string();
    let log = Arc::new(CallLog::open(dir.join("llm_calls.jsonl")).unwrap());

    // Without the key: a 401, not retried, with the server's message.
    let anon = LlmClient::with_key(config(&url), None).unwrap();
    let err = anon
        .chat(
            &ChatRequest::new(vec![Message::user("hi")]),
            &CallContext::new("probe"),
        )
        .unwrap_err();
    assert!(
        matches!(&err, LlmError::Rejected { status: 401, message, .. } if message.contains("Invalid API Key")),
        "{err}"
    );

    let client = Arc::new(
        LlmClient::with_key(config(&url), key)
            .unwrap()
            .with_call_log(log.clone()),
    );
    assert!(
        client
            .list_models()
            .unwrap()
            .contains(&"random-tiny".to_string())
    );

    // A normal answer: garbage bytes cut at the token limit.
    let req = ChatRequest::new(vec![
        Message::system("You rewrite MuJoCo XML."),
        Message::user("Make the hip range wider."),
    ]);
    let a = client.chat(&req, &CallContext::new("probe")).unwrap();
    assert_eq!(a.finish_reason.as_deref(), Some("length"));
    assert!(a.truncated);
    assert_eq!(a.usage.completion_tokens, Some(24));
    assert!(a.usage.prompt_tokens.is_some_and(|n| n > 5));
    assert_eq!(a.model.as_deref(), Some("random-tiny"));
    // The same seed gives the same bytes.
    let b = client.chat(&req, &CallContext::new("probe")).unwrap();
    assert_eq!(a.content, b.content);

    // Length retry against the real server: the second attempt asks for twice the tokens.
    let grow = LlmClient::with_key(
        LlmConfig {
            length_retries: 1,
            max_tokens: 8,
            ..config(&url)
        },
        ApiKey::new(SECRET),
    )
    .unwrap()
    .with_call_log(log.clone());
    let r = grow.chat(&req, &CallContext::new("length")).unwrap();
    assert_eq!((r.attempts, r.usage.completion_tokens), (2, Some(16)));

    // A GBNF grammar forces well-formed XML: the operator accepts it on the first turn.
    let op = LlmOperator::new(
        client.clone(),
        Arc::new(PromptSet::builtin().unwrap()),
        "hopper",
    );
    let forced = LlmClient::with_key(
        LlmConfig {
            max_tokens: 400,
            ..config(&url)
        },
        ApiKey::new(SECRET),
    )
    .unwrap()
    .with_call_log(log.clone());
    let mut greq = ChatRequest::new(op.mutation_messages(&parent(), "none yet").unwrap());
    greq.extra_body.insert("grammar".into(), json!(GRAMMAR));
    let g = forced.chat(&greq, &CallContext::new("grammar")).unwrap();
    assert_eq!(g.finish_reason.as_deref(), Some("stop"), "{}", g.content);
    let xml = extract_xml(&g.answer).unwrap();
    assert!(
        xml.starts_with("<mujoco model=\"") && xml.ends_with("</worldbody></mujoco>"),
        "{xml}"
    );

    // Garbage through the whole operator: rejected with a reason per turn, nothing crashes.
    let rejected = op
        .mutate(
            &parent(),
            "none yet",
            &CallTag {
                label: Some("g".into()),
                individual: Some(3),
                seed: Some(3),
            },
            |xml: &str| {
                if xml.contains("<worldbody>") {
                    Ok(())
                } else {
                    Err("no <worldbody>".to_string())
                }
            },
        )
        .unwrap_err();
    assert_eq!(rejected.turns, 2);
    assert_eq!(rejected.reasons.len(), 2, "{:?}", rejected.reasons);
    assert!(rejected.llm_error.is_none(), "{rejected}");

    // Every attempt is in the log, and the totals add up.
    let records = CallLog::read_records(log.path()).unwrap();
    let roles: Vec<&str> = records.iter().map(|r| r.role.as_str()).collect();
    assert_eq!(
        roles,
        [
            "probe", "probe", "length", "length", "grammar", "mutate", "mutate"
        ]
    );
    assert!(
        records
            .iter()
            .all(|r| r.http_status == Some(200) && r.completion_tokens.is_some())
    );
    let totals = log.totals();
    assert_eq!(totals.attempts, 7);
    assert_eq!(
        totals.completion_tokens,
        records
            .iter()
            .filter_map(|r| r.completion_tokens)
            .sum::<u64>()
    );
    let text = std::fs::read_to_string(log.path()).unwrap();
    assert!(!text.contains(SECRET));
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A server for the random model on a small context (1024 tokens).
fn small_context_server(python: PathBuf, name: &str) -> (LocalServer, PathBuf) {
    let dir = temp_dir(name);
    let model = dir.join("random-tiny.gguf");
    make_random_gguf(&python, &model, 0).unwrap();
    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        alias: "random-tiny".into(),
        api_key: ApiKey::new(SECRET),
        ctx: 1024,
        ..LocalServerConfig::default()
    })
    .unwrap();
    (server, dir)
}

#[test]
fn llama_cpp_streams_the_same_answer_it_gives_whole() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let (server, dir) = small_context_server(python, "real-stream");
    let log = Arc::new(CallLog::open(dir.join("llm_calls.jsonl")).unwrap());
    let client = |stream: bool| {
        let config = LlmConfig {
            stream,
            temperature: 0.0,
            max_tokens: 32,
            ..config(server.base_url())
        };
        LlmClient::with_key(config, ApiKey::new(SECRET))
            .unwrap()
            .with_call_log(log.clone())
    };
    let req = ChatRequest::new(vec![
        Message::system("You rewrite MuJoCo XML."),
        Message::user("Make the hip range wider."),
    ]);
    let ctx = CallContext::new("stream").with_individual(5);
    let streamed = client(true).chat(&req, &ctx).unwrap();
    let whole = client(false).chat(&req, &ctx).unwrap();
    assert_eq!(streamed.content, whole.content, "same seed, same bytes");
    assert_eq!(streamed.finish_reason, whole.finish_reason);
    assert_eq!(streamed.usage.completion_tokens, Some(32));
    assert_eq!(streamed.usage.prompt_tokens, whole.usage.prompt_tokens);
    assert_eq!(streamed.model.as_deref(), Some("random-tiny"));
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(
        records
            .iter()
            .map(|r| (r.stream, r.outcome, r.individual))
            .collect::<Vec<_>>(),
        [
            (true, Outcome::Truncated, Some(5)),
            (false, Outcome::Truncated, Some(5))
        ]
    );
    let first = records[0].first_event_s.unwrap();
    assert!(first > 0.0 && first <= records[0].latency_s, "{records:?}");
    assert_eq!(records[1].first_event_s, None);
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn llama_cpp_preflight_reads_the_context_and_refuses_what_does_not_fit() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let (server, dir) = small_context_server(python, "real-preflight");
    let url = server.base_url().to_string();
    let prompt = [
        Message::system("s"),
        Message::user("Make the hip range wider."),
    ];
    let keyed = |max_tokens: u32| {
        let config = LlmConfig {
            max_tokens,
            ..config(&url)
        };
        LlmClient::with_key(config, ApiKey::new(SECRET)).unwrap()
    };
    // Fits: the listing's meta.n_ctx and the server's own count of the prompt.
    let p = keyed(64).preflight(&prompt).unwrap();
    assert_eq!(p.context, Some(1024));
    assert!(p.prompt_tokens.is_some_and(|n| n > 5 && n < 200), "{p:?}");
    assert!(p.models.iter().any(|m| m.id == "random-tiny"));
    // The answer's room does not fit beside the prompt.
    let err = keyed(1020).preflight(&prompt).unwrap_err();
    assert!(
        matches!(
            err,
            PreflightError::ContextTooSmall {
                context: 1024,
                max_tokens: 1020,
                ..
            }
        ),
        "{err}"
    );
    // The prompt alone is too long: llama.cpp's own 400 says so.
    let huge = [Message::user("hip knee ankle ".repeat(2000))];
    let err = keyed(16).preflight(&huge).unwrap_err();
    assert!(
        matches!(err, PreflightError::ContextTooSmall { prompt_tokens, .. } if prompt_tokens > 1024),
        "{err}"
    );
    // No key: refused at the listing.
    let anon = LlmClient::with_key(config(&url), None).unwrap();
    let err = anon.preflight(&prompt).unwrap_err();
    assert!(
        matches!(err, PreflightError::Unauthorized { status: 401, .. }),
        "{err}"
    );
    drop(server);
    // The server is gone: unreachable.
    let err = keyed(16).preflight(&prompt).unwrap_err();
    assert!(matches!(err, PreflightError::Unreachable { .. }), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn smollm2_answers_a_mutation_prompt() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let Some(model) = testkit::smollm2_gguf(&python) else {
        return;
    };
    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        alias: "smollm2".into(),
        ..LocalServerConfig::default()
    })
    .unwrap();
    let dir = temp_dir("real-smollm2");
    let log = Arc::new(CallLog::open(dir.join("llm_calls.jsonl")).unwrap());
    let config = LlmConfig {
        max_tokens: 48,
        temperature: 0.0,
        timeout_s: 180.0,
        ..config(server.base_url())
    };
    let client = Arc::new(
        LlmClient::with_key(config, None)
            .unwrap()
            .with_call_log(log.clone()),
    );
    let op = LlmOperator::new(
        client.clone(),
        Arc::new(PromptSet::builtin().unwrap()),
        "hopper",
    );
    let req = ChatRequest::new(op.mutation_messages(&parent(), "none yet").unwrap());
    let reply = client.chat(&req, &CallContext::new("smollm2")).unwrap();
    assert!(!reply.answer.is_empty());
    assert!(
        matches!(reply.finish_reason.as_deref(), Some("stop" | "length")),
        "{:?}",
        reply.finish_reason
    );
    assert!(
        reply.usage.prompt_tokens.is_some_and(|n| n > 200),
        "{:?}",
        reply.usage
    );
    assert!(
        reply
            .usage
            .completion_tokens
            .is_some_and(|n| (1..=48).contains(&n))
    );
    assert_eq!(reply.model.as_deref(), Some("smollm2"));
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records.len(), 1);
    assert_eq!(records[0].response.as_deref(), Some(reply.content.as_str()));
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn server_start_failures_are_reported_with_the_cause() {
    let err = LocalServer::start(&LocalServerConfig {
        python: PathBuf::from("/nonexistent/morphogen/python"),
        model: PathBuf::from("m.gguf"),
        ..LocalServerConfig::default()
    })
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("cannot run /nonexistent/morphogen/python"),
        "{err}"
    );

    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let err = LocalServer::start(&LocalServerConfig {
        python,
        model: PathBuf::from("/nonexistent/model.gguf"),
        startup_timeout_s: 60.0,
        ..LocalServerConfig::default()
    })
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("exited before it was ready") && text.contains("model file not found"),
        "{text}"
    );
}
