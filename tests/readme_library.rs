//! The README's "Use as a library" example is the root crate's doc example (`src/lib.rs`),
//! which `cargo test --doc` compiles and runs: the two must stay the same program.

use std::path::Path;

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

/// The README's first ```rust block after the "Use as a library" heading.
fn readme_example() -> Vec<String> {
    let readme = read("README.md");
    let section = &readme[readme
        .find("## Use as a library")
        .expect("README has a \"Use as a library\" section")..];
    let start = section.find("```rust\n").expect("a ```rust block") + "```rust\n".len();
    let end = start + section[start..].find("```").expect("the block ends");
    section[start..end].lines().map(str::to_string).collect()
}

/// The crate doc's example without its hidden (`# `) lines.
fn doc_example() -> Vec<String> {
    let lib = read("src/lib.rs");
    let doc: Vec<&str> = lib
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| {
            l.strip_prefix("//! ")
                .unwrap_or(l.trim_start_matches("//!"))
        })
        .collect();
    let start = doc.iter().position(|l| *l == "```").expect("a doc example") + 1;
    let end = start
        + doc[start..]
            .iter()
            .position(|l| *l == "```")
            .expect("it ends");
    doc[start..end]
        .iter()
        .filter(|l| !(l.starts_with("# ") || **l == "#"))
        .map(|l| l.to_string())
        .collect()
}

#[test]
fn the_readme_library_example_is_the_crate_doc_example() {
    let (readme, doc) = (readme_example(), doc_example());
    assert!(readme.len() > 10, "{readme:?}");
    for (i, (r, d)) in readme.iter().zip(&doc).enumerate() {
        assert_eq!(r, d, "line {} differs", i + 1);
    }
    assert_eq!(readme.len(), doc.len(), "the examples differ in length");
}
