//! The LLM operator adapter against a real HTTP server on 127.0.0.1 with scripted answers:
//! an invalid answer gets a repair turn carrying the validator's reason and the fixed answer is
//! accepted as a canonical child; a model that never answers validly is a rejection with every
//! reason; the critic's answer becomes a critique. Calls are logged in the run directory.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use evolution::bounds::DesignBounds;
use evolution::critic::CritiqueInput;
use evolution::operators::OperatorContext;
use evolution::rng::{Purpose, stream};
use evolution::{EvolutionConfig, Individual, codec, llm_operators, setup};

/// Serves `answers` in order (the last one repeats), recording every request body.
fn server(answers: Vec<String>) -> (String, Arc<Mutex<Vec<String>>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", listener.local_addr().unwrap());
    let seen = Arc::new(Mutex::new(Vec::new()));
    let log = Arc::clone(&seen);
    std::thread::spawn(move || {
        for (k, stream) in listener.incoming().enumerate().take(20) {
            let Ok(mut stream) = stream else { return };
            let mut reader = BufReader::new(stream.try_clone().unwrap());
            let mut len = 0usize;
            loop {
                let mut line = String::new();
                if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
                    break;
                }
                if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                    len = v.trim().parse().unwrap_or(0);
                }
            }
            let mut body = vec![0u8; len];
            let _ = reader.read_exact(&mut body);
            log.lock()
                .unwrap()
                .push(String::from_utf8_lossy(&body).into_owned());
            let content = answers[k.min(answers.len() - 1)].clone();
            let reply = serde_json::json!({
                "id": "x", "object": "chat.completion", "model": "scripted",
                "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
                "usage": {"prompt_tokens": 10, "completion_tokens": 5, "total_tokens": 15}
            })
            .to_string();
            let _ = write!(
                stream,
                "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{reply}",
                reply.len()
            );
        }
    });
    (url, seen)
}

fn hopper() -> (String, Individual) {
    let xml = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/seeds/hopper/gym_hopper.xml"),
    )
    .unwrap();
    let m = codec::parse(&xml).unwrap();
    let ind = Individual {
        xml: codec::write(&m),
        xml_hash: codec::hash(&m),
        tree: codec::structure_tree(&m),
        fitness: Some(1.25),
        ..Individual::new(3, 0, 0, vec![], evolution::Origin::Seed)
    };
    (xml, ind)
}

fn config(url: &str) -> EvolutionConfig {
    let mut c = EvolutionConfig {
        operator: evolution::OperatorKind::Llm,
        ..Default::default()
    };
    c.llm.client.base_url = url.into();
    c.llm.client.model = "scripted".into();
    c.llm.client.max_retries = 0;
    c.llm.client.repair_attempts = 2;
    c.validation.stability_steps = 20;
    c.fitness.proxy = evolution::config::ProxyKind::Reuse;
    c
}

