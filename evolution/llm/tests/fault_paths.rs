//! Every path through the client, the repair conversation and the operator facade, against a
//! real HTTP server on 127.0.0.1 that answers from a script. Each test checks what was sent
//! (model, headers, prompt fields, repair turns) and what came out (value, error, log).

mod common;

use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use llm::{
    ApiKey, CallContext, CallLog, CallTag, ChatRequest, CriticInput, LlmClient, LlmConfig,
    LlmError, LlmOperator, Message, MorphologyInfo, Outcome, PromptSet,
};
use serde_json::json;

fn parent() -> MorphologyInfo {
    MorphologyInfo {
        xml: PARENT_XML.to_string(),
        fitness: Some(812.345),
        structure_tree: "torso\n  hip (hinge)".to_string(),
        critic_output: "Lengthen the thigh to raise the hop height.".to_string(),
    }
}

fn operator(client: LlmClient) -> LlmOperator {
    LlmOperator::new(
        Arc::new(client),
        Arc::new(PromptSet::builtin().unwrap()),
        "hopper: hop forward",
    )
}

/// A validator standing in for the engine's (parse + tree checks): every hinge needs a motor.
fn needs_motor(xml: &str) -> Result<usize, String> {
    if xml.contains("<motor") {
        Ok(xml.len())
    } else {
        Err("hinge joint \"hip\" has no <motor> actuator".into())
    }
}

fn tag(label: &str) -> CallTag {
    CallTag {
        label: Some(label.to_string()),
        individual: None,
        seed: Some(42),
    }
}

/// A client for `server` (fast settings, the test key) logging to a fresh `llm_calls.jsonl`.
fn logged_client(server: &ScriptedServer, name: &str) -> (LlmClient, Arc<CallLog>) {
    logged_client_with(fast_config(&server.base_url), name)
}

fn logged_client_with(config: LlmConfig, name: &str) -> (LlmClient, Arc<CallLog>) {
    let log = Arc::new(CallLog::open(temp_dir(name).join("llm_calls.jsonl")).unwrap());
    (client_with_key(config).with_call_log(log.clone()), log)
}

/// One bare chat call.
fn probe(client: &LlmClient) -> Result<llm::ChatReply, LlmError> {
    client.chat(
        &ChatRequest::new(vec![Message::user("x")]),
        &CallContext::new("probe"),
    )
}

fn mutate_parent(op: &LlmOperator, label: &str) -> Result<llm::Accepted<usize>, llm::Rejected> {
    op.mutate(&parent(), "none yet", &tag(label), needs_motor)
}

fn assert_mutation_prompt(req: &Recorded) {
    assert_eq!(req.method, "POST");
    assert_eq!(req.path, "/v1/chat/completions");
    assert_eq!(req.body["model"], "test-model");
    assert_eq!(req.body["stream"], true);
    assert_eq!(req.body["stream_options"]["include_usage"], true);
    assert_eq!(req.body["seed"], 42);
    assert_eq!(req.role(0), "system");
    assert!(
        req.message(0)
            .starts_with("You are an expert in robotics, MuJoCo simulation")
    );
    let user = req.message(1);
    for needle in [
        PARENT_XML,
        "Locomotion Score: 812.35",
        "torso\n  hip (hinge)",
        "Focus areas: Lengthen the thigh",
        "Program Evolution History: none yet",
        "Task: Rewrite the program to improve its Locomotion Score.",
    ] {
        assert!(
            user.contains(needle),
            "user message lacks {needle:?}:\n{user}"
        );
    }
}

