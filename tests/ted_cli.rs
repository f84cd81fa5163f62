//! `morphogen ted` and `morphogen diversity` end to end, through the built binary: every line
//! of `tests/data/ted/ted_vectors.txt` via `--bracket`, bad input rejected with the line
//! number, robot files compared as kinematic trees, and the diversity tables.

use std::io::Write;
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_morphogen");

fn root(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn run_with_stdin(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("morphogen runs");
    let mut pipe = child.stdin.take().expect("stdin");
    let input = stdin.to_string();
    // write from a thread so a full stdout pipe cannot deadlock us
    let writer = std::thread::spawn(move || pipe.write_all(input.as_bytes()));
    let out = child.wait_with_output().expect("morphogen finishes");
    writer
        .join()
        .expect("writer thread")
        .expect("stdin written");
    out
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("morphogen runs")
}

#[test]
fn bracket_mode_reproduces_every_test_vector() {
    let text = std::fs::read_to_string(root("tests/data/ted/ted_vectors.txt")).expect("vectors");
    let mut input = String::new();
    let mut expected = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), 3);
        input.push_str(&format!("{}\t{}\n", f[0], f[1]));
        expected.push(f[2].parse::<f64>().expect("distance"));
    }
    let out = run_with_stdin(&["ted", "--bracket"], &input);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<f64> = String::from_utf8(out.stdout)
        .expect("utf-8")
        .lines()
        .map(|l| l.parse().expect("a number per line"))
        .collect();
    assert_eq!(got.len(), expected.len());
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g, e, "vector line {}", i + 1);
    }
}

#[test]
fn bracket_mode_names_the_bad_line_and_fails() {
    let out = run_with_stdin(&["ted", "--bracket"], "{a}\t{b}\n{a{b}}\t{a}\n{a}{b}\n");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("line 3"), "{stderr}");
    assert_eq!(String::from_utf8_lossy(&out.stdout), "1\n1\n");
    let out = run_with_stdin(&["ted", "--bracket"], "{a}\t{b{c}\n");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("line 1, second tree") && stderr.contains("not closed"),
        "{stderr}"
    );
}

#[test]
fn two_robot_files_give_both_distances() {
    let (a, b) = (
        root("assets/robots/ant.xml"),
        root("assets/seeds/ant/gym_ant.xml"),
    );
    let out = run(&["ted", &a, &b, "--json"]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["nodes"], serde_json::json!([5, 13]));
    assert_eq!(v["topology"]["distance"], 8.0);
    let k = v["kinematic"]["normalized"].as_f64().expect("number");
    assert!(k > 0.0 && k < 1.0);
    let s = v["kinematic"]["similarity"].as_f64().expect("number");
    assert!((k + s - 1.0).abs() < 1e-12);
    let text = run(&["ted", &a, &a]);
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("kinematic") && text.contains("similarity 1.0000"),
        "{text}"
    );
    // one file is not enough; a missing file names itself
    assert!(!run(&["ted", &a]).status.success());
    let missing = run(&["ted", &a, "no/such.xml"]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no/such.xml"));
}

#[test]
fn diversity_tables_and_means() {
    let files: Vec<String> = [
        "assets/robots/ant.xml",
        "assets/seeds/ant/gym_ant.xml",
        "assets/seeds/ant/hexapod.xml",
    ]
    .iter()
    .map(|f| root(f))
    .collect();
    let mut args = vec!["diversity"];
    args.extend(files.iter().map(String::as_str));
    args.push("--json");
    let out = run(&args);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let report = &v["report"];
    assert_eq!(report["pairs"], 3);
    assert_eq!(report["topology"]["values"][0][1], 8.0);
    for key in ["topology_normalized", "kinematic_normalized", "jsd"] {
        let mean = report[key]["mean"].as_f64().expect("mean");
        assert!(mean > 0.0 && mean < 1.0, "{key}: {mean}");
    }
    let text = run(&args[..args.len() - 1]);
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("mean topology TED (structural)") && text.contains("mean JSD (parameter)"),
        "{text}"
    );
    assert!(!run(&["diversity", &files[0]]).status.success());
}
