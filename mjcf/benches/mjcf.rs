//! Speed of the MJCF pipeline on real robot files: parse, canonical write, recompile (write +
//! parse + validate, as evolution does after every edit).
//! `cargo bench -p morphogen-mjcf --bench mjcf`.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/mjcf")
        .join(rel)
}

fn bench(c: &mut Criterion) {
    for rel in [
        "gymnasium/hopper.xml",
        "gymnasium/ant.xml",
        "gymnasium/half_cheetah.xml",
    ] {
        let path = data(rel);
        let text = std::fs::read_to_string(&path).unwrap();
        let dir = path.parent().unwrap().to_path_buf();
        let model = mjcf::parse_str(&text, &dir, rel).unwrap();
        c.bench_function(&format!("parse {rel}"), |b| {
            b.iter(|| mjcf::parse_str(std::hint::black_box(&text), &dir, rel).unwrap())
        });
        c.bench_function(&format!("write {rel}"), |b| {
            b.iter(|| mjcf::write(std::hint::black_box(&model)))
        });
        c.bench_function(&format!("recompile {rel}"), |b| {
            b.iter(|| std::hint::black_box(&model).recompile().unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
