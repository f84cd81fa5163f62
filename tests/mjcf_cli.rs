//! The `check`, `canon` and `tree` subcommands of the built binary, on the MJCF corpus
//! (`tests/data/mjcf/`) and the project's robot files (`assets/`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphogen"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "xml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Files rejected by design (see docs/mjcf.md): the global-coordinate originals, include
/// fragments naming missing textures, and the NGE files whose includes are not distributed.
fn rejected(p: &Path) -> bool {
    let s = p.to_string_lossy().replace('\\', "/");
    [
        "t2a/ant.xml",
        "t2a/gap.xml",
        "t2a/hopper.xml",
        "t2a/swimmer.xml",
        "t2a/materials.xml",
        "t2a/skybox.xml",
        "t2a/nge/",
    ]
    .iter()
    .any(|r| s.ends_with(r) || (r.ends_with('/') && s.contains(r)))
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn check_accepts_every_supported_file_and_assets() {
    let mut files: Vec<PathBuf> = xml_files(&root().join("tests/data/mjcf"))
        .into_iter()
        .filter(|p| !rejected(p))
        .collect();
    files.extend(xml_files(&root().join("assets")));
    assert!(files.len() >= 20);
    let out = bin().arg("check").args(&files).output().unwrap();
    let stdout = text(&out);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.lines().count(), files.len(), "{stdout}");
    assert!(stdout.lines().all(|l| l.starts_with("OK   ")), "{stdout}");
    let hopper = stdout
        .lines()
        .find(|l| l.contains("gymnasium/hopper.xml"))
        .unwrap();
    assert!(
        hopper.contains("4 bodies, 6 joints, 3 actuators, mass 15.8200 kg"),
        "{hopper}"
    );
}

#[test]
fn check_reports_located_errors_and_exits_1() {
    let bad = root().join("tests/data/mjcf/t2a/hopper.xml");
    let good = root().join("tests/data/mjcf/gymnasium/ant.xml");
    let out = bin().arg("check").arg(&good).arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(lines[0].starts_with("OK   "));
    assert!(lines[1].starts_with("FAIL "), "{stdout}");
    assert!(lines[1].contains("t2a/hopper.xml:2:"), "{stdout}");
    assert!(
        lines[1].contains("compiler: coordinate=\"global\" is not supported"),
        "{stdout}"
    );
}