#[test]
fn valid_xml_is_accepted_with_key_header_and_no_key_leak() {
    let server = ScriptedServer::start(vec![Step::completion(CHILD_XML, "stop")]);
    let (client, log) = logged_client(&server, "valid");
    let debug = format!("{client:?}");
    let op = operator(client);
    let child = mutate_parent(&op, "c1").unwrap();
    assert_eq!(child.xml, CHILD_XML);
    assert_eq!(child.value, CHILD_XML.len());
    assert_eq!((child.turns, child.failures.len()), (1, 0));

    let reqs = server.requests();
    assert_eq!(reqs.len(), 1);
    assert_mutation_prompt(&reqs[0]);
    assert_eq!(
        reqs[0].header("Authorization"),
        Some(format!("Bearer {SECRET}").as_str())
    );
    assert!(
        reqs[0]
            .header("Content-Type")
            .unwrap_or("")
            .starts_with("application/json")
    );
    assert_eq!(reqs[0].body["max_tokens"], 256);

    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records.len(), 1);
    let r = &records[0];
    assert_eq!(
        (r.role.as_str(), r.label.as_deref(), r.outcome),
        ("mutate", Some("c1"), Outcome::Ok)
    );
    assert_eq!((r.prompt_tokens, r.completion_tokens), (Some(11), Some(22)));
    assert_eq!(r.response.as_deref(), Some(CHILD_XML));
    assert_eq!(r.server_model.as_deref(), Some("scripted-model"));
    assert!(r.messages.as_ref().is_some_and(|m| m.len() == 2));
    assert_eq!(log.totals().prompt_tokens, 11);

    let text = std::fs::read_to_string(log.path()).unwrap();
    assert!(
        !text.contains(SECRET) && !debug.contains(SECRET),
        "key leaked"
    );
    assert!(debug.contains("REDACTED"), "{debug}");
}

#[test]
fn fenced_xml_is_extracted_from_prose() {
    let answer = format!(
        "Here is the improved robot:\n\n```xml\n{CHILD_XML}\n```\n\nThe thigh is longer now."
    );
    let server = ScriptedServer::start(vec![Step::completion(&answer, "stop")]);
    let child = operator(client_with_key(fast_config(&server.base_url)))
        .mutate(&parent(), "none yet", &tag("c"), needs_motor)
        .unwrap();
    assert_eq!(child.xml, CHILD_XML);
    assert_mutation_prompt(&server.requests()[0]);
}

#[test]
fn think_tags_are_stripped_before_extraction() {
    // The reasoning mentions a wrong <mujoco> document that must not be picked.
    let answer =
        format!("<think>Maybe <mujoco model=\"wrong\"></mujoco>? No.</think>\n{CHILD_XML}");
    let lone_close = format!("planning the change...\n</think>\n\n{CHILD_XML}");
    let server = ScriptedServer::start(vec![
        Step::completion(&answer, "stop"),
        Step::completion(&lone_close, "stop"),
    ]);
    let op = operator(client_with_key(fast_config(&server.base_url)));
    let child = mutate_parent(&op, "c").unwrap();
    assert_eq!(child.xml, CHILD_XML);
    assert!(
        child.reply.thought.contains("model=\"wrong\""),
        "{:?}",
        child.reply.thought
    );
    assert_eq!(child.reply.content, answer, "raw content is kept");
    let child = mutate_parent(&op, "c").unwrap();
    assert_eq!(child.xml, CHILD_XML);
    assert_eq!(child.reply.thought, "planning the change...");
    assert_eq!(server.requests().len(), 2);
}

#[test]
fn reasoning_field_is_read_separately() {
    let server = ScriptedServer::start(vec![
        Step::message(
            json!({"role": "assistant", "content": CHILD_XML, "reasoning_content": "old-style thoughts"}),
            "stop",
        ),
        Step::message(
            json!({"role": "assistant", "content": CHILD_XML, "reasoning": "vllm-style thoughts"}),
            "stop",
        ),
    ]);
    let (client, log) = logged_client(&server, "reasoning");
    let ctx = CallContext::new("probe");
    let req = ChatRequest::new(vec![Message::user("hi")]);
    let a = client.chat(&req, &ctx).unwrap();
    let b = client.chat(&req, &ctx).unwrap();
    assert_eq!(
        (a.answer.as_str(), a.thought.as_str()),
        (CHILD_XML, "old-style thoughts")
    );
    assert_eq!(
        (b.answer.as_str(), b.thought.as_str()),
        (CHILD_XML, "vllm-style thoughts")
    );
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records[1].reasoning.as_deref(), Some("vllm-style thoughts"));
    assert_eq!(records[0].call_id + 1, records[1].call_id);
}

