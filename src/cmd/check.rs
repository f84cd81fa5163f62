//! `morphogen check FILE...`: loads and validates MJCF files, one line per file (OK with a
//! summary, or the located error); exit status 1 if any file failed.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `morphogen check`.
#[derive(clap::Args)]
pub struct Args {
    /// MJCF files to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print one JSON object per file instead of text.
    #[arg(long)]
    pub json: bool,
    /// Only load the files; skip the validation evolution relies on (every hinge/slide joint
    /// below the root driven by a motor, unique names, positive sizes, no NaN).
    #[arg(long)]
    pub no_validate: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    let mut failed = 0;
    for file in &args.files {
        let label = file.display().to_string();
        let result = mjcf::parse_file(file).and_then(|m| {
            if !args.no_validate {
                mjcf::validate(&m, &mjcf::ValidateOptions::default())?;
            }
            Ok(m)
        });
        match result {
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
                    let errors: Vec<serde_json::Value> = match &e {
                        mjcf::MjcfError::Io { .. } => vec![serde_json::json!({
                            "file": label, "line": 0, "column": 0, "path": "", "message": e.to_string(),
                        })],
                        mjcf::MjcfError::Invalid(list) => list
                            .iter()
                            .map(|d| {
                                let file = if d.file.is_empty() {
                                    label.clone()
                                } else {
                                    d.file.clone()
                                };
                                serde_json::json!({
                                    "file": file, "line": d.line, "column": d.column,
                                    "path": d.path, "message": d.message,
                                })
                            })
                            .collect(),
                    };
                    let v = serde_json::json!({ "file": label, "ok": false, "errors": errors });
                    writeln!(out, "{v}")?;
                } else {
                    // One line per file: the problems joined; validation problems (which have
                    // no source position) are prefixed with the file.
                    let text = match &e {
                        mjcf::MjcfError::Invalid(list) => list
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
                        other => other.to_string(),
                    };
                    writeln!(out, "FAIL {text}")?;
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
