//! Every MJCF file of `tests/data/mjcf/` and `assets/` loads, except the ones listed in
//! `docs/mjcf.md` as needing unsupported features, which are rejected with the expected,
//! located error. Every loaded file passes validation; the design rules refuse exactly the
//! files with passive joints, each refusal located (file, line, column).

mod common;

use common::*;

#[test]
fn corpus_loads_or_is_rejected_as_documented() {
    let files = corpus();
    assert!(
        files.len() >= 20,
        "corpus not found at {}",
        data().display()
    );
    let mut problems = Vec::new();
    let mut loaded = 0;
    for f in &files {
        let name = rel(f);
        match (mjcf::parse_file(f), expected_rejection(f)) {
            (Ok(_), None) => loaded += 1,
            (Ok(_), Some(msg)) => {
                problems.push(format!("{name}: loaded, expected an error with '{msg}'"))
            }
            (Err(e), None) => problems.push(format!("{name}: {e}")),
            (Err(e), Some(msg)) => {
                let text = e.to_string();
                if !text.contains(msg) {
                    problems.push(format!("{name}: error does not mention '{msg}':\n{text}"));
                }
                problems.extend(unlocated(&name, &e));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(loaded >= 10, "only {loaded} files loaded");
}

#[test]
fn loadable_corpus_passes_validation() {
    let mut problems = Vec::new();
    for f in loadable() {
        let m = mjcf::parse_file(&f).unwrap();
        if let Err(e) = mjcf::validate(&m, &mjcf::ValidateOptions::default()) {
            problems.push(format!("{}: {e}", rel(&f)));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// A problem for every diagnostic of `e` without file, line and column.
fn unlocated(name: &str, e: &mjcf::MjcfError) -> Vec<String> {
    if e.diagnostics().is_empty() {
        return vec![format!("{name}: error without diagnostics: {e}")];
    }
    e.diagnostics()
        .iter()
        .filter(|d| d.file.is_empty() || d.line == 0 || d.column == 0)
        .map(|d| format!("{name}: diagnostic without a location: {d}"))
        .collect()
}

#[test]
fn design_rules_refuse_exactly_the_passive_joints_with_their_lines() {
    let mut problems = Vec::new();
    let mut refused = 0;
    for f in loadable() {
        let name = rel(&f);
        let m = mjcf::parse_file(&f).unwrap();
        let passive = PASSIVE.iter().find(|(p, _)| *p == name).map(|(_, j)| *j);
        match (
            mjcf::validate(&m, &mjcf::ValidateOptions::design()),
            passive,
        ) {
            (Ok(()), None) => {}
            (Ok(()), Some(_)) => problems.push(format!("{name}: passive joints accepted")),
            (Err(e), None) => problems.push(format!("{name}: {e}")),
            (Err(e), Some(joints)) => {
                refused += 1;
                problems.extend(unlocated(&name, &e));
                let got: Vec<&str> = e.diagnostics().iter().map(|d| d.message.as_str()).collect();
                let want: Vec<String> = joints
                    .iter()
                    .map(|j| {
                        format!(
                            "joint '{j}' has no motor (every hinge/slide below the root needs one)"
                        )
                    })
                    .collect();
                if got != want {
                    problems.push(format!("{name}: {got:?}, expected {want:?}"));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!(refused, PASSIVE.len());
}

#[test]
fn passive_joint_refusal_points_at_the_joint_element() {
    let m = mjcf::parse_file(data().join("gymnasium/inverted_pendulum.xml")).unwrap();
    let e = mjcf::validate(&m, &mjcf::ValidateOptions::design()).unwrap_err();
    let d = &e.diagnostics()[0];
    // line 18: `\t\t\t\t<joint axis="0 1 0" name="hinge" .../>`, the start tag after four tabs
    assert_eq!((d.line, d.column), (18, 5), "{d}");
    assert!(d.file.ends_with("gymnasium/inverted_pendulum.xml"), "{d}");
    assert_eq!(d.path, "worldbody/body[cart]/body[pole]/joint[hinge]");
    // an edit that renames the joint makes the location stale: it is dropped, not misplaced
    let mut edited = m.clone();
    edited.joints[1].name = "renamed".into();
    let e = mjcf::validate(&edited, &mjcf::ValidateOptions::design()).unwrap_err();
    assert_eq!(e.diagnostics()[0].line, 0, "{e}");
}

#[test]
fn gap_height_field_is_loaded_from_png() {
    let m = mjcf::parse_file(data().join("t2a/local_mj3/gap.xml")).unwrap();
    assert_eq!(m.hfields.len(), 1);
    let h = &m.hfields[0];
    assert_eq!((h.nrow, h.ncol), (369, 496));
    assert_eq!(h.size, [32.0, 32.0, 2.0, 0.1]);
    assert_eq!(h.data.len(), 369 * 496);
    let (lo, hi) = h
        .data
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert_eq!((lo, hi), (0.0, 1.0));
    let floor = &m.geoms[m.geom_id("floor1").unwrap()];
    assert_eq!(floor.kind, mjcf::GeomKind::HField);
    assert_eq!(floor.hfield, Some(0));
    assert_eq!(floor.size, [32.0, 32.0, 0.25 * 2.0 + 0.5 * 0.1]);
}
