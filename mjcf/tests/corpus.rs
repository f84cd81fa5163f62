//! Every MJCF file of `tests/data/mjcf/` and `assets/` loads, except the ones listed in
//! `docs/mjcf.md` as needing unsupported features, which are rejected with the expected,
//! located error.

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
                for d in e.diagnostics() {
                    if d.line == 0 || d.file.is_empty() {
                        problems.push(format!("{name}: diagnostic without a location: {d}"));
                    }
                }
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
