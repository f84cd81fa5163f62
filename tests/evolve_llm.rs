//! `morphogen evolve hopper --operator llm` end to end against a real llama.cpp server (the
//! `xllamacpp` wheel on 127.0.0.1, 1 thread, requiring an API key): the real binary, prompts,
//! client, call log, validator, PPO evaluation and run directory, with the smallest budget that
//! still goes through the whole path (1 island, 1 generation, a few children, tiny PPO).
//!
//! - A random-weights GGUF serves three runs. `garbage`: free sampling writes bytes, so every
//!   child is rejected after all its repair turns with the extraction/parse failure of each.
//!   `grammar`: a GBNF grammar in the config's `llm.client.extra_body` forces a valid hopper
//!   (random gear and leg length), so crossover children are accepted, evaluated and critiqued.
//!   `invalid`: a grammar forces a hopper whose hip has no motor, so the validator's reason is
//!   recorded for every turn and sent back to the model in each repair turn.
//! - SmolLM2-135M (plausible prose with XML-ish text) serves one run on a real seed design;
//!   only shape is asserted there (what a 135M model writes is not ours to fix).
//!
//! Every run: exit 0 and a complete run directory; every HTTP attempt in `llm_calls.jsonl`, and
//! the server's own token counters equal to the log's sums; one coding call per repair turn of
//! each child; one critic call per accepted design, whose answer is that design's critique and
//! appears in its children's prompts; the token totals in the printed summary; the API key in no
//! file of the run directory and in no output; no evaluation worker left running; the server
//! gone once dropped.
//!
//! Needs `MORPHOGEN_PYTHON`, `MORPHOGEN_RANDOM_GGUF` and `MORPHOGEN_SMOLLM2_GGUF`, as printed by
//! `eval "$(bash tests/llm/setup.sh)"`, found by `testkit`. Under `CI` a missing one is a
//! failure; elsewhere the random model is written here and a missing interpreter or SmolLM2
//! prints one `SKIPPED` line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::random_gguf;
use llm::local_server::{LocalServer, LocalServerConfig};
use llm::{ApiKey, CallLog, CallRecord, Outcome};
use serde_json::{Value, json};

/// The API key: the servers require it, `evolve` gets it from `MORPHOGEN_API_KEY`.
const SECRET: &str = "sk-morphogen-e2e-sentinel-5d81c0f3";

/// A small valid hopper (planar root, one motorised hip), the random runs' seed designs.
/// `{gear}` and `{len}` are filled in per seed, or left to the grammar.
const MINI_HOPPER: &str = r#"<mujoco model="{name}"><worldbody><geom name="floor" type="plane" size="20 20 0.1"/><body name="torso" pos="0 0 1.25"><joint name="rootx" type="slide" axis="1 0 0"/><joint name="rootz" type="slide" axis="0 0 1"/><joint name="rooty" type="hinge" axis="0 1 0"/><geom name="torso" type="capsule" size="0.05 0.2"/><body name="leg" pos="0 0 -0.2"><joint name="hip" type="hinge" axis="0 -1 0" range="-150 0"/><geom name="leg" type="capsule" fromto="0 0 0 0 0 -0.{len}" size="0.04"/></body></body></worldbody>{actuator}</mujoco>"#;
const MOTOR: &str = r#"<actuator><motor name="hip" joint="hip" gear="{gear}"/></actuator>"#;

/// Reasons the validator or the XML extraction give (the `invalid:` texts and `ExtractError`).
const FAILURE_PREFIXES: &[&str] = &[
    "no <mujoco>…</mujoco> document was found",
    "the <mujoco> element is never closed",
    "the answer was empty",
    "the model returned empty content",
    "does not parse:",
    "fails validation:",
    "out of bounds:",
    "canonical form does not parse:",
    "the task refuses the robot:",
    "unstable",
];

fn scratch(name: &str) -> PathBuf {
    testkit::scratch_dir("evolve-llm", name)
}

/// `MINI_HOPPER` with `{name}`, then the given placeholders filled in.
fn mini(name: &str, motor: bool, fill: &[(&str, &str)]) -> String {
    let mut xml = MINI_HOPPER
        .replace("{name}", name)
        .replace("{actuator}", if motor { MOTOR } else { "" });
    for (k, v) in fill {
        xml = xml.replace(&format!("{{{k}}}"), v);
    }
    xml
}

