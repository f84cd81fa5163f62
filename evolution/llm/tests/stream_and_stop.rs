//! Streaming, the idle and total timeouts, the statuses that are not retried (504, exhausted
//! quota), the consecutive-failure stop, the pre-flight checks and the per-individual call
//! records — against the scripted HTTP server on 127.0.0.1 (`common`), which streams
//! server-sent events with real pauses between them.

mod common;

use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use llm::{
    CallContext, CallLog, CallTag, ChatRequest, LlmConfig, LlmError, LlmOperator, Message,
    MorphologyInfo, Outcome, PreflightError, PromptSet,
};
use serde_json::json;

const NO_PAUSE: Duration = Duration::ZERO;

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// A streamed answer: `deltas` as content/reasoning chunks, a finish chunk, usage, `[DONE]`.
fn streamed(deltas: &[serde_json::Value], pause: Duration) -> Step {
    let mut events: Vec<(Duration, Option<String>)> = vec![(
        NO_PAUSE,
        Some(chunk(json!({"role": "assistant", "content": null}), None)),
    )];
    for d in deltas {
        events.push((pause, Some(chunk(d.clone(), None))));
    }
    events.push((NO_PAUSE, Some(chunk(json!({}), Some("stop")))));
    events.push((NO_PAUSE, Some(usage_chunk(13, 21))));
    events.push((NO_PAUSE, Some("[DONE]".to_string())));
    Step::stream(events)
}

fn ask(client: &llm::LlmClient) -> Result<llm::ChatReply, LlmError> {
    client.chat(
        &ChatRequest::new(vec![Message::user("x")]),
        &CallContext::new("probe").with_individual(7),
    )
}

fn logged(config: LlmConfig, name: &str) -> (llm::LlmClient, Arc<CallLog>) {
    let log = Arc::new(CallLog::open(temp_dir(name).join("llm_calls.jsonl")).unwrap());
    (client_with_key(config).with_call_log(log.clone()), log)
}

#[test]
fn streamed_answers_collect_reasoning_in_all_three_conventions() {
    let (a, b) = CHILD_XML.split_at(40);
    let server = ScriptedServer::start(vec![
        // llama.cpp --reasoning-format deepseek, SGLang, older vLLM
        streamed(
            &[
                json!({"reasoning_content": "widen "}),
                json!({"reasoning_content": "the hip"}),
                json!({"content": a}),
                json!({"content": b}),
            ],
            ms(20),
        ),
        // vLLM >= 0.11, Ollama's /v1
        streamed(
            &[
                json!({"reasoning": "vllm "}),
                json!({"reasoning": "style"}),
                json!({"content": CHILD_XML}),
            ],
            ms(20),
        ),
        // no reasoning parser: think tags inside the content deltas, split mid-tag
        streamed(
            &[
                json!({"content": "<thi"}),
                json!({"content": "nk>tags "}),
                json!({"content": "inline</th"}),
                json!({"content": format!("ink>\n{a}")}),
                json!({"content": b}),
            ],
            ms(20),
        ),
    ]);
    let (client, log) = logged(fast_config(&server.base_url), "stream-conventions");
    let thoughts: Vec<String> = (0..3)
        .map(|_| {
            let r = ask(&client).unwrap();
            assert_eq!(r.answer, CHILD_XML);
            assert_eq!(r.finish_reason.as_deref(), Some("stop"));
            assert_eq!(
                (r.usage.prompt_tokens, r.usage.completion_tokens),
                (Some(13), Some(21))
            );
            assert_eq!(r.model.as_deref(), Some("scripted-model"));
            r.thought
        })
        .collect();
    assert_eq!(thoughts, ["widen the hip", "vllm style", "tags inline"]);
    let reqs = server.requests();
    assert!(
        reqs.iter()
            .all(|r| r.body["stream"] == true && r.body["stream_options"]["include_usage"] == true)
    );
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records.len(), 3);
    for r in &records {
        assert!(r.stream && r.outcome == Outcome::Ok, "{r:?}");
        assert_eq!((r.individual, r.prompt_tokens), (Some(7), Some(13)));
        assert!(r.first_event_s.is_some_and(|f| f <= r.latency_s), "{r:?}");
    }
    assert_eq!(records[0].reasoning.as_deref(), Some("widen the hip"));
    assert_eq!(records[2].reasoning, None, "think tags stay in the content");
    assert!(
        records[2]
            .response
            .as_deref()
            .unwrap_or("")
            .starts_with("<think>")
    );
    assert_eq!(
        log.take_totals_for(7).map(|t| (t.calls, t.prompt_tokens)),
        Some((3, 39))
    );
    assert_eq!(log.take_totals_for(7), None, "taken once");
}

