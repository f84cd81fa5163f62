//! The loader never panics or hangs on damaged input: thousands of mutated and truncated versions
//! of real files (truncations, deleted/duplicated spans, random characters, hostile numbers,
//! inserted elements and attributes). Whatever is accepted must also survive the rest of the
//! pipeline: validation, the tree view, and an exact write → parse round trip.

mod common;

use std::path::PathBuf;

use proptest::prelude::*;

struct Seed {
    text: String,
    dir: PathBuf,
}

fn seeds() -> &'static [Seed] {
    static SEEDS: std::sync::OnceLock<Vec<Seed>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut v: Vec<Seed> = common::corpus()
            .into_iter()
            // The big height field makes a case slow without adding coverage: the small ones in
            // features/terrain.xml exercise the same code.
            .filter(|p| !p.ends_with("local_mj3/gap.xml") && !p.ends_with("robots/gap.xml"))
            .map(|p| Seed {
                text: std::fs::read_to_string(&p).unwrap(),
                dir: p.parent().unwrap().to_path_buf(),
            })
            .collect();
        v.sort_by(|a, b| a.text.cmp(&b.text));
        v
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Truncate(usize),
    Delete(usize, usize),
    Duplicate(usize, usize),
    Insert(usize, String),
    ReplaceNumber(usize, String),
}

const HOSTILE_NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    "-1",
    "1e999",
    "",
    "1 2 3 4 5 6 7",
    "0.0.0",
    "--1",
    "+",
    "1e",
    "0x10",
    "99999999999999999999",
];

const SNIPPETS: &[&str] = &[
    "<",
    ">",
    "/>",
    "\"",
    "'",
    "=",
    " ",
    "&",
    "&amp;",
    "&#0;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<body>",
    "</body>",
    "<body name=\"x\">",
    "<geom/>",
    "<joint/>",
    "<freejoint/>",
    "<include file=\"missing.xml\"/>",
    "<include file=\"fuzz.xml\"/>",
    "<default class=\"c\">",
    "</default>",
    "<inertial pos=\"0 0 0\" mass=\"-1\"/>",
    " class=\"nope\"",
    " childclass=\"main\"",
    " type=\"hinge\"",
    " type=\"free\"",
    " type=\"mesh\"",
    " fromto=\"0 0 0 0 0 0\"",
    " size=\"0\"",
    " quat=\"0 0 0 0\"",
    " euler=\"1 2\"",
    " range=\"1 -1\"",
    " limited=\"maybe\"",
    " joint=\"\"",
    " name=\"torso\"",
    "<motor joint=\"nope\"/>",
    "<position joint=\"x\"/>",
    "<tendon/>",
    "\u{0}",
    "é",
    "<?xml version=\"1.0\"?>",
    "<!DOCTYPE x>",
    "<mujoco>",
    "</mujoco>",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 0usize..200).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), 0usize..300).prop_map(|(a, n)| Mutation::Duplicate(a, n)),
        (any::<usize>(), prop::sample::select(SNIPPETS))
            .prop_map(|(a, s)| Mutation::Insert(a, s.to_string())),
        (any::<usize>(), prop::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(a, s)| Mutation::ReplaceNumber(a, s.to_string())),
        (any::<usize>(), "[ -~]{1,8}").prop_map(|(a, s)| Mutation::Insert(a, s)),
    ]
}

/// Nearest char boundary at or below `i % (len + 1)`.
fn at(text: &str, i: usize) -> usize {
    let mut i = i % (text.len() + 1);
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &mut String, m: &Mutation) {
    match m {
        Mutation::Truncate(i) => {
            let i = at(text, *i);
            text.truncate(i);
        }
        Mutation::Delete(i, n) => {
            let a = at(text, *i);
            let b = at(text, a + n);
            if b >= a {
                text.replace_range(a..b, "");
            }
        }
        Mutation::Duplicate(i, n) => {
            let a = at(text, *i);
            let b = at(text, a + n).max(a);
            let span = text[a..b].to_string();
            text.insert_str(b, &span);
        }
        Mutation::Insert(i, s) => {
            let a = at(text, *i);
            text.insert_str(a, s);
        }
        Mutation::ReplaceNumber(i, s) => {
            // Replace the number token that starts at or after position i.
            let a = at(text, *i);
            let Some(off) = text[a..].find(|c: char| c.is_ascii_digit()) else {
                return;
            };
            let start = a + off;
            let len = text[start..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                .unwrap_or(text.len() - start);
            text.replace_range(start..start + len, s);
        }
    }
}

fn check(text: &str, seed: &Seed) -> Result<(), TestCaseError> {
    let Ok(m) = mjcf::parse_str(text, &seed.dir, "fuzz.xml") else {
        // Rejections must be well-formed messages.
        let e = mjcf::parse_str(text, &seed.dir, "fuzz.xml").unwrap_err();
        prop_assert!(!e.to_string().is_empty());
        return Ok(());
    };
    let _ = mjcf::validate(&m, &mjcf::ValidateOptions::default());
    let tree = mjcf::KinematicTree::new(&m);
    prop_assert_eq!(tree.bodies.len(), m.nbody());
    let _ = mjcf::structure_tree(&m);
    let canon = mjcf::write(&m);
    let back = mjcf::parse_str(&canon, &seed.dir, "canon.xml");
    prop_assert!(
        back.is_ok(),
        "accepted input, rejected canonical output:\n{}\n{}",
        back.unwrap_err(),
        canon
    );
    let back = back.unwrap();
    prop_assert!(
        back == m,
        "round trip changed the model: {}\n{text}\n---\n{canon}",
        common::first_difference(&m, &back)
    );
    prop_assert_eq!(mjcf::write(&back), canon);
    Ok(())
}

/// Fixed seed (deterministic CI); `MJCF_FUZZ_SEED` and `MJCF_FUZZ_CASES` explore further.
fn config(cases: u32) -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("MJCF_FUZZ_CASES").map_or(cases, |c| c as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(env("MJCF_FUZZ_SEED").unwrap_or(20250101)),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn mutated_files_never_panic(seed in 0usize..1000, muts in prop::collection::vec(mutation(), 1..6)) {
        let s = &seeds()[seed % seeds().len()];
        let mut text = s.text.clone();
        for m in &muts {
            apply(&mut text, m);
        }
        check(&text, s)?;
    }
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn truncated_files_never_panic(seed in 0usize..1000, cut in any::<usize>()) {
        let s = &seeds()[seed % seeds().len()];
        let mut text = s.text.clone();
        apply(&mut text, &Mutation::Truncate(cut));
        check(&text, s)?;
    }
}

#[test]
fn deep_nesting_is_rejected_not_overflowed() {
    let open = "<body>".repeat(100_000);
    let text = format!("<mujoco><worldbody>{open}</worldbody></mujoco>");
    let err = mjcf::parse_str(&text, ".", "deep.xml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("nested more than"), "{err}");
    let ok_depth = 150;
    let text = format!(
        "<mujoco><worldbody>{}{}</worldbody></mujoco>",
        "<body><geom size=\"0.1\"/>".repeat(ok_depth),
        "</body>".repeat(ok_depth)
    );
    let m = mjcf::parse_str(&text, ".", "deep.xml").unwrap();
    assert_eq!(m.nbody(), ok_depth + 1);
    let tree = mjcf::KinematicTree::new(&m);
    assert_eq!(tree.max_depth(), ok_depth);
}