#[test]
fn check_json_is_one_object_per_file() {
    let dir = std::env::temp_dir().join(format!("morphogen_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.xml");
    std::fs::write(
        &broken,
        "<mujoco>\n  <worldbody>\n    <body name=\"torso\">\n      <geom type=\"capsule\" size=\"-1 0.2\"/>\n    </body>\n  </worldbody>\n</mujoco>\n",
    )
    .unwrap();
    let good = root().join("tests/data/mjcf/gymnasium/hopper.xml");
    let out = bin()
        .args(["check", "--json"])
        .arg(&good)
        .arg(&broken)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out);
    let v: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(v.len(), 2);
    assert_eq!(v[0]["ok"], true);
    assert_eq!(v[0]["nq"], 6);
    assert_eq!(v[0]["actuators"], 3);
    let m = mjcf::parse_file(&good).unwrap();
    assert_eq!(v[0]["hash"], mjcf::canonical_hash(&m));
    assert_eq!(v[1]["ok"], false);
    let e = &v[1]["errors"][0];
    assert_eq!(e["line"], 4);
    // The attribute, not just the element.
    assert_eq!(e["column"], 28);
    assert_eq!(e["path"], "worldbody/body[torso]/geom[0]");
    assert!(
        e["message"]
            .as_str()
            .unwrap()
            .contains("size[0] of a capsule geom must be positive")
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn check_accepts_passive_joints_and_design_applies_the_motor_rule_with_its_line() {
    let dir = std::env::temp_dir().join(format!("morphogen_cli_val_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("nomotor.xml");
    let xml = "<mujoco><worldbody><body name=\"a\"><joint name=\"root\" type=\"free\"/><geom size=\"0.1\"/>\
         <body name=\"b\" pos=\"0.2 0 0\"><joint name=\"elbow\"/><geom size=\"0.1\"/></body></body></worldbody></mujoco>";
    std::fs::write(&f, xml).unwrap();
    let elbow = xml.find("<joint name=\"elbow\"").unwrap() + 1;
    for args in [&["check"][..], &["check", "--no-validate"]] {
        let out = bin().args(args).arg(&f).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", text(&out));
    }
    let out = bin()
        .args(["check", "--design", "hopper"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out);
    let want = format!(
        "FAIL {}:1:{elbow}: worldbody/body[a]/body[b]/joint[elbow]: joint 'elbow' has no motor",
        f.display()
    );
    assert!(stdout.starts_with(&want), "{stdout}\nexpected {want}");
    let out = bin()
        .args(["check", "--design", "hopper", "--json"])
        .arg(&f)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let e = &v["errors"][0];
    assert_eq!(
        (e["line"].as_u64(), e["column"].as_u64()),
        (Some(1), Some(elbow as u64)),
        "{v}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn passive_joint_models_load_canonicalise_and_only_the_design_check_refuses_them() {
    let data = root().join("tests/data/mjcf");
    let files = [
        ("gymnasium/inverted_pendulum.xml", 18, 5, "hinge"),
        ("gymnasium/inverted_double_pendulum.xml", 34, 9, "hinge"),
        ("dm_control/cartpole.xml", 28, 9, "hinge_1"),
    ];
    for (rel, line, column, joint) in files {
        let f = data.join(rel);
        let out = bin().arg("check").arg(&f).output().unwrap();
        assert!(out.status.success(), "{rel}: {}", text(&out));
        let out = bin().arg("canon").arg(&f).output().unwrap();
        assert!(out.status.success(), "{rel}");
        let again = mjcf::parse_str(&text(&out), f.parent().unwrap(), "<canon>").unwrap();
        assert_eq!(again, mjcf::parse_file(&f).unwrap(), "{rel}");
        let out = bin()
            .args(["check", "--design", "hopper"])
            .arg(&f)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{rel}");
        let want = format!("{}:{line}:{column}: ", f.display());
        let stdout = text(&out);
        assert!(
            stdout.starts_with(&format!("FAIL {want}"))
                && stdout.contains(&format!("joint '{joint}' has no motor")),
            "{stdout}\nexpected FAIL {want}…"
        );
    }
}

#[test]
fn check_design_accepts_a_seed_and_names_the_file_for_whole_design_refusals() {
    let seed = root().join("assets/seeds/hopper/gym_hopper.xml");
    let out = bin()
        .args(["check", "--design", "hopper"])
        .arg(&seed)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    // every hinge has a motor, but the ant is no hopper: the task refuses its free root
    let ant = root().join("tests/data/mjcf/gymnasium/ant.xml");
    let out = bin()
        .args(["check", "--design", "hopper"])
        .arg(&ant)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out);
    assert!(
        stdout.starts_with(&format!(
            "FAIL {}: not a valid hopper design: ",
            ant.display()
        )),
        "{stdout}"
    );
}

#[test]
fn canon_and_tree_print_what_the_library_computes() {
    for rel in [
        "gymnasium/half_cheetah.xml",
        "t2a/local_mj3/gap.xml",
        "features/defaults.xml",
    ] {
        let f = root().join("tests/data/mjcf").join(rel);
        let m = mjcf::parse_file(&f).unwrap();
        let out = bin().arg("canon").arg(&f).output().unwrap();
        assert!(out.status.success());
        assert_eq!(text(&out), mjcf::write(&m), "{rel}");
        let out = bin().arg("tree").arg(&f).output().unwrap();
        assert!(out.status.success());
        assert_eq!(text(&out), mjcf::structure_tree(&m), "{rel}");
        let out = bin().args(["tree", "--json"]).arg(&f).output().unwrap();
        let tree: mjcf::KinematicTree = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(tree, mjcf::KinematicTree::new(&m));
    }
    let out = bin()
        .arg("canon")
        .arg(root().join("tests/data/mjcf/t2a/swimmer.xml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("coordinate=\"global\""));
}