/// A GBNF grammar whose only sentences are `template` with each `{rule}` placeholder replaced
/// by a sentence of that rule (`rules`: name → GBNF right-hand side).
fn gbnf(template: &str, rules: &[(&str, &str)]) -> String {
    let literal = |s: &str| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""));
    let parts: Vec<String> = template
        .split(['{', '}'])
        .enumerate()
        .filter(|(_, p)| !p.is_empty())
        .map(|(i, p)| {
            if i % 2 == 0 {
                literal(p)
            } else {
                p.to_string()
            }
        })
        .collect();
    let mut g = format!("root ::= {}\n", parts.join(" "));
    for (name, rhs) in rules {
        g.push_str(&format!("{name} ::= {rhs}\n"));
    }
    g
}

/// The server's (prompt tokens incl. cached, completion tokens) counters.
fn counters(server: &LocalServer) -> (f64, f64) {
    let m = server.metrics().unwrap();
    let get = |k: &str| {
        *m.get(k)
            .unwrap_or_else(|| panic!("no {k} in /metrics: {m:?}"))
    };
    (
        get("llamacpp:prompt_tokens_total") + get("llamacpp:prompt_tokens_cached_total"),
        get("llamacpp:tokens_predicted_total"),
    )
}

/// One finished `evolve` run.
struct Run {
    name: String,
    dir: PathBuf,
    stdout: String,
    stderr: String,
    individuals: Vec<Value>,
    calls: Vec<CallRecord>,
    /// What the server counted while the run was going: (prompt, completion) tokens.
    server_tokens: (f64, f64),
}

/// What a run was configured with.
struct Setup<'a> {
    name: &'a str,
    model: &'a str,
    seeds: &'a Path,
    offspring: usize,
    /// The config file (budget fields without a flag, LLM client settings).
    config: Value,
    pi0: Option<&'a Path>,
}

/// Runs `morphogen evolve hopper --operator llm …` against `server` with the key in the
/// environment, and reads back what it wrote.
fn evolve(server: &LocalServer, root: &Path, s: &Setup<'_>) -> Run {
    let dir = root.join(s.name);
    let cfg = root.join(format!("{}.json", s.name));
    std::fs::write(&cfg, serde_json::to_string_pretty(&s.config).unwrap()).unwrap();
    let before = counters(server);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_morphogen"));
    cmd.args(["evolve", "hopper", "--operator", "llm", "--llm-url"])
        .arg(server.base_url())
        .args(["--model", s.model, "--generations", "1", "--islands", "1"])
        .args(["--offspring", &s.offspring.to_string()])
        .args([
            "--proxy",
            "reuse",
            "--pretrain-steps",
            "256",
            "--finetune-steps",
            "128",
        ])
        .args(["--workers", "1", "--eval-timeout", "300"])
        .arg("--seeds-dir")
        .arg(s.seeds)
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&dir)
        .arg("-q")
        .env("MORPHOGEN_API_KEY", SECRET)
        .env_remove("OPENAI_API_KEY");
    if let Some(p) = s.pi0 {
        cmd.arg("--pi0").arg(p);
    }
    let out = cmd.output().unwrap();
    let after = counters(server);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "{}: evolve failed ({})\nstdout:\n{stdout}\nstderr:\n{stderr}\nserver:\n{}",
        s.name,
        out.status,
        server.stderr_tail()
    );
    let individuals = std::fs::read_to_string(dir.join("individuals.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let calls = CallLog::read_records(&dir.join("llm_calls.jsonl")).unwrap();
    Run {
        name: s.name.to_string(),
        dir,
        stdout,
        stderr,
        individuals,
        calls,
        server_tokens: (after.0 - before.0, after.1 - before.1),
    }
}

fn text<'a>(v: &'a Value, key: &str) -> Option<&'a str> {
    v[key].as_str()
}

fn accepted(ind: &Value) -> bool {
    ind["rejection_reason"].is_null()
}