#[test]
fn garbage_is_rejected_with_every_reason_after_the_allowed_turns() {
    let garbage = "\u{1a}nZ,t\u{10}\u{1a}\u{fffd}X)\u{fffd}'mR <joint ?";
    let server = ScriptedServer::start(vec![
        Step::completion(garbage, "stop"),
        Step::completion("def hop():\n    return 1", "stop"),
        Step::completion(garbage, "stop"),
    ]);
    let op = operator(client_with_key(fast_config(&server.base_url)));
    let rejected = mutate_parent(&op, "g").unwrap_err();
    assert_eq!(rejected.turns, 3);
    assert_eq!(rejected.reasons.len(), 3, "{:?}", rejected.reasons);
    assert!(
        rejected.reasons.iter().all(|r| r.contains("no <mujoco>")),
        "{:?}",
        rejected.reasons
    );
    assert!(
        rejected.reasons[1].contains("def hop()"),
        "{:?}",
        rejected.reasons
    );
    assert!(rejected.llm_error.is_none());
    let reqs = server.requests();
    assert_eq!(reqs.len(), 3);
    // Turn 3 carries the whole conversation: system, user, (assistant, repair) × 2.
    assert_eq!(reqs[2].message_count(), 6);
    assert_eq!(reqs[2].role(2), "assistant");
    assert_eq!(reqs[2].message(4), "def hop():\n    return 1");
    assert!(
        reqs[2]
            .message(5)
            .starts_with("The previous answer failed: no <mujoco>"),
        "{}",
        reqs[2].message(5)
    );
    assert!(reqs[2].message(5).contains("attempt 3 of 3"));
}

#[test]
fn invalid_xml_is_fixed_after_a_repair_turn() {
    let no_motor = r#"<mujoco model="bad"><worldbody><body name="torso"><joint name="hip" type="hinge"/></body></worldbody></mujoco>"#;
    let server = ScriptedServer::start(vec![
        Step::completion(no_motor, "stop"),
        Step::completion(CHILD_XML, "stop"),
    ]);
    let (client, log) = logged_client(&server, "repair");
    let op = operator(client);
    let child = mutate_parent(&op, "r").unwrap();
    assert_eq!(child.xml, CHILD_XML);
    assert_eq!(child.turns, 2);
    assert_eq!(
        child.failures,
        vec!["turn 1: hinge joint \"hip\" has no <motor> actuator".to_string()]
    );
    let reqs = server.requests();
    assert_eq!(reqs.len(), 2);
    assert_mutation_prompt(&reqs[1]);
    assert_eq!(
        (reqs[1].role(2), reqs[1].message(2)),
        ("assistant", no_motor)
    );
    let repair = reqs[1].message(3);
    assert!(
        repair
            .starts_with("The previous answer failed: hinge joint \"hip\" has no <motor> actuator"),
        "{repair}"
    );
    assert!(repair.contains("Return only the complete, valid MuJoCo XML."));
    let turns: Vec<u32> = CallLog::read_records(log.path())
        .unwrap()
        .iter()
        .map(|r| r.turn)
        .collect();
    assert_eq!(turns, vec![1, 2]);
}

#[test]
fn rate_limit_429_honours_retry_after() {
    let server = ScriptedServer::start(vec![
        Step::error(429, "rate limited, slow down").header("Retry-After", "1"),
        Step::completion(CHILD_XML, "stop"),
    ]);
    let (client, log) = logged_client(&server, "429");
    let start = Instant::now();
    let reply = probe(&client).unwrap();
    // The backoff alone would wait at most 0.05 s; only Retry-After explains a 1 s wait.
    assert!(
        start.elapsed() >= Duration::from_millis(950),
        "waited {:?}",
        start.elapsed()
    );
    assert_eq!((reply.answer.as_str(), reply.attempts), (CHILD_XML, 2));
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(
        (records[0].outcome, records[0].http_status),
        (Outcome::HttpError, Some(429))
    );
    let retry = records[0].retry.as_deref().unwrap_or("");
    assert!(
        retry.contains("Retry-After") && retry.contains("rate limited"),
        "{retry}"
    );
    assert_eq!(server.requests().len(), 2);
}

#[test]
fn server_error_500_then_success() {
    let server = ScriptedServer::start(vec![
        Step::error(500, "internal oops"),
        Step::completion(CHILD_XML, "stop"),
    ]);
    let client = client_with_key(fast_config(&server.base_url));
    let reply = probe(&client).unwrap();
    assert_eq!((reply.answer.as_str(), reply.attempts), (CHILD_XML, 2));
    let reqs = server.requests();
    assert_eq!(reqs.len(), 2);
    assert_eq!(
        reqs[0].body, reqs[1].body,
        "a retry resends the same request"
    );

    // Persistent 5xx: the error names the attempts and the server's last message.
    let server = ScriptedServer::start(vec![Step::error(503, "loading model"); 3]);
    let err = probe(&client_with_key(fast_config(&server.base_url))).unwrap_err();
    assert!(
        matches!(&err, LlmError::RetriesExhausted { attempts: 3, last, .. } if last.contains("HTTP 503: loading model")),
        "{err}"
    );
}