fn run_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("morphogen-llm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn an_invalid_answer_is_repaired_and_the_child_is_canonical() {
    let (xml, parent) = hopper();
    let fixed = xml.replace(
        r#"<motor name="thigh_joint" joint="thigh_joint" gear="200"/>"#,
        r#"<motor name="thigh_joint" joint="thigh_joint" gear="260"/>"#,
    );
    let unactuated = xml.replace(
        r#"<motor name="foot_joint" joint="foot_joint" gear="200"/>"#,
        "",
    );
    let (url, seen) = server(vec![unactuated, format!("```xml\n{fixed}\n```")]);
    let cfg = config(&url);
    let dir = run_dir("repair");
    let mut parts = setup::components(&cfg, setup::evaluator(&cfg, None).unwrap()).unwrap();
    llm_operators::install(&cfg, &dir, &mut parts).unwrap();
    let bounds = DesignBounds::for_task(&"hopper".parse().unwrap());
    let ctx = OperatorContext {
        task: &"hopper".parse().unwrap(),
        bounds: &bounds,
        generation: 1,
        island: 0,
        child: 100,
        history: std::slice::from_ref(&parent),
    };
    let mut rng = stream(1, Purpose::Operator, &[]);
    let child = parts.mutate.mutate(&parent, None, &ctx, &mut rng).unwrap();
    assert_eq!(parts.mutate.name(), "llm");
    assert!(
        child.description.contains("2 turn"),
        "{}",
        child.description
    );
    let m = codec::parse(&child.xml).unwrap();
    assert_eq!(codec::write(&m), child.xml, "the child is canonical");
    assert!(m.actuators.iter().any(|a| a.gear[0] == 260.0));
    let bodies = seen.lock().unwrap().clone();
    assert_eq!(bodies.len(), 2);
    assert!(
        bodies[0].contains("thigh_joint"),
        "the parent's XML is in the prompt"
    );
    // The system message states the bounds the validator enforces.
    for line in DesignBounds::for_task(&tasks::TaskKind::Hopper.into())
        .describe()
        .lines()
    {
        let escaped = serde_json::to_string(line).unwrap();
        assert!(
            bodies[0].contains(escaped.trim_matches('"')),
            "bound {line:?} missing from the prompt"
        );
    }
    let repair = bodies[1]
        .rsplit("The previous answer failed")
        .next()
        .unwrap();
    assert!(
        repair.contains("fails validation") && repair.contains("foot_joint"),
        "the repair turn carries the validator's reason: {repair}"
    );
    // Both turns' records name the child the operator was making.
    let records = llm::CallLog::read_records(&dir.join("llm_calls.jsonl")).unwrap();
    assert_eq!(records.len(), 2);
    assert!(
        records.iter().all(|r| r.individual == Some(100)),
        "{records:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_model_that_never_answers_validly_is_rejected_with_every_reason() {
    let (_, parent) = hopper();
    let (url, _) = server(vec!["no XML here".into()]);
    let cfg = config(&url);
    let dir = run_dir("reject");
    let mut parts = setup::components(&cfg, setup::evaluator(&cfg, None).unwrap()).unwrap();
    llm_operators::install(&cfg, &dir, &mut parts).unwrap();
    let bounds = DesignBounds::for_task(&"hopper".parse().unwrap());
    let ctx = OperatorContext {
        task: &"hopper".parse().unwrap(),
        bounds: &bounds,
        generation: 1,
        island: 0,
        child: 100,
        history: &[],
    };
    let mut rng = stream(1, Purpose::Operator, &[]);
    let err = parts
        .mutate
        .mutate(&parent, None, &ctx, &mut rng)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("LLM mutation rejected"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_critic_answer_becomes_the_critique() {
    let (_, parent) = hopper();
    let (url, seen) = server(vec![
        "Lengthen the leg capsule by 20% to lengthen the stride.".into(),
    ]);
    let cfg = config(&url);
    let dir = run_dir("critic");
    let mut parts = setup::components(&cfg, setup::evaluator(&cfg, None).unwrap()).unwrap();
    llm_operators::install(&cfg, &dir, &mut parts).unwrap();
    let critic = parts.critic.unwrap();
    let c = critic
        .critique(&CritiqueInput {
            individual: &parent,
            model: None,
            task: &"hopper".parse().unwrap(),
        })
        .unwrap();
    assert!(c.text.contains("Lengthen the leg"), "{}", c.text);
    assert!(
        seen.lock().unwrap()[0].contains("1.25"),
        "the score is in the critic prompt"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_preflight_prompt_is_a_crossover_of_k_copies_of_the_largest_seed() {
    let (xml, _) = hopper();
    let cfg = config("http://127.0.0.1:9/v1");
    let dir = run_dir("largest");
    let mut parts = setup::components(&cfg, setup::evaluator(&cfg, None).unwrap()).unwrap();
    let handle = llm_operators::install(&cfg, &dir, &mut parts).unwrap();
    let prompt = handle.largest_prompt(&["<mujoco model=\"small\"/>".to_string(), xml.clone()], 4);
    assert_eq!(prompt.len(), 2);
    assert_eq!(
        prompt[1]
            .content
            .matches("Sampled Morphology Information")
            .count(),
        3
    );
    assert_eq!(prompt[1].content.matches("thigh_joint").count() % 4, 0);
    assert!(!prompt[1].content.contains("small"));
    assert!(handle.halted().is_none());
    let _ = std::fs::remove_dir_all(dir);
}