#[test]
fn a_silent_stream_is_an_idle_timeout_but_a_slow_steady_one_is_not() {
    let content = |i: usize| json!({"content": CHILD_XML[i * 10..(i + 1) * 10].to_string()});
    let deltas: Vec<_> = (0..CHILD_XML.len() / 10).map(content).collect();
    let rest = json!({"content": CHILD_XML[deltas.len() * 10..].to_string()});
    let mut all = deltas.clone();
    all.push(rest);
    // 1: silent for 1.5 s mid-answer; 2: the same answer, one event every 50 ms (longer in
    // total than the idle timeout, and with keep-alive comments it would be fine too).
    let mut stalled = vec![(NO_PAUSE, Some(chunk(json!({"content": "<mujoco"}), None)))];
    stalled.push((ms(1500), Some(chunk(json!({"content": ">"}), None))));
    let server = ScriptedServer::start(vec![Step::stream(stalled), streamed(&all, ms(50))]);
    let config = LlmConfig {
        idle_timeout_s: 0.5,
        timeout_s: 30.0,
        ..fast_config(&server.base_url)
    };
    let (client, log) = logged(config, "idle");
    let t0 = Instant::now();
    let reply = ask(&client).unwrap();
    assert_eq!((reply.answer.as_str(), reply.attempts), (CHILD_XML, 2));
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!(records[0].outcome, Outcome::IdleTimeout);
    assert!(
        records[0].latency_s < 1.4,
        "gave up after the idle timeout: {records:?}"
    );
    let err = records[0].error.as_deref().unwrap_or("");
    assert!(err.contains("after 1 streamed event"), "{err}");
    assert!(records[0].retry.is_some());
    assert_eq!(records[1].outcome, Outcome::Ok);
    assert!(
        records[1].latency_s > 0.5,
        "the steady stream outlasted the idle timeout: {records:?}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10));

    // Every attempt silent: the error says so and names the setting.
    let silent = Step::stream(vec![(ms(1500), Some("[DONE]".into()))]);
    let server = ScriptedServer::start(vec![silent.clone(), silent]);
    let config = LlmConfig {
        idle_timeout_s: 0.4,
        max_retries: 1,
        ..fast_config(&server.base_url)
    };
    let err = ask(&client_with_key(config)).unwrap_err();
    assert!(
        matches!(err, LlmError::IdleTimeout { attempts: 2, .. })
            && err.to_string().contains("idle_timeout_s"),
        "{err}"
    );
}

#[test]
fn the_total_timeout_cuts_a_stream_that_never_ends() {
    let events: Vec<_> = (0..100)
        .map(|_| (ms(30), Some(chunk(json!({"content": "a"}), None))))
        .collect();
    let server = ScriptedServer::start(vec![Step::stream(events)]);
    let config = LlmConfig {
        idle_timeout_s: 1.0,
        timeout_s: 0.5,
        max_retries: 0,
        ..fast_config(&server.base_url)
    };
    let t0 = Instant::now();
    let err = ask(&client_with_key(config)).unwrap_err();
    assert!(
        matches!(err, LlmError::Timeout { attempts: 1, .. }),
        "{err}"
    );
    assert!(
        t0.elapsed() < Duration::from_millis(1500),
        "{:?}",
        t0.elapsed()
    );
}

#[test]
fn a_cut_stream_is_retried_and_an_error_event_is_not() {
    let cut = Step::stream(vec![(
        NO_PAUSE,
        Some(chunk(json!({"content": "<muj"}), None)),
    )]);
    let error_event = Step::stream(vec![
        (NO_PAUSE, Some(chunk(json!({"content": "x"}), None))),
        (
            NO_PAUSE,
            Some(json!({"error": {"message": "slot 0 crashed"}}).to_string()),
        ),
    ]);
    let server = ScriptedServer::start(vec![
        cut,
        streamed(&[json!({"content": "fine"})], NO_PAUSE),
        error_event,
    ]);
    let (client, log) = logged(fast_config(&server.base_url), "cut");
    assert_eq!(ask(&client).unwrap().answer, "fine");
    let err = ask(&client).unwrap_err();
    assert!(
        matches!(&err, LlmError::Malformed { message, .. } if message.contains("slot 0 crashed")),
        "{err}"
    );
    let outcomes: Vec<Outcome> = CallLog::read_records(log.path())
        .unwrap()
        .iter()
        .map(|r| r.outcome)
        .collect();
    assert_eq!(
        outcomes,
        [Outcome::TransportError, Outcome::Ok, Outcome::Malformed]
    );
    assert_eq!(server.requests().len(), 3);
}

#[test]
fn gateway_timeouts_and_exhausted_quotas_are_not_retried() {
    let quota = Step::json(
        429,
        json!({"error": {"message": "You exceeded your current quota, please check your plan and billing details.",
                         "type": "insufficient_quota", "code": "insufficient_quota"}}),
    );
    let server = ScriptedServer::start(vec![
        Step::error(504, "upstream request timeout"),
        quota,
        Step::error(429, "Rate limit reached for requests"),
        Step::completion("ok", "stop"),
    ]);
    let client = client_with_key(fast_config(&server.base_url));
    let err = ask(&client).unwrap_err();
    assert!(
        matches!(&err, LlmError::GatewayTimeout { message, .. } if message.contains("upstream")),
        "{err}"
    );
    assert!(err.to_string().contains("stream = true"), "{err}");
    assert_eq!(server.requests().len(), 1);
    let err = ask(&client).unwrap_err();
    assert!(matches!(err, LlmError::QuotaExhausted { .. }), "{err}");
    assert!(err.to_string().contains("not retried"), "{err}");
    assert_eq!(server.requests().len(), 2);
    // A plain rate limit is still waited out.
    assert_eq!(ask(&client).unwrap().answer, "ok");
    assert_eq!(server.requests().len(), 4);
}

#[test]
fn consecutive_setup_failures_stop_the_client() {
    let server = ScriptedServer::start(vec![
        Step::error(401, "Invalid API Key"),
        Step::completion("fine", "stop"),
        Step::error(401, "Invalid API Key"),
        Step::error(401, "Invalid API Key"),
    ]);
    let config = LlmConfig {
        max_consecutive_failures: 2,
        ..fast_config(&server.base_url)
    };
    let client = client_with_key(config);
    assert!(ask(&client).is_err());
    assert_eq!(
        ask(&client).unwrap().answer,
        "fine",
        "a success resets the count"
    );
    assert!(ask(&client).is_err());
    assert!(client.halted().is_none());
    assert!(ask(&client).is_err());
    assert_eq!(client.consecutive_failures(), 2);
    let err = ask(&client).unwrap_err();
    assert!(
        matches!(&err, LlmError::Halted { failures: 2, last } if last.contains("Invalid API Key")),
        "{err}"
    );
    assert_eq!(server.requests().len(), 4, "nothing is sent once halted");
    assert!(matches!(client.halted(), Some(LlmError::Halted { .. })));
    // The operator passes the halt on, so the engine can stop.
    let op = LlmOperator::new(
        Arc::new(client),
        Arc::new(PromptSet::builtin().unwrap()),
        "hopper",
    );
    let parent = MorphologyInfo {
        xml: PARENT_XML.into(),
        ..Default::default()
    };
    let tag = CallTag {
        individual: Some(9),
        ..CallTag::default()
    };
    let rejected = op
        .mutate(&parent, "", &tag, |_| Ok::<(), String>(()))
        .unwrap_err();
    assert!(matches!(rejected.llm_error, Some(LlmError::Halted { .. })));
}

fn models(list: serde_json::Value) -> Step {
    Step::json(200, json!({"object": "list", "data": list}))
}

#[test]
fn preflight_names_the_cause_and_the_fix() {
    let prompt = [Message::system("s"), Message::user("the largest prompt")];
    // Fine: listed, context large enough; one 1-token probe with the prompt.
    let server = ScriptedServer::start(vec![
        models(json!([{"id": "test-model", "max_model_len": 4096}])),
        Step::completion("a", "length"),
    ]);
    let (client, log) = logged(fast_config(&server.base_url), "preflight-ok");
    let p = client.preflight(&prompt).unwrap();
    assert_eq!((p.context, p.prompt_tokens), (Some(4096), Some(11)));
    let reqs = server.requests();
    assert_eq!(
        (reqs[0].path.as_str(), reqs[1].body["max_tokens"].as_u64()),
        ("/v1/models", Some(1))
    );
    assert_eq!(reqs[1].message(1), "the largest prompt");
    let records = CallLog::read_records(log.path()).unwrap();
    assert_eq!((records.len(), records[0].role.as_str()), (1, "preflight"));

    // Unknown model, with what is served.
    let server = ScriptedServer::start(vec![models(json!([{"id": "qwen3:8b"}, {"id": "llama3"}]))]);
    let err = client_with_key(fast_config(&server.base_url))
        .preflight(&prompt)
        .unwrap_err();
    assert!(matches!(err, PreflightError::UnknownModel { .. }), "{err}");
    assert!(err.to_string().contains("qwen3:8b, llama3") && err.to_string().contains("--model"));

    // Too small a context: prompt 11 + max_tokens 256 > 200.
    let server = ScriptedServer::start(vec![
        models(json!([{"id": "test-model", "context_length": 200}])),
        Step::completion("a", "length"),
    ]);
    let err = client_with_key(fast_config(&server.base_url))
        .preflight(&prompt)
        .unwrap_err();
    assert_eq!(
        err,
        PreflightError::ContextTooSmall {
            model: "test-model".into(),
            context: 200,
            prompt_tokens: 11,
            max_tokens: 256
        }
    );
    assert!(err.to_string().contains("larger context"), "{err}");

    // No listing (404), then the probe is refused: a bad key.
    let server = ScriptedServer::start(vec![
        Step::error(404, "not found"),
        Step::error(401, "Invalid API Key"),
    ]);
    let err = client_with_key(fast_config(&server.base_url))
        .preflight(&prompt)
        .unwrap_err();
    assert!(
        matches!(err, PreflightError::Unauthorized { status: 401, .. })
            && err.to_string().contains("MORPHOGEN_API_KEY"),
        "{err}"
    );
    assert_eq!(server.requests().len(), 2, "the probe is not retried");

    // Nothing listening: within a second, naming --llm-url.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let t0 = Instant::now();
    let err = client_with_key(fast_config(&format!("http://127.0.0.1:{port}/v1")))
        .preflight(&prompt)
        .unwrap_err();
    assert!(matches!(err, PreflightError::Unreachable { .. }), "{err}");
    assert!(err.to_string().contains("--llm-url"));
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
}

#[test]
fn the_call_log_is_cut_back_to_a_checkpoint() {
    let server = ScriptedServer::start(vec![
        Step::completion("a", "stop"),
        Step::completion("b", "stop"),
        Step::completion("c", "stop"),
    ]);
    let path = temp_dir("truncate").join("llm_calls.jsonl");
    let log = Arc::new(CallLog::open(&path).unwrap());
    let client = client_with_key(fast_config(&server.base_url)).with_call_log(log.clone());
    ask(&client).unwrap();
    let checkpoint = log.byte_len();
    assert_eq!(checkpoint, std::fs::metadata(&path).unwrap().len());
    ask(&client).unwrap();
    drop(client);
    drop(log);
    let log = Arc::new(CallLog::open_truncated(&path, checkpoint).unwrap());
    assert_eq!((log.totals().calls, log.byte_len()), (1, checkpoint));
    let client = client_with_key(fast_config(&server.base_url)).with_call_log(log.clone());
    assert_eq!(
        ask(&client).unwrap().call_id,
        Some(1),
        "ids continue after the cut"
    );
    let records = CallLog::read_records(&path).unwrap();
    assert_eq!(
        records
            .iter()
            .map(|r| r.response.as_deref())
            .collect::<Vec<_>>(),
        [Some("a"), Some("c")]
    );
}