/// Turns the coding LLM took for a child: from its rejection reasons (`turn N: …`) or from
/// its change (`LLM mutation accepted after N turn(s)`).
fn turns(child: &Value) -> u32 {
    let reason = text(child, "rejection_reason").unwrap_or("");
    if reason.starts_with("operator failed: LLM ") {
        return (1..=10)
            .take_while(|k| reason.contains(&format!("turn {k}: ")))
            .count() as u32;
    }
    let change = text(child, "change").unwrap_or_else(|| panic!("no change: {child}"));
    change
        .split("accepted after ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no turn count in {change:?}"))
}

/// The reason of each turn of a child rejected by the operator.
fn turn_reasons(child: &Value) -> Vec<String> {
    let reason = text(child, "rejection_reason").unwrap_or("");
    let n = turns(child);
    (1..=n)
        .map(|k| {
            let start = reason.find(&format!("turn {k}: ")).unwrap() + format!("turn {k}: ").len();
            let end = reason
                .find(&format!("; turn {}: ", k + 1))
                .unwrap_or(reason.len());
            reason[start..end].to_string()
        })
        .collect()
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Processes whose command line mentions `needle` (Linux `/proc`).
fn processes_mentioning(needle: &str) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().parse::<u32>().is_ok())
        .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .filter(|c| c.contains(needle))
        .collect()
}

