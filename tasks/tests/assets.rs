//! Every robot file in `assets/` is valid for evolution (mjcf's validation with motor names
//! matching their joints, as in Transform2Act's files), round-trips through the canonical
//! writer, and is accepted by its task.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use physics::Backend;
use tasks::{TaskKind, TaskOptions};

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    out.sort();
    out
}

#[test]
fn every_asset_is_valid_and_runs_on_its_task() {
    let strict = mjcf::ValidateOptions {
        require_motors: true,
        require_motor_names_match: true,
    };
    let mut files = vec![];
    for kind in TaskKind::ALL {
        files.push((kind, assets().join(format!("robots/{kind}.xml"))));
        for f in xml_files(&assets().join(format!("seeds/{kind}"))) {
            files.push((kind, f));
        }
    }
    assert!(files.len() >= 4 + 4 * 3, "{} files", files.len());
    for (kind, path) in files {
        let model = mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        mjcf::validate(&model, &strict).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let again =
            mjcf::parse_str(&mjcf::write(&model), path.parent().unwrap(), "<canonical>").unwrap();
        assert_eq!(
            mjcf::canonical_hash(&again),
            mjcf::canonical_hash(&model),
            "{}",
            path.display()
        );
        tasks::make(
            kind,
            Arc::new(model),
            Backend::Articulated,
            &TaskOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}
