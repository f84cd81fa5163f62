//! Outside programs for the tests, in one place: where to find them and what happens when they
//! are missing.
//!
//! A test that needs a real outside program (MuJoCo through a Python interpreter, a llama.cpp
//! server, headless Chromium, a Slurm cluster, ...) asks for it here. When it is found the test
//! gets its path. When it is missing the test is skipped — it prints one line on standard
//! error, written past the test harness's output capture so that it shows in a plain
//! `cargo test`,
//!
//! ```text
//! SKIPPED: real MuJoCo: MORPHOGEN_PYTHON is unset (pip install -r .ci/requirements.txt (mujoco==4.0.1), then set MORPHOGEN_PYTHON to that python)
//! ```
//!
//! and returns — except under CI (`CI` set to anything but empty, `0` or `false`), where a
//! missing program fails the test: CI installs everything, so a skip there is a bug.
//!
//! ```no_run
//! #[test]
//! fn viewer_loads() {
//!     let Some(browser) = testkit::chromium() else { return };
//!     // ... run `browser` ...
//! }
//! ```
//!
//! For a program without its own finder here, look it up and pass the outcome to [`require`]:
//!
//! ```no_run
//! let Some(gdb) = testkit::require(testkit::program("gdb"), "gdb", "apt-get install gdb") else {
//!     return;
//! };
//! ```
//!
//! The command-line tests also share [`scratch_dir`], [`succeeded`] and [`count_xml`].
//!
//! The variables read here: `CI`, `MORPHOGEN_PYTHON` (a Python with the packages a test needs),
//! `MORPHOGEN_SMOLLM2_GGUF`, `MORPHOGEN_CHROMIUM` (the browser; `none` hides it),
//! `MORPHOGEN_SLURM` (set by `tests/slurm/setup.sh` when its cluster is up), `PATH`.

mod cli;

pub use cli::{count_xml, scratch_dir, succeeded};

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;

/// Whether the tests run under CI: `CI` is set to anything but empty, `0` or `false`.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

/// The outcome of looking for something a test needs: `Ok` is what was found, `Err` why it is
/// missing. Under CI a missing one panics (the test fails); elsewhere one line
/// `SKIPPED: <what>: <why> (<how>)` goes to standard error and the result is `None`.
///
/// `what` names the program as a user knows it ("real MuJoCo", "headless Chromium"); `how`
/// says how to provide it.
pub fn require<T>(found: Result<T, String>, what: &str, how: &str) -> Option<T> {
    match found {
        Ok(v) => Some(v),
        Err(why) if in_ci() => panic!("{what} is required under CI: {why} ({how})"),
        Err(why) => {
            // `eprintln!` would be captured by the test harness and shown only on failure.
            let line = format!("SKIPPED: {what}: {why} ({how})\n");
            let _ = std::io::stderr().lock().write_all(line.as_bytes());
            None
        }
    }
}

/// How to provide MuJoCo (the text of the SKIPPED line).
pub const HOW_MUJOCO: &str =
    "pip install -r .ci/requirements.txt (mujoco==4.0.1), then set MORPHOGEN_PYTHON to that python";
/// How to provide the llama.cpp server and its test models.
pub const HOW_LLAMA_CPP: &str = "eval \"$(bash tests/llm/setup.sh)\"";
/// How to provide headless Chromium.
pub const HOW_CHROMIUM: &str = "apt-get install chromium, or set MORPHOGEN_CHROMIUM to the browser";

/// `MORPHOGEN_PYTHON` when it can import `mujoco` (real MuJoCo for the cross-checks).
pub fn python_with_mujoco() -> Option<PathBuf> {
    require(python_with(&["mujoco", "numpy"]), "real MuJoCo", HOW_MUJOCO)
}

/// `MORPHOGEN_PYTHON` when it can import `xllamacpp` and `gguf` (a real llama.cpp server and
/// the random-weights model writer, as `tests/llm/setup.sh` installs them).
pub fn python_with_llama_cpp() -> Option<PathBuf> {
    require(
        python_with(&["xllamacpp", "gguf"]),
        "llama.cpp server",
        HOW_LLAMA_CPP,
    )
}

/// The SmolLM2-135M GGUF that `tests/llm/setup.sh` fetches: `MORPHOGEN_SMOLLM2_GGUF`, else
/// `models/SmolLM2-135M-Instruct.Q4_1.gguf` in the venv of `python` (where the script puts it).
pub fn smollm2_gguf(python: &Path) -> Option<PathBuf> {
    let path = match std::env::var_os("MORPHOGEN_SMOLLM2_GGUF").filter(|v| !v.is_empty()) {
        Some(p) => Ok(PathBuf::from(p)),
        None => python
            .parent()
            .and_then(Path::parent)
            .map(|venv| venv.join("models/SmolLM2-135M-Instruct.Q4_1.gguf"))
            .ok_or_else(|| format!("{} is not in a venv", python.display())),
    };
    let found = path.and_then(|p| {
        if p.is_file() {
            Ok(p)
        } else {
            Err(format!("no file {}", p.display()))
        }
    });
    require(found, "SmolLM2-135M", HOW_LLAMA_CPP)
}

/// How to provide the one-node Slurm cluster.
pub const HOW_SLURM: &str = "eval \"$(bash tests/slurm/setup.sh)\" starts one";