/// What every run must show, whatever the model wrote. Returns the seeds and the children.
fn check_run(run: &Run, model: &str, repair_attempts: u32) -> (Vec<Value>, Vec<Value>) {
    let name = &run.name;
    for f in [
        "config.json",
        "state.json",
        "individuals.jsonl",
        "generations.csv",
        "best.xml",
    ] {
        assert!(run.dir.join(f).is_file(), "{name}: no {f}");
    }
    assert!(run.stdout.contains("results in"), "{name}: {}", run.stdout);
    assert!(!run.stderr.contains("panicked"), "{name}: {}", run.stderr);
    let (seeds, children): (Vec<Value>, Vec<Value>) = run
        .individuals
        .iter()
        .cloned()
        .partition(|i| i["generation"] == 0);
    assert!(
        !seeds.is_empty() && seeds.iter().all(accepted),
        "{name}: {seeds:?}"
    );
    assert!(!children.is_empty(), "{name}: no children");

    // Every attempt is a completion from the server we started (the key was accepted), logged.
    let calls = &run.calls;
    assert!(!calls.is_empty(), "{name}: empty call log");
    for c in calls {
        assert_eq!(c.http_status, Some(200), "{name}: {c:?}");
        assert!(c.outcome.is_completion() && c.stream, "{name}: {c:?}");
        assert_eq!(c.model, model);
        assert!(
            c.prompt_tokens.is_some() && c.completion_tokens.is_some(),
            "{c:?}"
        );
        assert!(c.latency_s > 0.0);
    }
    let prompt: u64 = calls.iter().filter_map(|c| c.prompt_tokens).sum();
    let completion: u64 = calls.iter().filter_map(|c| c.completion_tokens).sum();
    assert_eq!(
        (prompt as f64, completion as f64),
        run.server_tokens,
        "{name}: the server saw other tokens than the log holds (a request missing from the log?)"
    );
    // attempts of one call are numbered 1..n; the first carries the request messages
    let mut by_call: BTreeMap<u64, Vec<&CallRecord>> = BTreeMap::new();
    for c in calls {
        by_call.entry(c.call_id).or_default().push(c);
    }
    for (id, attempts) in &by_call {
        let numbers: Vec<u32> = attempts.iter().map(|a| a.attempt).collect();
        assert_eq!(
            numbers,
            (1..=attempts.len() as u32).collect::<Vec<_>>(),
            "call {id}"
        );
        assert!(
            attempts[0].messages.is_some(),
            "call {id} logged without its prompt"
        );
    }
    let first_attempts: Vec<&CallRecord> = by_call.values().map(|a| a[0]).collect();

    // Token totals in the printed run summary, equal to the log's.
    let summary = format!(
        "LLM: {} calls, {} HTTP attempts (0 failed), {prompt} prompt + {completion} completion tokens",
        by_call.len(),
        calls.len()
    );
    assert!(
        run.stdout.contains(&summary),
        "{name}: no `{summary}` in\n{}",
        run.stdout
    );
    assert!(run.stdout.contains("llm_calls.jsonl"), "{}", run.stdout);

    // One critic call per accepted design, labelled with its id; its answer is the critique.
    let critic_labels: BTreeSet<String> = first_attempts
        .iter()
        .filter(|c| c.role == "critic")
        .map(|c| c.label.clone().unwrap())
        .collect();
    let accepted_ids: BTreeSet<String> = run
        .individuals
        .iter()
        .filter(|i| accepted(i))
        .map(|i| format!("critique of {}", i["id"]))
        .collect();
    assert_eq!(
        critic_labels, accepted_ids,
        "{name}: critic calls vs accepted designs"
    );
    for ind in run.individuals.iter().filter(|i| accepted(i)) {
        let label = format!("critique of {}", ind["id"]);
        let answer = calls
            .iter()
            .rev()
            .find(|c| c.label.as_deref() == Some(&label))
            .and_then(|c| c.response.clone())
            .unwrap();
        let critique = ind["critique"]["text"]
            .as_str()
            .unwrap_or_else(|| panic!("{name}: accepted design without critique: {ind}"));
        assert!(!critique.is_empty());
        assert!(
            answer.trim().starts_with(critique.trim_end_matches('…')),
            "{name}: critique {critique:?} is not the critic's answer {answer:?}"
        );
    }

    // One coding call per turn of each child; mutation for one parent, crossover for two.
    for child in &children {
        let op = text(child, "operator").unwrap();
        assert!(op == "llm" || op.starts_with("llm:"), "{name}: {child}");
    }
    let coding: Vec<&&CallRecord> = first_attempts
        .iter()
        .filter(|c| c.role == "mutate" || c.role == "crossover")
        .collect();
    let expected_turns: u32 = children.iter().map(turns).sum();
    assert_eq!(
        coding.len() as u32,
        expected_turns,
        "{name}: coding calls vs turns"
    );
    for role in ["mutate", "crossover"] {
        let parents = if role == "mutate" { 1 } else { 2 };
        let turns_of_role: u32 = children
            .iter()
            .filter(|c| c["parents"].as_array().unwrap().len() == parents)
            .map(turns)
            .sum();
        let calls_of_role = coding.iter().filter(|c| c.role == role).count() as u32;
        assert_eq!(calls_of_role, turns_of_role, "{name}: {role} calls");
    }
    for child in &children {
        assert!(
            turns(child) >= 1 && turns(child) <= repair_attempts,
            "{child}"
        );
    }

    // The critiques reach the coding prompts: a first-turn prompt shows its parents' focus
    // areas; a repair turn sends the failure back.
    let critiques: Vec<String> = seeds
        .iter()
        .map(|s| s["critique"]["text"].as_str().unwrap().to_string())
        .collect();
    for c in &coding {
        let messages = c.messages.as_ref().unwrap();
        let user = &messages.last().unwrap().content;
        if c.turn == 1 {
            let shown = critiques
                .iter()
                .filter(|k| user.contains(&format!("- Focus areas: {k}")))
                .count();
            let parents = if c.role == "mutate" { 1 } else { 2 };
            assert!(
                shown >= parents,
                "{name}: prompt without the parents' critiques: {user}"
            );
            assert!(user.contains("Locomotion Score"), "{user}");
        } else {
            assert!(
                user.starts_with("The previous answer failed: "),
                "{name}: {user}"
            );
            assert_eq!(messages[messages.len() - 2].role, llm::Role::Assistant);
        }
    }
    for child in children
        .iter()
        .filter(|c| c["parents"].as_array().unwrap().len() == 1)
    {
        let parent = seeds
            .iter()
            .find(|s| s["id"] == child["parents"][0])
            .unwrap();
        assert_eq!(
            child["guidance"], parent["critique"]["text"],
            "{name}: guidance"
        );
    }
    for child in children.iter().filter(|c| !accepted(c)) {
        let reason = text(child, "rejection_reason").unwrap();
        if reason.starts_with("operator failed: ") {
            for r in turn_reasons(child) {
                assert!(
                    FAILURE_PREFIXES.iter().any(|p| r.starts_with(p)),
                    "{name}: unexplained turn failure {r:?}"
                );
            }
        }
    }

    // The key is in no file and no output; no evaluation worker outlives the run.
    for f in files(&run.dir) {
        let bytes = std::fs::read(&f).unwrap();
        assert!(
            !bytes.windows(SECRET.len()).any(|w| w == SECRET.as_bytes()),
            "{name}: the API key is in {}",
            f.display()
        );
    }
    assert!(!run.stdout.contains(SECRET) && !run.stderr.contains(SECRET));
    let left = processes_mentioning(&run.dir.display().to_string());
    assert!(left.is_empty(), "{name}: processes left running: {left:?}");
    (seeds, children)
}

