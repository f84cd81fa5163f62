//! Every line of `tests/data/ted/ted_vectors.txt` (unit-cost distances agreed on by the
//! reference implementations apted 1.0.3 and zss 1.2.0) through both of our algorithms.

use ted::{UnitCost, apted, parse_bracket, zhang_shasha};

fn vectors() -> Vec<(usize, String, String, f64)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/ted/ted_vectors.txt"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split('\t').collect();
        assert_eq!(
            fields.len(),
            3,
            "line {}: expected tree<TAB>tree<TAB>distance",
            i + 1
        );
        let d: f64 = fields[2]
            .parse()
            .unwrap_or_else(|e| panic!("line {}: {e}", i + 1));
        out.push((i + 1, fields[0].to_string(), fields[1].to_string(), d));
    }
    assert!(out.len() >= 400, "only {} vectors", out.len());
    out
}

#[test]
fn apted_matches_every_vector() {
    for (line, a, b, want) in vectors() {
        let (ta, tb) = (parse_bracket(&a).unwrap(), parse_bracket(&b).unwrap());
        let got = apted(&ta, &tb, &UnitCost).unwrap();
        assert_eq!(got, want, "line {line}: apted gives {got}, expected {want}");
    }
}

#[test]
fn zhang_shasha_matches_every_vector() {
    for (line, a, b, want) in vectors() {
        let (ta, tb) = (parse_bracket(&a).unwrap(), parse_bracket(&b).unwrap());
        let got = zhang_shasha(&ta, &tb, &UnitCost).unwrap();
        assert_eq!(
            got, want,
            "line {line}: zhang-shasha gives {got}, expected {want}"
        );
    }
}

#[test]
fn apted_is_symmetric_on_every_vector() {
    for (line, a, b, want) in vectors() {
        let (ta, tb) = (parse_bracket(&a).unwrap(), parse_bracket(&b).unwrap());
        let got = apted(&tb, &ta, &UnitCost).unwrap();
        assert_eq!(
            got, want,
            "line {line} reversed: apted gives {got}, expected {want}"
        );
    }
}
