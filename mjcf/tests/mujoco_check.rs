//! Real MuJoCo (pip `mujoco==4.0.1`) loads every loadable corpus file and our canonical XML of
//! it, with the same nq, nv, nu, body masses, inertias and the rest (see
//! `tests/mujoco/check_models.py`). The interpreter is `MORPHOGEN_PYTHON`; without one that
//! imports `mujoco` the test is skipped (SKIPPED line), and fails under `CI=1`.

mod common;

use std::path::Path;
use std::process::Command;

use common::*;

/// Copies the height-field files a model names next to its canonical XML.
fn copy_hfield_files(m: &mjcf::Model, original: &Path, out_dir: &Path) {
    for h in &m.hfields {
        if let Some(f) = &h.file {
            let src = original.parent().unwrap().join(f);
            let dst = out_dir.join(f);
            std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
            std::fs::copy(&src, &dst).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
        }
    }
}

#[test]
fn mujoco_loads_originals_and_canonical_output_with_equal_quantities() {
    let Some(python) = testkit::python_with_mujoco() else {
        return;
    };
    let files = loadable();
    assert!(files.len() >= 10);
    let tmp = std::env::temp_dir().join(format!("morphogen_mujoco_check_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut manifest = Vec::new();
    for (i, f) in files.iter().enumerate() {
        let m = mjcf::parse_file(f).unwrap();
        let dir = tmp.join(format!("{i:03}"));
        std::fs::create_dir_all(&dir).unwrap();
        let canonical = dir.join("canonical.xml");
        std::fs::write(&canonical, mjcf::write(&m)).unwrap();
        copy_hfield_files(&m, f, &dir);
        let ours = dir.join("ours.json");
        std::fs::write(&ours, serde_json::to_string(&m).unwrap()).unwrap();
        manifest.push(serde_json::json!({
            "name": rel(f),
            "original": f.canonicalize().unwrap(),
            "canonical": canonical,
            "ours": ours,
        }));
    }
    let manifest_path = tmp.join("manifest.json");
    std::fs::write(
        &manifest_path,
        serde_json::to_string_pretty(&manifest).unwrap(),
    )
    .unwrap();
    let script = root().join("tests/mujoco/check_models.py");
    // MuJoCo writes MUJOCO_LOG.TXT (warnings) into the working directory: keep it in the
    // temporary directory.
    let out = Command::new(&python)
        .current_dir(&tmp)
        .arg(&script)
        .arg(&manifest_path)
        .output()
        .expect("run the Python interpreter");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "check_models.py failed:\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains(&format!("{0} of {0} files match", files.len())),
        "{stdout}"
    );
    std::fs::remove_dir_all(&tmp).ok();
}