#[test]
fn client_error_400_fails_fast_with_the_server_message() {
    let server = ScriptedServer::start(vec![Step::error(
        400,
        "request (11435 tokens) exceeds the available context size (4096 tokens)",
    )]);
    let err = probe(&client_with_key(fast_config(&server.base_url))).unwrap_err();
    assert!(
        matches!(&err, LlmError::Rejected { status: 400, message, .. } if message.contains("exceeds the available context")),
        "{err}"
    );
    assert_eq!(server.requests().len(), 1, "4xx is not retried");
}

#[test]
fn slow_response_times_out_and_is_retried() {
    let server = ScriptedServer::start(vec![
        Step::completion(CHILD_XML, "stop").delayed(Duration::from_millis(3000)),
        Step::completion(CHILD_XML, "stop"),
    ]);
    // Not streamed: the total timeout bounds the wait for the whole answer.
    let config = LlmConfig {
        stream: false,
        timeout_s: 0.6,
        ..fast_config(&server.base_url)
    };
    let (client, log) = logged_client_with(config, "timeout");
    let reply = probe(&client).unwrap();
    assert_eq!((reply.answer.as_str(), reply.attempts), (CHILD_XML, 2));
    let outcomes: Vec<Outcome> = CallLog::read_records(log.path())
        .unwrap()
        .into_iter()
        .map(|r| r.outcome)
        .collect();
    assert_eq!(outcomes, [Outcome::Timeout, Outcome::Ok]);

    let slow = Step::completion(CHILD_XML, "stop").delayed(Duration::from_millis(3000));
    let server = ScriptedServer::start(vec![slow; 2]);
    let config = LlmConfig {
        stream: false,
        timeout_s: 0.6,
        max_retries: 1,
        ..fast_config(&server.base_url)
    };
    let err = probe(&client_with_key(config)).unwrap_err();
    assert!(
        matches!(err, LlmError::Timeout { attempts: 2, .. }),
        "{err}"
    );
}

#[test]
fn truncated_output_is_retried_with_a_larger_token_limit() {
    let partial = &CHILD_XML[..CHILD_XML.len() / 2];
    let server = ScriptedServer::start(vec![
        Step::completion(partial, "length"),
        Step::completion(CHILD_XML, "stop"),
    ]);
    let (client, log) = logged_client(&server, "length");
    let op = operator(client);
    let child = mutate_parent(&op, "t").unwrap();
    assert_eq!((child.xml.as_str(), child.turns), (CHILD_XML, 1));
    let reqs = server.requests();
    assert_eq!(
        (
            reqs[0].body["max_tokens"].as_u64(),
            reqs[1].body["max_tokens"].as_u64()
        ),
        (Some(256), Some(512))
    );
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records[0].outcome, Outcome::Truncated);
    assert!(
        records[0]
            .retry
            .as_deref()
            .unwrap_or("")
            .contains("finish_reason \"length\""),
        "{:?}",
        records[0].retry
    );

    // Still cut off after the length retry: the repair turn says so.
    let server = ScriptedServer::start(vec![
        Step::completion(partial, "length"),
        Step::completion(partial, "length"),
        Step::completion(CHILD_XML, "stop"),
    ]);
    let op = operator(client_with_key(LlmConfig {
        repair_attempts: 2,
        ..fast_config(&server.base_url)
    }));
    let child = mutate_parent(&op, "t").unwrap();
    assert_eq!(child.turns, 2);
    assert!(
        child.failures[0].contains("never closed")
            && child.failures[0].contains("cut off at the token limit"),
        "{:?}",
        child.failures
    );
}

#[test]
fn empty_content_is_retried_then_reported() {
    let server = ScriptedServer::start(vec![
        Step::message(
            json!({"role": "assistant", "content": null, "reasoning_content": "thinking..."}),
            "length",
        ),
        Step::completion("<think>still thinking", "length"),
    ]);
    let err = probe(&client_with_key(fast_config(&server.base_url))).unwrap_err();
    assert!(
        matches!(&err, LlmError::EmptyContent { attempts: 2, finish_reason } if finish_reason == "length"),
        "{err}"
    );
    assert!(err.to_string().contains("raise max_tokens"), "{err}");
}

