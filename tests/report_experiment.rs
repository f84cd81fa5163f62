//! End to end on the real pipeline, with tiny budgets: `morphogen experiment hopper` with the
//! built-in, blind and RGS operators (evolution, final evaluation, results.md); then, on one
//! of its run directories, `morphogen final` again (every job reused, same numbers),
//! `morphogen report` (plots, pictures, report.md) and `morphogen view` in headless Chromium
//! (lineage, designs, a rollout of the best design with its trained policy). None of them
//! changes a byte of the run directory, and none may be told to write into it. Bad inputs
//! give clear errors before any work starts.

mod browser;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use browser::cli::{self, fails, morphogen, ok, repo, s};

use serde_json::Value;

fn work(name: &str) -> PathBuf {
    cli::work("report_experiment", name)
}

/// Every line of a run's `individuals.jsonl`.
fn individuals(run: &Path) -> Vec<Value> {
    std::fs::read_to_string(run.join("individuals.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A PNG that decodes and is not a single flat colour.
fn assert_picture(p: &Path) {
    assert!(p.is_file(), "missing {}", p.display());
    let px = browser::pixels(p, 0.0, 1.0, 0.0, 1.0);
    assert!(
        px.colours >= 8 && px.saturated > 0,
        "{} looks blank: {px:?}",
        p.display()
    );
}

const OPERATORS: [&str; 3] = ["builtin", "blind", "rgs"];

/// Every file under `dir` with its length and modification time.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, std::time::SystemTime)> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::metadata(&p).unwrap();
            if m.is_dir() {
                todo.push(p.clone());
            }
            out.insert(p, (m.len(), m.modified().unwrap()));
        }
    }
    out
}

