//! What `--resume` may change in a stored run's configuration, and the record of each change.
//!
//! A resumed run continues the stored configuration. Some settings say where the work runs,
//! not what the run is, and may follow a server or a machine that moved: the LLM's URL and
//! model, the number of evaluation workers, the executor and its options ([`RESUMABLE`]). A
//! requested value for any other setting must equal the stored one,
//! else the resume is refused with a message naming the flag and both values. Every accepted
//! change is a [`ConfigChange`]; [`crate::RunDir::record_config_changes`] writes the new
//! configuration and appends the changes to the run's `config_history.jsonl`.
//!
//! Settings are addressed by their dotted path in the configuration's JSON
//! (`llm.client.base_url`), so the rules need no code per field.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::config::EvolutionConfig;
use crate::error::{EvolutionError, Result};

/// Settings `--resume` may change (dotted paths into the configuration).
pub const RESUMABLE: &[&str] = &[
    "llm.client.base_url",
    "llm.client.model",
    "evaluation.workers",
    "evaluation.executor",
    "evaluation.executor_opts",
];

/// One setting a resume asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Requested {
    /// The flag it came from, for messages (`--llm-url`).
    pub flag: String,
    /// Dotted path into the configuration (`llm.client.base_url`).
    pub path: String,
    /// The value asked for.
    pub value: Value,
}

impl Requested {
    /// A request for `path` = `value`, from `flag`.
    pub fn new(flag: &str, path: &str, value: impl Serialize) -> Self {
        Self {
            flag: flag.to_string(),
            path: path.to_string(),
            value: serde_json::to_value(value).unwrap_or(Value::Null),
        }
    }
}

/// One accepted change, as recorded in `config_history.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigChange {
    /// Generations completed when the change was made.
    pub generation: u32,
    /// The flag that asked for it.
    pub flag: String,
    /// Dotted path of the setting.
    pub path: String,
    /// The value before.
    pub from: Value,
    /// The value after.
    pub to: Value,
}

fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |node, key| node.get(key))
}

fn lookup_mut<'a>(v: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    path.split('.').try_fold(v, |node, key| node.get_mut(key))
}

/// `stored` with the `requested` settings applied, and the changes made. A setting not in
/// `allowed` may only be requested with its stored value; a path the configuration does not
/// have is an error too.
pub fn apply(
    stored: &EvolutionConfig,
    requested: &[Requested],
    allowed: &[&str],
    generation: u32,
) -> Result<(EvolutionConfig, Vec<ConfigChange>)> {
    let refuse = |msg: String| EvolutionError::Config(msg);
    let mut json = serde_json::to_value(stored).map_err(|e| refuse(e.to_string()))?;
    let mut changes = Vec::new();
    for r in requested {
        let slot = lookup_mut(&mut json, &r.path)
            .ok_or_else(|| refuse(format!("{}: the configuration has no {}", r.flag, r.path)))?;
        if *slot == r.value {
            continue;
        }
        if !allowed.contains(&r.path.as_str()) {
            return Err(refuse(format!(
                "{} {} conflicts with the resumed run's {} = {}: --resume continues the stored \
                 configuration and may change only {} (drop the flag, or start a new run with \
                 --out)",
                r.flag,
                r.value,
                r.path,
                slot,
                allowed.join(", ")
            )));
        }
        changes.push(ConfigChange {
            generation,
            flag: r.flag.clone(),
            path: r.path.clone(),
            from: std::mem::replace(slot, r.value.clone()),
            to: r.value.clone(),
        });
    }
    let config: EvolutionConfig = serde_json::from_value(json)
        .map_err(|e| refuse(format!("the resumed configuration is invalid: {e}")))?;
    config.validate()?;
    Ok((config, changes))
}

/// Applies `requested` to the configuration stored in the run directory `dir` before it is
/// resumed: writes the changed `config.json`, appends the changes to the history (at the
/// checkpointed generation) and returns them. Nothing is written when nothing changes.
pub fn apply_to_run(dir: &std::path::Path, requested: &[Requested]) -> Result<Vec<ConfigChange>> {
    let run = crate::rundir::RunDir::existing(dir)?;
    let stored = run.read_config()?;
    let generation = run.load_state()?.map_or(0, |s| s.generation);
    let (config, changes) = apply(&stored, requested, RESUMABLE, generation)?;
    run.record_config_changes(&config, &changes)?;
    Ok(changes)
}