#[test]
fn connection_refused_fails_with_a_clear_error_after_retries() {
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let url = format!("http://127.0.0.1:{port}/v1");
    let (client, log) = logged_client_with(fast_config(&url), "refused");
    let err = probe(&client).unwrap_err();
    assert!(
        matches!(err, LlmError::Connect { attempts: 3, .. }),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains(&url) && text.contains("is the server running"),
        "{text}"
    );
    assert!(!text.contains(SECRET));
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(
        records.iter().map(|r| r.outcome).collect::<Vec<_>>(),
        [Outcome::ConnectError; 3]
    );
    assert_eq!(log.totals().failed_attempts, 3);
    // The operator turns it into a rejection carrying the LLM error.
    let rejected = operator(client)
        .mutate(&parent(), "", &tag("x"), needs_motor)
        .unwrap_err();
    assert!(matches!(rejected.llm_error, Some(LlmError::Connect { .. })));
    assert!(
        rejected.reasons[0].contains("LLM call failed"),
        "{:?}",
        rejected.reasons
    );
}

#[test]
fn key_echoed_by_the_server_is_redacted_everywhere() {
    let echo = format!("Invalid API Key {SECRET}");
    let server = ScriptedServer::start(vec![Step::error(401, &echo)]);
    let (client, log) = logged_client(&server, "leak");
    let err = probe(&client).unwrap_err();
    let shown = format!("{err} {err:?}");
    assert!(
        shown.contains("Invalid API Key [REDACTED]") && !shown.contains(SECRET),
        "{shown}"
    );
    let text = std::fs::read_to_string(log.path()).unwrap();
    assert!(
        text.contains("[REDACTED]") && !text.contains(SECRET),
        "{text}"
    );
}

#[test]
fn no_key_means_no_authorization_header_and_extra_body_is_merged() {
    let server = ScriptedServer::start(vec![Step::completion("ok", "stop")]);
    let mut config = fast_config(&server.base_url);
    config.extra_body.insert(
        "chat_template_kwargs".into(),
        json!({"enable_thinking": false}),
    );
    config.extra_body.insert("top_k".into(), json!(20));
    let client = LlmClient::with_key(config, None).unwrap();
    assert!(!client.has_api_key());
    let mut req = ChatRequest::new(vec![Message::user("x")]);
    req.extra_body.insert("top_k".into(), json!(5));
    client.chat(&req, &CallContext::new("probe")).unwrap();
    let sent = &server.requests()[0];
    assert_eq!(sent.header("Authorization"), None);
    assert_eq!(sent.body["chat_template_kwargs"]["enable_thinking"], false);
    assert_eq!(sent.body["top_k"], 5, "per-request extra_body wins");
    assert_eq!(sent.body["temperature"], 0.7);
    // Reasoning models get max_completion_tokens and no temperature.
    let server = ScriptedServer::start(vec![Step::completion("ok", "stop")]);
    let config = LlmConfig {
        reasoning_model: true,
        reasoning_effort: Some("low".into()),
        ..fast_config(&server.base_url)
    };
    LlmClient::with_key(config, None)
        .unwrap()
        .chat(
            &ChatRequest::new(vec![Message::user("x")]),
            &CallContext::new("p"),
        )
        .unwrap();
    let sent = &server.requests()[0].body;
    assert_eq!(
        (
            sent["max_completion_tokens"].as_u64(),
            sent.get("max_tokens")
        ),
        (Some(256), None)
    );
    assert_eq!(
        (sent.get("temperature"), sent["reasoning_effort"].as_str()),
        (None, Some("low"))
    );
}