fn llm_config(max_tokens: u32, repair_attempts: u32, extra_body: Value) -> Value {
    json!({
        "max_tokens": max_tokens, "repair_attempts": repair_attempts, "extra_body": extra_body,
        "max_concurrency": 1, "timeout_s": 300, "max_retries": 1, "backoff_base_s": 0.1,
    })
}

/// The budget fields that have no flag.
fn config(crossover_rate: f64, llm: Value) -> Value {
    json!({
        "island_size": 2, "crossover_rate": crossover_rate,
        "fitness": {"episodes": 1, "horizon": 50,
                    "ppo": {"num_envs": 2, "num_steps": 64, "update_epochs": 1, "num_minibatches": 2}},
        "validation": {"stability_steps": 20},
        "llm": {"client": llm},
    })
}

fn assert_gone(pid: u32) {
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "the llama.cpp server (pid {pid}) outlived its LocalServer"
    );
}

#[test]
fn evolve_with_a_random_weights_model_rejects_garbage_and_evaluates_grammar_forced_children() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let root = scratch("random");
    let model = random_gguf(&python, &root);
    assert!(model.is_file(), "no model at {}", model.display());
    let seeds = root.join("seeds");
    std::fs::create_dir_all(&seeds).unwrap();
    std::fs::write(
        seeds.join("mini_a.xml"),
        mini("mini_a", true, &[("gear", "50"), ("len", "5")]),
    )
    .unwrap();
    std::fs::write(
        seeds.join("mini_b.xml"),
        mini("mini_b", true, &[("gear", "60"), ("len", "4")]),
    )
    .unwrap();

    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        alias: "random-tiny".into(),
        api_key: ApiKey::new(SECRET),
        ctx: 8192,
        ..LocalServerConfig::default()
    })
    .unwrap();
    let pid = server.pid();

    // 1. Free sampling: bytes. Every child is rejected after all three turns, each turn with
    //    its extraction or parse failure; the length retry doubles the token limit.
    let run = evolve(
        &server,
        &root,
        &Setup {
            name: "garbage",
            model: "random-tiny",
            seeds: &seeds,
            offspring: 2,
            config: config(0.0, llm_config(16, 3, json!({}))),
            pi0: None,
        },
    );
    let (_, children) = check_run(&run, "random-tiny", 3);
    assert_eq!(children.len(), 2);
    for child in &children {
        let reason = text(child, "rejection_reason").unwrap_or_else(|| panic!("{child}"));
        assert!(
            reason.starts_with("operator failed: LLM mutation rejected: turn 1: "),
            "{reason}"
        );
        assert_eq!(turns(child), 3, "{reason}");
        assert_eq!(child["operator"], "llm");
        assert!(child["fitness"].is_null() && child["stage1"].is_null());
    }
    // the pre-flight probe asks for 1 token and is never retried
    let answers = run.calls.iter().filter(|c| c.role != "preflight");
    for c in answers.filter(|c| c.outcome == Outcome::Truncated) {
        assert_eq!(c.finish_reason.as_deref(), Some("length"));
        match c.attempt {
            1 => assert!(
                c.retry
                    .as_deref()
                    .is_some_and(|r| r.contains("max_tokens 32"))
            ),
            _ => assert_eq!(c.max_tokens, 32),
        }
    }
    assert!(run.calls.iter().any(|c| c.attempt == 2), "no length retry");
    let pi0 = run.dir.join("policies/pi0.ckpt");

    // 2. A grammar forces a valid hopper: crossover children are accepted on the first turn,
    //    evaluated with the parent's policy, and critiqued.
    let child_grammar = gbnf(
        &mini("llm_child", true, &[]),
        &[("gear", "[1-3] [0-9] [0-9]"), ("len", "[3-6]")],
    );
    let run = evolve(
        &server,
        &root,
        &Setup {
            name: "grammar",
            model: "random-tiny",
            seeds: &seeds,
            offspring: 2,
            config: config(1.0, llm_config(800, 2, json!({"grammar": child_grammar}))),
            pi0: Some(&pi0),
        },
    );
    let (_, children) = check_run(&run, "random-tiny", 2);
    assert_eq!(children.len(), 2);
    for child in &children {
        assert_eq!(child["parents"].as_array().unwrap().len(), 2, "{child}");
        assert_eq!(child["operator"], "llm:crossover");
        assert_eq!(
            text(child, "change"),
            Some("LLM crossover accepted after 1 turn(s)")
        );
        let xml = text(child, "xml").unwrap();
        assert!(xml.contains(r#"<mujoco model="llm_child">"#), "{xml}");
        if accepted(child) {
            assert!(
                child["stage1"].is_number() && child["fitness"].is_number(),
                "{child}"
            );
            assert!(child["critique"]["text"].is_string());
        } else {
            // two children drew the same gear and length (1 in 1200)
            assert!(
                text(child, "rejection_reason").is_some_and(|r| r.starts_with("duplicate of")),
                "{child}"
            );
        }
    }
    assert!(children.iter().any(accepted), "no child was evaluated");

    // 3. A grammar forces a hopper whose hip has no motor: the validator rejects every turn,
    //    and each repair turn carries its reason back to the model.
    let unmotored = gbnf(&mini("llm_child", false, &[]), &[("len", "[3-6]")]);
    let run = evolve(
        &server,
        &root,
        &Setup {
            name: "invalid",
            model: "random-tiny",
            seeds: &seeds,
            offspring: 1,
            config: config(0.0, llm_config(800, 2, json!({"grammar": unmotored}))),
            pi0: Some(&pi0),
        },
    );
    let (_, children) = check_run(&run, "random-tiny", 2);
    let reasons = turn_reasons(&children[0]);
    assert_eq!(reasons.len(), 2, "{:?}", children[0]);
    for r in &reasons {
        assert!(
            r.starts_with("fails validation:") && r.contains("has no motor"),
            "{r}"
        );
    }
    let repair = run
        .calls
        .iter()
        .find(|c| c.role == "mutate" && c.turn == 2)
        .and_then(|c| c.messages.as_ref())
        .unwrap();
    let sent = &repair.last().unwrap().content;
    assert!(
        sent.starts_with("The previous answer failed: fails validation:")
            && sent.contains("has no motor"),
        "{sent}"
    );

    drop(server);
    assert_gone(pid);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn evolve_with_smollm2_completes_and_records_every_call() {
    let Some(python) = testkit::python_with_llama_cpp() else {
        return;
    };
    let Some(model) = testkit::smollm2_gguf(&python) else {
        return;
    };
    let root = scratch("smollm2");
    let seeds = root.join("seeds");
    std::fs::create_dir_all(&seeds).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/seeds/hopper/gym_hopper.xml"),
        seeds.join("gym_hopper.xml"),
    )
    .unwrap();
    let server = LocalServer::start(&LocalServerConfig {
        python,
        model,
        alias: "smollm2".into(),
        api_key: ApiKey::new(SECRET),
        ctx: 8192,
        ..LocalServerConfig::default()
    })
    .unwrap();
    let pid = server.pid();
    let mut llm = llm_config(48, 2, json!({}));
    llm["temperature"] = json!(0.0);
    llm["length_retries"] = json!(0);
    let run = evolve(
        &server,
        &root,
        &Setup {
            name: "smollm2",
            model: "smollm2",
            seeds: &seeds,
            offspring: 1,
            config: config(0.0, llm),
            pi0: None,
        },
    );
    let (_, children) = check_run(&run, "smollm2", 2);
    assert_eq!(children.len(), 1);
    // a 135M model's answer: rejected with a reason, or (rarely) a valid design that is
    // evaluated or a copy of its parent
    let child = &children[0];
    if !accepted(child) {
        let reason = text(child, "rejection_reason").unwrap();
        assert!(
            reason.starts_with("operator failed: LLM mutation rejected: turn 1: ")
                || reason.starts_with("duplicate of individual"),
            "{reason}"
        );
    }
    assert!(
        run.calls
            .iter()
            .all(|c| c.server_model.as_deref() == Some("smollm2")),
        "{:?}",
        run.calls
    );
    drop(server);
    assert_gone(pid);
    let _ = std::fs::remove_dir_all(&root);
}