/// Whether the Slurm cluster of `tests/slurm/setup.sh` is up: `MORPHOGEN_SLURM` is set and
/// `sinfo` answers. `Some(())` when it is, else the SKIPPED line (or, under CI, a failure).
pub fn slurm() -> Option<()> {
    let found = if std::env::var_os("MORPHOGEN_SLURM").is_none_or(|v| v.is_empty()) {
        Err("MORPHOGEN_SLURM is unset".to_string())
    } else {
        match Command::new("sinfo")
            .arg("-h")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
        {
            Ok(s) if s.success() => Ok(()),
            Ok(s) => Err(format!("`sinfo -h` failed ({s})")),
            Err(e) => Err(format!("`sinfo` cannot be run: {e}")),
        }
    };
    require(found, "Slurm cluster", HOW_SLURM)
}

/// Headless Chromium: `MORPHOGEN_CHROMIUM` if set (`none` = no browser), else `chromium` or
/// `chromium-browser` on `PATH`.
pub fn chromium() -> Option<PathBuf> {
    let found = match std::env::var_os("MORPHOGEN_CHROMIUM").filter(|v| !v.is_empty()) {
        Some(v) if v == "none" => Err("MORPHOGEN_CHROMIUM=none".to_string()),
        Some(v) => executable(Path::new(&v))
            .then(|| PathBuf::from(&v))
            .ok_or_else(|| format!("MORPHOGEN_CHROMIUM={} is not an executable", v.display())),
        None => program("chromium").or_else(|_| program("chromium-browser")),
    };
    require(found, "headless Chromium", HOW_CHROMIUM)
}

/// The program `name` on `PATH`, or why not.
pub fn program(name: &str) -> Result<PathBuf, String> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| executable(p))
        .ok_or_else(|| format!("no `{name}` on PATH"))
}

/// The interpreter named by `MORPHOGEN_PYTHON` when it imports every module in `modules`, or
/// why not. The import check runs once per process and module list.
pub fn python_with(modules: &[&str]) -> Result<PathBuf, String> {
    /// An interpreter, an import script and whether it ran.
    type Checked = (PathBuf, String, Result<(), String>);
    static CHECKED: Mutex<Vec<Checked>> = Mutex::new(Vec::new());
    let python = std::env::var_os("MORPHOGEN_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .ok_or_else(|| "MORPHOGEN_PYTHON is unset".to_string())?;
    let script = format!("import {}", modules.join(", "));
    let mut checked = CHECKED.lock().unwrap_or_else(|e| e.into_inner());
    let known = checked
        .iter()
        .find(|(p, s, _)| *p == python && *s == script)
        .map(|(_, _, r)| r.clone());
    let outcome = match known {
        Some(r) => r,
        None => {
            let r = imports(&python, &script);
            checked.push((python.clone(), script, r.clone()));
            r
        }
    };
    outcome.map(|()| python)
}

/// Runs `python -c script` and reports a failure with the interpreter's last stderr line.
fn imports(python: &Path, script: &str) -> Result<(), String> {
    let shown = python.display();
    let out = Command::new(python)
        .args(["-c", script])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("MORPHOGEN_PYTHON={shown} cannot be run: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.lines().last().unwrap_or("").trim();
    Err(format!(
        "MORPHOGEN_PYTHON={shown} cannot `{script}`: {last}"
    ))
}

fn executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        p.metadata()
            .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn found_things_pass_through() {
        assert_eq!(require(Ok::<_, String>(7), "x", "y"), Some(7));
    }

    #[test]
    fn a_program_on_path_is_found_and_a_missing_one_says_so() {
        // `sh` is on PATH wherever the tests run (cargo needs a shell for build scripts).
        let sh = program("sh").unwrap();
        assert!(sh.is_absolute() && executable(&sh), "{}", sh.display());
        let err = program("morphogen-no-such-program").unwrap_err();
        assert_eq!(err, "no `morphogen-no-such-program` on PATH");
    }

    /// Does something only when started by the test below (in a child process, so that `CI`
    /// can be set for it alone).
    #[test]
    fn skip_probe() {
        if std::env::var_os("TESTKIT_SKIP_PROBE").is_some() {
            let r: Option<()> = require(Err("it is missing".into()), "the probe", "set nothing");
            assert!(r.is_none());
        }
    }

    #[test]
    fn a_missing_program_skips_with_one_line_outside_ci_and_fails_under_ci() {
        let run = |ci: Option<&str>| {
            let mut c = Command::new(std::env::current_exe().unwrap());
            c.args(["--exact", "tests::skip_probe", "--test-threads=1"])
                .env("TESTKIT_SKIP_PROBE", "1");
            match ci {
                Some(v) => c.env("CI", v),
                None => c.env_remove("CI"),
            };
            c.output().unwrap()
        };
        let skip_line = "SKIPPED: the probe: it is missing (set nothing)";
        for ci in [None, Some(""), Some("0"), Some("false")] {
            let out = run(ci);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "CI={ci:?}: {stderr}");
            let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("SKIPPED")).collect();
            assert_eq!(lines, [skip_line], "CI={ci:?}");
        }
        for ci in ["1", "true"] {
            let out = run(Some(ci));
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(!out.status.success(), "CI={ci}: the probe passed");
            assert!(
                stdout.contains("the probe is required under CI: it is missing (set nothing)"),
                "CI={ci}: {stdout}"
            );
            assert!(!String::from_utf8_lossy(&out.stderr).contains("SKIPPED"));
        }
    }

    #[test]
    fn a_python_that_cannot_be_run_is_reported_with_its_path() {
        let err = imports(Path::new("/nonexistent/python"), "import sys").unwrap_err();
        assert!(
            err.starts_with("MORPHOGEN_PYTHON=/nonexistent/python cannot be run:"),
            "{err}"
        );
    }
}