#[test]
fn experiment_final_report_and_view_on_a_real_run() {
    let w = work("hopper");
    let out = w.join("exp");
    let stdout = ok(&morphogen(&[
        "experiment",
        "hopper",
        "--operators",
        "builtin,blind,rgs",
        "--budget",
        "2",
        "--islands",
        "1",
        "--island-size",
        "2",
        "--offspring",
        "2",
        "--proxy",
        "reuse",
        "--pretrain-steps",
        "2048",
        "--finetune-steps",
        "1024",
        "--top",
        "1",
        "--seeds",
        "2",
        "--steps",
        "2048",
        "--eval-episodes",
        "2",
        "--out",
        s(&out),
        "-q",
    ]));
    assert!(stdout.contains("results.md"), "{stdout}");

    // experiment.json: every operator spent the same budget from the same start
    let exp = json(&out.join("experiment.json"));
    let ops = exp["operators"].as_array().unwrap();
    assert_eq!(ops.len(), 3);
    let n_seeds = testkit::count_xml(&repo().join("assets/seeds/hopper"));
    assert_eq!(exp["seeds"]["designs"].as_array().unwrap().len(), n_seeds);
    for (op, name) in ops.iter().zip(OPERATORS) {
        assert_eq!(op["operator"], name);
        assert!(op["evaluations"].as_u64().unwrap() >= 2, "{op}");
        assert_eq!(op["budget_reached"], true);
        let designs = op["final_report"]["designs"].as_array().unwrap();
        assert_eq!(designs.len(), 1);
        let runs = designs[0]["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0]["seed"], 0);
        assert_eq!(runs[1]["seed"], 1);
        for r in runs {
            assert!(r["distance_mean"].as_f64().unwrap().is_finite());
        }
        // the design retrained is the run's best generated design
        let run = out.join(name);
        let best_id = designs[0]["design"]["id"].as_u64().unwrap();
        let inds = individuals(&run);
        let best = inds
            .iter()
            .filter(|i| i["generation"].as_u64().unwrap() > 0 && !i["fitness"].is_null())
            .max_by(|a, b| {
                a["fitness"]
                    .as_f64()
                    .unwrap()
                    .total_cmp(&b["fitness"].as_f64().unwrap())
            })
            .unwrap();
        assert_eq!(best["id"].as_u64().unwrap(), best_id);
        // same π0 for every operator: the later runs load the first run's
        let cfg = json(&run.join("config.json"));
        if name != "builtin" {
            assert!(
                cfg["fitness"]["pi0"]
                    .as_str()
                    .unwrap()
                    .ends_with("builtin/policies/pi0.ckpt")
            );
        }
        assert!(out.join(format!("{name}-report/report.md")).is_file());
        assert!(out.join(format!("{name}-final/final.json")).is_file());
        assert!(!run.join("final.json").exists() && !run.join("report").exists());
    }
    // the seed generation is identical across operators (same seeds, seed and π0)
    let seed_fitness = |name: &str| -> Vec<f64> {
        individuals(&out.join(name))
            .into_iter()
            .filter(|i| i["generation"] == 0)
            .map(|i| i["fitness"].as_f64().unwrap_or(f64::NAN))
            .collect()
    };
    assert_eq!(seed_fitness("builtin"), seed_fitness("rgs"));

    // results.md has the tables
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    for needle in [
        "paper Table 1",
        "builtin¹",
        "blind¹",
        "rgs¹",
        "seed design",
        "Improvement",
        "paper Table 4",
        "paper Table 3",
        "Command: `morphogen experiment hopper",
    ] {
        assert!(md.contains(needle), "results.md lacks {needle:?}:\n{md}");
    }
    assert_picture(&out.join("fitness.png"));
    assert_picture(&out.join("training.png"));

    // `final` again with the same settings: every job is reused and the numbers agree
    let run = out.join("blind");
    let untouched = snapshot(&run);
    let finals = out.join("blind-final");
    let before = json(&finals.join("final.json"));
    let stdout = ok(&morphogen(&[
        "final",
        s(&run),
        "--out",
        s(&finals),
        "--top",
        "1",
        "--seeds",
        "2",
        "--steps",
        "2048",
        "--eval-episodes",
        "2",
        "--no-seeds",
        "-q",
    ]));
    assert!(stdout.contains("final.json"), "{stdout}");
    let after = json(&finals.join("final.json"));
    let d0 = &before["designs"][0];
    let d1 = &after["designs"][0];
    assert_eq!(d0["distance_mean"], d1["distance_mean"]);
    assert_eq!(d0["return_mean"], d1["return_mean"]);
    assert!(
        d1["runs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r["reused"] == true)
    );

    // report (by default beside the run, reading the final evaluation beside it): plots,
    // pictures, report.md with the final table
    let stdout = ok(&morphogen(&["report", s(&run)]));
    assert!(stdout.contains("report.md"), "{stdout}");
    let rep = out.join("blind-report");
    for f in [
        "fitness.png",
        "diversity.png",
        "design_top1.png",
        "design_seed.png",
        "training_fc.png",
    ] {
        assert_picture(&rep.join(f));
    }
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    for needle in [
        "## Best designs",
        "score: distance m (FC)",
        "view.html",
        "paper Table 4",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    // every picture report.md links exists
    for link in md.split("](").skip(1) {
        let target = link.split(')').next().unwrap();
        assert!(
            rep.join(target).exists(),
            "report.md links a missing {target}"
        );
    }

    // view of the run: lineage, designs and a rollout of the best design, in Chromium
    let page = w.join("run.html");
    let stdout = ok(&morphogen(&[
        "view",
        s(&run),
        "-o",
        s(&page),
        "--rollout-steps",
        "200",
    ]));
    assert!(
        stdout.contains("a rollout") && stdout.contains("lineage"),
        "{stdout}"
    );
    if let Some(chrome) = testkit::chromium() {
        let loaded = browser::load(&chrome, &page, &w, "run");
        browser::assert_viewer_ok(&loaded, "run page");
        let pose: usize = browser::body_attr(&loaded.dom, "data-pose")
            .and_then(|p| p.parse().ok())
            .unwrap();
        assert!(pose > 0, "the best design's rollout did not play");
    }

    // reading a run never changes it, and no tool may be pointed into it
    assert_eq!(
        snapshot(&run),
        untouched,
        "final/report/view changed the run directory"
    );
    let inside = run.join("report");
    for cmd in [
        vec!["report", s(&run), "--out", s(&inside)],
        vec!["final", s(&run), "--out", s(&inside), "--seeds", "1"],
        vec!["view", s(&run), "-o", s(&run.join("view.html"))],
    ] {
        let err = fails(&morphogen(&cmd));
        assert!(err.contains("inside the run directory"), "{cmd:?}: {err}");
    }
    assert_eq!(snapshot(&run), untouched);
}

#[test]
fn bad_inputs_fail_before_any_work() {
    let w = work("bad");
    assert!(fails(&morphogen(&["final", s(&w)])).contains("not a run directory"));
    assert!(fails(&morphogen(&["report", s(&w.join("missing"))])).contains("not a directory"));
    // the llm operator without a model: named, before any evolution
    let exp = w.join("exp");
    let args = |ops: &'static str| ["experiment", "hopper", "--operators", ops, "--out"];
    let mut a = args("builtin,llm").to_vec();
    a.push(s(&exp));
    let err = fails(&morphogen(&a));
    assert!(err.contains("operator llm"), "{err}");
    assert!(
        !exp.join("builtin").exists(),
        "work started before the error"
    );
    let mut a = args("blind,blind").to_vec();
    a.push(s(&exp));
    assert!(fails(&morphogen(&a)).contains("twice"));
    fails(&morphogen(&["experiment", "walrus", "--out", s(&exp)]));
}
