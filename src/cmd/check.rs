//! `morphogen check FILE...`: loads and validates MJCF files, one line per file (OK with a
//! summary, or the located error); exit status 1 if any file failed. With `--design TASK` the
//! files are also checked as evolvable designs of that task.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use evolution::bounds::DesignBounds;
use evolution::config::ValidationConfig;
use evolution::mjcf_validator::MjcfValidator;
use evolution::validate::Validator as _;
use physics::Backend;
use tasks::{BuiltinTask, TaskId, TaskKind};

/// Arguments of `morphogen check`.
#[derive(clap::Args)]
pub struct Args {
    /// MJCF files to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print one JSON object per file instead of text.
    #[arg(long)]
    pub json: bool,
    /// Only load the files; skip validation (unique names, positive sizes, no NaN, moving
    /// bodies with mass).
    #[arg(long, conflicts_with = "design")]
    pub no_validate: bool,
    /// Also check each file as an evolvable design of this task, as evolution does: every
    /// hinge/slide joint below the root driven by a motor, the task's design bounds, the task
    /// accepts the robot, and a short stability rollout. Plain MJCF (passive joints included)
    /// passes without this flag.
    #[arg(long, value_name = "TASK")]
    pub design: Option<TaskKind>,
}

/// The design validator of `--design TASK`.
struct DesignCheck {
    task: TaskKind,
    validator: MjcfValidator,
}

/// Why a file failed.
enum Failure {
    /// The loader or the validator refused it (located diagnostics).
    Mjcf(mjcf::MjcfError),
    /// The design validator refused it (bounds, task, stability: whole-design properties).
    Design(String),
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let design = args.design.map(|task| DesignCheck {
        task,
        validator: MjcfValidator {
            tasks: Arc::new(BuiltinTask::new(task, Backend::Articulated)),
            bounds: DesignBounds::for_task(&TaskId::Builtin(task)),
            stability_steps: ValidationConfig::default().stability_steps,
        },
    });
    let mut out = std::io::stdout().lock();
    let mut failed = 0;
    for file in &args.files {
        let label = file.display().to_string();
        match check(file, &label, !args.no_validate, design.as_ref()) {
            Ok(m) => {
                let summary = Summary::of(&m);
                if args.json {
                    let v = serde_json::json!({
                        "file": label,
                        "ok": true,
                        "bodies": summary.bodies,
                        "joints": summary.joints,
                        "actuators": summary.actuators,
                        "mass": summary.mass,
                        "nq": m.nq,
                        "nv": m.nv,
                        "nu": m.nu,
                        "hash": mjcf::canonical_hash(&m),
                    });
                    writeln!(out, "{v}")?;
                } else {
                    writeln!(
                        out,
                        "OK   {label}: {} bodies, {} joints, {} actuators, mass {:.4} kg (nq {}, nv {})",
                        summary.bodies, summary.joints, summary.actuators, summary.mass, m.nq, m.nv
                    )?;
                }
            }
            Err(e) => {
                failed += 1;
                if args.json {
                    let v = serde_json::json!({ "file": label, "ok": false, "errors": errors_json(&e, &label) });
                    writeln!(out, "{v}")?;
                } else {
                    writeln!(out, "FAIL {}", error_text(&e, &label))?;
                }
            }
        }
    }
    out.flush()?;
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Loads `file`, validates it (unless `validate` is false) and, with `design`, checks it as a
/// design: the design rules first (located), then the design validator on the file's text.
fn check(
    file: &Path,
    label: &str,
    validate: bool,
    design: Option<&DesignCheck>,
) -> Result<mjcf::Model, Failure> {
    let m = mjcf::parse_file(file).map_err(Failure::Mjcf)?;
    if !validate {
        return Ok(m);
    }
    let opts = if design.is_some() {
        mjcf::ValidateOptions::design()
    } else {
        mjcf::ValidateOptions::default()
    };
    mjcf::validate(&m, &opts).map_err(Failure::Mjcf)?;
    if let Some(d) = design {
        let text = std::fs::read_to_string(file).map_err(|source| {
            Failure::Mjcf(mjcf::MjcfError::Io {
                path: label.to_string(),
                source,
            })
        })?;
        // The validator reads designs as self-contained text labelled `<design>`: name the
        // file instead (the text is the file's, so lines and columns are the file's).
        d.validator.validate(&text).map_err(|e| {
            let reason = e.to_string().replace("<design>", label);
            Failure::Design(format!("not a valid {} design: {reason}", d.task))
        })?;
    }
    Ok(m)
}

/// One line: the problems joined by `; `.
fn error_text(e: &Failure, label: &str) -> String {
    match e {
        Failure::Mjcf(mjcf::MjcfError::Invalid(list)) => list
            .iter()
            .map(|d| {
                if d.file.is_empty() {
                    format!("{label}: {d}")
                } else {
                    d.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("; "),
        Failure::Mjcf(other) => other.to_string(),
        Failure::Design(reason) => format!("{label}: {reason}"),
    }
}

/// The problems as JSON objects (file, line, column, path, message).
fn errors_json(e: &Failure, label: &str) -> Vec<serde_json::Value> {
    let whole = |message: String| {
        vec![serde_json::json!({
            "file": label, "line": 0, "column": 0, "path": "", "message": message,
        })]
    };
    match e {
        Failure::Mjcf(mjcf::MjcfError::Invalid(list)) => list
            .iter()
            .map(|d| {
                let file = if d.file.is_empty() { label } else { &d.file };
                serde_json::json!({
                    "file": file, "line": d.line, "column": d.column,
                    "path": d.path, "message": d.message,
                })
            })
            .collect(),
        Failure::Mjcf(other) => whole(other.to_string()),
        Failure::Design(reason) => whole(reason.clone()),
    }
}

struct Summary {
    bodies: usize,
    joints: usize,
    actuators: usize,
    mass: f64,
}

impl Summary {
    fn of(m: &mjcf::Model) -> Self {
        Summary {
            bodies: m.nbody() - 1,
            joints: m.joints.len(),
            actuators: m.actuators.len(),
            mass: m.total_mass(),
        }
    }
}