/// The stored value at `path`, for messages and tests.
pub fn value_at(config: &EvolutionConfig, path: &str) -> Option<Value> {
    let json = serde_json::to_value(config).ok()?;
    lookup(&json, path).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stored() -> EvolutionConfig {
        let mut c = EvolutionConfig {
            operator: crate::OperatorKind::Llm,
            ..Default::default()
        };
        c.llm.client.base_url = "http://127.0.0.1:8080/v1".into();
        c.llm.client.model = "old".into();
        c
    }

    #[test]
    fn allowed_settings_change_and_are_recorded() {
        let req = [
            Requested::new(
                "--llm-url",
                "llm.client.base_url",
                "http://127.0.0.1:9090/v1",
            ),
            Requested::new("--model", "llm.client.model", "new"),
            Requested::new("--workers", "evaluation.workers", 3),
            Requested::new("--task", "task", "hopper"), // same as stored: fine
        ];
        let (c, changes) = apply(&stored(), &req, RESUMABLE, 4).unwrap();
        assert_eq!(c.llm.client.base_url, "http://127.0.0.1:9090/v1");
        assert_eq!(
            (c.llm.client.model.as_str(), c.evaluation.workers),
            ("new", 3)
        );
        assert_eq!(changes.len(), 3);
        assert_eq!(changes[1].from, Value::from("old"));
        assert_eq!(changes[0].generation, 4);
        let dir = std::env::temp_dir().join(format!("morphogen-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = crate::RunDir::create(&dir, &stored()).unwrap();
        assert!(run.read_config_history().unwrap().is_empty());
        run.record_config_changes(&c, &changes).unwrap();
        run.record_config_changes(&c, &changes[..1]).unwrap();
        assert_eq!(run.read_config_history().unwrap().len(), 4);
        assert_eq!(run.read_config().unwrap(), c);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_runs_executor_changes_in_its_config_file_and_history() {
        let dir = std::env::temp_dir().join(format!("morphogen-resume-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = crate::rundir::RunDir::create(&dir, &EvolutionConfig::default()).unwrap();
        let req = [
            Requested::new("--executor", "evaluation.executor", "slurm"),
            Requested::new("--executor-opts", "evaluation.executor_opts", "-c 2"),
        ];
        let changes = apply_to_run(&dir, &req).unwrap();
        assert_eq!(changes.len(), 2);
        let c = run.read_config().unwrap();
        assert_eq!(c.evaluation.executor, crate::config::ExecutorKind::Slurm);
        assert_eq!(c.evaluation.executor_opts, "-c 2");
        assert_eq!(run.read_config_history().unwrap(), changes);
        // asking again for what is stored changes and records nothing
        assert!(apply_to_run(&dir, &req).unwrap().is_empty());
        assert_eq!(run.read_config_history().unwrap().len(), 2);
        let err = apply_to_run(
            &dir,
            &[Requested::new("--executor", "evaluation.executor", "pbs")],
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("invalid") && err.contains("pbs"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn anything_else_that_differs_is_refused_by_name() {
        let err = apply(
            &stored(),
            &[Requested::new("--task", "task", "ant")],
            RESUMABLE,
            1,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("--task \"ant\" conflicts with the resumed run's task = \"hopper\"")
                && err.contains("llm.client.model"),
            "{err}"
        );
        let err = apply(
            &stored(),
            &[Requested::new("--x", "no.such", 1)],
            RESUMABLE,
            1,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("has no no.such"), "{err}");
        // An allowed change still has to make a valid configuration.
        let err = apply(
            &stored(),
            &[Requested::new("--model", "llm.client.model", 5)],
            RESUMABLE,
            1,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("invalid"), "{err}");
        assert_eq!(
            value_at(&stored(), "llm.client.model"),
            Some(Value::from("old"))
        );
    }
}