#[test]
fn critic_answer_becomes_the_focus_areas() {
    let server = ScriptedServer::start(vec![
        Step::completion("", "stop"),
        Step::completion(
            "<think>the hop is short</think>Strength: stable torso. Weakness: short thigh. Lengthen the thigh capsule by 20%.",
            "stop",
        ),
    ]);
    let config = LlmConfig {
        critic_model: Some("critic-model".into()),
        length_retries: 0,
        ..fast_config(&server.base_url)
    };
    let op = operator(client_with_key(config));
    let input = CriticInput {
        morphology: parent(),
        rollout_statistics: "falls after 0.8 s; hip pinned at its limit 62% of steps".into(),
    };
    let focus = op.critique(&input, &tag("k")).unwrap();
    assert_eq!(
        focus,
        "Strength: stable torso. Weakness: short thigh. Lengthen the thigh capsule by 20%."
    );
    let reqs = server.requests();
    // The empty first answer (no length retry configured) costs a turn; the next turn asks
    // again with the same conversation, since there is no answer to repair.
    assert_eq!(reqs.len(), 2);
    assert_eq!(reqs[0].body, reqs[1].body);
    let req = &reqs[1];
    assert_eq!(req.body["model"], "critic-model");
    assert!(
        req.message(0)
            .starts_with("You are a robotics expert acting as a critic")
    );
    for needle in [
        "Task: hopper: hop forward",
        PARENT_XML,
        "Locomotion Score: 812.35",
        "hip (hinge)",
        "hip pinned at its limit",
    ] {
        assert!(
            req.message(1).contains(needle),
            "critic prompt lacks {needle:?}"
        );
    }
}

#[test]
fn concurrency_limit_caps_requests_in_flight() {
    let slow = Step::completion("ok", "stop").delayed(Duration::from_millis(150));
    let server = ScriptedServer::start(vec![slow; 4]);
    let config = LlmConfig {
        max_concurrency: 1,
        ..fast_config(&server.base_url)
    };
    let client = Arc::new(client_with_key(config));
    let handles: Vec<_> = (0..4)
        .map(|_| {
            let client = client.clone();
            std::thread::spawn(move || {
                client.chat(
                    &ChatRequest::new(vec![Message::user("x")]),
                    &CallContext::new("p"),
                )
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap().unwrap().answer, "ok");
    }
    assert_eq!(server.requests().len(), 4);
    assert_eq!(server.peak_in_flight(), 1);
}

#[test]
fn call_log_totals_survive_reopening() {
    let server = ScriptedServer::start(vec![
        Step::error(500, "x"),
        Step::completion("a", "stop"),
        Step::completion("b", "stop"),
    ]);
    let dir = temp_dir("totals");
    let path = dir.join("llm_calls.jsonl");
    {
        let log = Arc::new(CallLog::open(&path).unwrap());
        let client = client_with_key(fast_config(&server.base_url)).with_call_log(log.clone());
        client
            .chat(
                &ChatRequest::new(vec![Message::user("x")]),
                &CallContext::new("p"),
            )
            .unwrap();
        let t = log.totals();
        assert_eq!(
            (t.calls, t.attempts, t.completions, t.failed_attempts),
            (1, 2, 1, 1)
        );
    }
    // A killed run may leave half a line; reopening skips it and appends on a fresh line.
    std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .and_then(|mut f| std::io::Write::write_all(&mut f, b"{\"call_id\":"))
        .unwrap();
    let log = Arc::new(CallLog::open(&path).unwrap());
    assert_eq!(log.totals().prompt_tokens, 11);
    let client = client_with_key(fast_config(&server.base_url)).with_call_log(log.clone());
    let reply = client
        .chat(
            &ChatRequest::new(vec![Message::user("x")]),
            &CallContext::new("p"),
        )
        .unwrap();
    assert_eq!(reply.call_id, Some(1));
    let t = log.totals();
    assert_eq!((t.calls, t.prompt_tokens, t.completion_tokens), (2, 22, 44));
    assert_eq!(CallLog::read_records(&path).unwrap().len(), 3);
}

#[test]
fn list_models_and_key_from_env() {
    let server = ScriptedServer::start(vec![Step::json(
        200,
        json!({"object": "list", "data": [{"id": "qwen3:8b"}, {"id": "smollm2"}]}),
    )]);
    let models = client_with_key(fast_config(&server.base_url))
        .list_models()
        .unwrap();
    assert_eq!(models, ["qwen3:8b", "smollm2"]);
    assert_eq!(server.requests()[0].path, "/v1/models");
    // The first non-empty variable wins (PATH is always set; the other never is).
    let (key, from) =
        ApiKey::from_env(&["MORPHOGEN_TEST_UNSET_VARIABLE".into(), "PATH".into()]).unwrap();
    assert_eq!(from, "PATH");
    assert!(!format!("{key:?}").contains(&std::env::var("PATH").unwrap()));
}
