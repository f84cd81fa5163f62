//! The run directory: everything a run writes, and the checkpoint it resumes from.
//!
//! ```text
//! DIR/config.json          the run's configuration
//! DIR/state.json           checkpoint after the last completed generation (atomic rename)
//! DIR/individuals.jsonl    every candidate, accepted or rejected, one JSON object per line
//! DIR/generations.csv      per generation and island: best, mean, diversity, counts
//! DIR/config_history.jsonl every setting a `--resume` changed (crate::resume), one per line
//! DIR/best.xml             best design so far
//! DIR/best/gen_NNNN.xml    best design after each generation
//! DIR/policies/            π0 and the policies of current members (elite policies): each an
//!                          rl checkpoint directory (`rl::Checkpoint`, the format `morphogen
//!                          train` writes as `latest/` and `best/`)
//! ```
//!
//! [`RunDir::existing`] opens a run for reading only and [`RunDir::read`] returns everything in
//! it as a [`RunData`]; reports, the viewer and final evaluations read runs only through these.
//!
//! The log files are only ever appended to; the checkpoint records their lengths, and resuming
//! first truncates them back to those lengths, so whatever an interrupted generation had
//! written is dropped and that generation is redone exactly.

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::config::EvolutionConfig;
use crate::error::{EvolutionError, Result};
use crate::evaluate::EvalResult;
use crate::individual::{Individual, IndividualId};
use crate::population::Population;
use crate::resume::ConfigChange;

/// Version of the checkpoint format.
/// 2: fitness-cache keys name the start policy; scores are signed forward displacement.
pub const STATE_VERSION: u32 = 2;

/// Header of `generations.csv`.
pub const GENERATIONS_HEADER: &str =
    "generation,island,best,mean,diversity,members,candidates,rejected,screened,best_id";

/// The checkpoint.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunState {
    /// Format version.
    pub version: u32,
    /// Generations completed (0 = only the seed generation is done).
    pub generation: u32,
    /// Next individual id.
    pub next_id: IndividualId,
    /// The population.
    pub population: Population,
    /// π0, relative to the run directory.
    pub pi0: Option<PathBuf>,
    /// Fitness cache: `<canonical hash>@<start policy>` ([`crate::engine::cache_key`]) → result
    /// (policies relative to the run directory).
    pub cache: BTreeMap<String, EvalResult>,
    /// Evaluations run so far (cache hits excluded).
    pub evaluations: u64,
    /// Candidates rejected so far.
    pub rejected: u64,
    /// Best individual seen so far (any generation).
    pub best: Option<Individual>,
    /// Length in bytes of `individuals.jsonl` at this checkpoint.
    pub individuals_bytes: u64,
    /// Length in bytes of `generations.csv` at this checkpoint.
    pub generations_bytes: u64,
    /// Length in bytes of the operators' call log (`llm_calls.jsonl`) at this checkpoint,
    /// when the run has one; resuming cuts the log back to it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub llm_calls_bytes: Option<u64>,
}

/// One row of `generations.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationRow {
    /// Generation.
    pub generation: u32,
    /// Island.
    pub island: usize,
    /// Best fitness on the island.
    pub best: Option<f64>,
    /// Mean fitness of the island's members.
    pub mean: Option<f64>,
    /// Mean pairwise structural distance among the members.
    pub diversity: f64,
    /// Members after survivor selection.
    pub members: usize,
    /// Candidates made this generation on this island.
    pub candidates: usize,
    /// Of those, rejected.
    pub rejected: usize,
    /// Of those, stopped after stage 1.
    pub screened: usize,
    /// Id of the island's best.
    pub best_id: Option<IndividualId>,
}

impl GenerationRow {
    /// Parses one data line of `generations.csv` (`line` is its 1-based number, for errors).
    pub fn from_csv(text: &str, line: usize) -> std::result::Result<GenerationRow, String> {
        let bad = |what: String| format!("line {line}: {what}");
        let f: Vec<&str> = text.split(',').collect();
        if f.len() != 10 {
            return Err(bad(format!("{} fields, expected 10", f.len())));
        }
        let opt_f64 = |s: &str, name: &str| -> std::result::Result<Option<f64>, String> {
            if s.is_empty() {
                return Ok(None);
            }
            s.parse()
                .map(Some)
                .map_err(|_| bad(format!("{name} `{s}` is not a number")))
        };
        let int = |s: &str, name: &str| -> std::result::Result<u64, String> {
            s.parse()
                .map_err(|_| bad(format!("{name} `{s}` is not a whole number")))
        };
        Ok(GenerationRow {
            generation: int(f[0], "generation")? as u32,
            island: int(f[1], "island")? as usize,
            best: opt_f64(f[2], "best")?,
            mean: opt_f64(f[3], "mean")?,
            diversity: opt_f64(f[4], "diversity")?.unwrap_or(0.0),
            members: int(f[5], "members")? as usize,
            candidates: int(f[6], "candidates")? as usize,
            rejected: int(f[7], "rejected")? as usize,
            screened: int(f[8], "screened")? as usize,
            best_id: if f[9].is_empty() {
                None
            } else {
                Some(int(f[9], "best_id")?)
            },
        })
    }

    /// The row as one line of `generations.csv`.
    pub fn to_csv(&self) -> String {
        let f = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.6}"));
        format!(
            "{},{},{},{},{:.6},{},{},{},{},{}\n",
            self.generation,
            self.island,
            f(self.best),
            f(self.mean),
            self.diversity,
            self.members,
            self.candidates,
            self.rejected,
            self.screened,
            self.best_id.map_or(String::new(), |i| i.to_string())
        )
    }
}

/// A run directory on disk.
#[derive(Debug, Clone)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// Creates (or reuses an empty or never-checkpointed) directory for a new run and writes
    /// `config.json`. Fails if the directory already holds a checkpointed run.
    pub fn create(root: &Path, config: &EvolutionConfig) -> Result<RunDir> {
        let dir = RunDir {
            root: root.to_path_buf(),
        };
        if dir.state_path().exists() {
            return Err(EvolutionError::RunExists(root.to_path_buf()));
        }
        fs::create_dir_all(dir.root.join("policies"))
            .map_err(|e| EvolutionError::io(&dir.root, e))?;
        fs::create_dir_all(dir.root.join("best")).map_err(|e| EvolutionError::io(&dir.root, e))?;
        dir.write_config(config)?;
        for (name, content) in [
            ("individuals.jsonl", String::new()),
            ("generations.csv", format!("{GENERATIONS_HEADER}\n")),
        ] {
            fs::write(dir.root.join(name), content)
                .map_err(|e| EvolutionError::io(dir.root.join(name), e))?;
        }
        Ok(dir)
    }

    /// Opens an existing run for resuming: reads its config and checkpoint, and truncates the
    /// logs to the checkpoint.
    pub fn open(root: &Path) -> Result<(RunDir, EvolutionConfig, Option<RunState>)> {
        let dir = RunDir {
            root: root.to_path_buf(),
        };
        let config = dir.read_config()?;
        let state = dir.load_state()?;
        match &state {
            Some(s) => {
                truncate(&dir.individuals_path(), s.individuals_bytes)?;
                truncate(&dir.generations_path(), s.generations_bytes)?;
            }
            None => {
                // interrupted before the seed generation was checkpointed: start the logs over
                fs::write(dir.individuals_path(), "")
                    .map_err(|e| EvolutionError::io(dir.individuals_path(), e))?;
                fs::write(dir.generations_path(), format!("{GENERATIONS_HEADER}\n"))
                    .map_err(|e| EvolutionError::io(dir.generations_path(), e))?;
            }
        }
        fs::create_dir_all(dir.root.join("policies"))
            .map_err(|e| EvolutionError::io(&dir.root, e))?;
        fs::create_dir_all(dir.root.join("best")).map_err(|e| EvolutionError::io(&dir.root, e))?;
        Ok((dir, config, state))
    }

    /// An existing run directory, for reading only: nothing in it is created, truncated or
    /// changed (resuming truncates the logs; reading must not). Errors when `root` is not a
    /// directory or has no `config.json` and `individuals.jsonl`.
    pub fn existing(root: &Path) -> Result<RunDir> {
        let not_a_run = |reason: &str| EvolutionError::NotARun {
            path: root.to_path_buf(),
            reason: reason.to_string(),
        };
        if !root.is_dir() {
            return Err(not_a_run("is not a directory"));
        }
        if !is_run_dir(root) {
            return Err(not_a_run(
                "is not a run directory (no config.json and individuals.jsonl; make one with \
                 `morphogen evolve`)",
            ));
        }
        Ok(RunDir {
            root: root.to_path_buf(),
        })
    }

    /// Reads everything the run holds (configuration, every candidate, the per-generation
    /// rows and the checkpoint) without changing anything.
    pub fn read(&self) -> Result<RunData> {
        Ok(RunData {
            dir: self.root.clone(),
            config: self.read_config()?,
            individuals: self.read_individuals()?,
            generations: self.read_generations()?,
            state: self.load_state()?,
            config_history: self.read_config_history()?,
        })
    }

    /// Reads `config.json`.
    pub fn read_config(&self) -> Result<EvolutionConfig> {
        let path = self.root.join("config.json");
        let text = fs::read_to_string(&path).map_err(|e| EvolutionError::io(&path, e))?;
        serde_json::from_str(&text).map_err(|e| EvolutionError::Corrupt {
            path,
            message: e.to_string(),
        })
    }

    /// Writes `config.json` (atomically).
    pub fn write_config(&self, config: &EvolutionConfig) -> Result<()> {
        let text = serde_json::to_string_pretty(config)
            .map_err(|e| EvolutionError::Config(e.to_string()))?;
        write_atomic(&self.root.join("config.json"), text.as_bytes())
    }

    /// Makes `config` the run's configuration (`config.json`, atomically) and appends
    /// `changes`, what a resume changed to get it, to `config_history.jsonl` (nothing is
    /// written when there are no changes).
    pub fn record_config_changes(
        &self,
        config: &EvolutionConfig,
        changes: &[ConfigChange],
    ) -> Result<()> {
        if changes.is_empty() {
            return Ok(());
        }
        let path = self.config_history_path();
        let mut text = String::new();
        for c in changes {
            let line = serde_json::to_string(c)
                .map_err(|e| EvolutionError::Config(format!("{}: {e}", path.display())))?;
            text.push_str(&line);
            text.push('\n');
        }
        append(&path, &text)?;
        self.write_config(config)
    }

    /// Every change a resume made, from `config_history.jsonl` (none when there is none).
    pub fn read_config_history(&self) -> Result<Vec<ConfigChange>> {
        let path = self.config_history_path();
        match fs::read_to_string(&path) {
            Ok(text) => parse_jsonl(&path, &text),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
            Err(e) => Err(EvolutionError::io(&path, e)),
        }
    }

    /// `config_history.jsonl`.
    pub fn config_history_path(&self) -> PathBuf {
        self.root.join("config_history.jsonl")
    }

    /// Reads `generations.csv` (none when the file does not exist yet).
    pub fn read_generations(&self) -> Result<Vec<GenerationRow>> {
        let path = self.generations_path();
        if !path.is_file() {
            return Ok(Vec::new());
        }
        let text = fs::read_to_string(&path).map_err(|e| EvolutionError::io(&path, e))?;
        parse_generations(&text).map_err(|message| EvolutionError::Corrupt { path, message })
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `state.json`.
    pub fn state_path(&self) -> PathBuf {
        self.root.join("state.json")
    }

    /// `individuals.jsonl`.
    pub fn individuals_path(&self) -> PathBuf {
        self.root.join("individuals.jsonl")
    }

    /// `generations.csv`.
    pub fn generations_path(&self) -> PathBuf {
        self.root.join("generations.csv")
    }

    /// `policies/<name>`, relative to the run directory.
    pub fn policy_rel(&self, name: &str) -> PathBuf {
        PathBuf::from("policies").join(name)
    }

    /// Loads a stored policy (a path as recorded in the run, relative to the run directory).
    pub fn load_policy(&self, rel: &Path) -> rl::Result<rl::Checkpoint> {
        rl::Checkpoint::load(self.abs(rel))
    }

    /// Makes a run-relative path absolute.
    pub fn abs(&self, rel: &Path) -> PathBuf {
        if rel.is_absolute() {
            rel.to_path_buf()
        } else {
            self.root.join(rel)
        }
    }

    /// Reads the checkpoint, if one was written.
    pub fn load_state(&self) -> Result<Option<RunState>> {
        let p = self.state_path();
        if !p.exists() {
            return Ok(None);
        }
        let text = fs::read_to_string(&p).map_err(|e| EvolutionError::io(&p, e))?;
        let s: RunState = serde_json::from_str(&text).map_err(|e| EvolutionError::Corrupt {
            path: p.clone(),
            message: e.to_string(),
        })?;
        if s.version != STATE_VERSION {
            return Err(EvolutionError::Corrupt {
                path: p,
                message: format!(
                    "checkpoint format {} (this version reads {STATE_VERSION})",
                    s.version
                ),
            });
        }
        Ok(Some(s))
    }

    /// Appends individuals to `individuals.jsonl` (synced); returns the file's new length.
    pub fn append_individuals(&self, individuals: &[Individual]) -> Result<u64> {
        let mut text = String::new();
        for ind in individuals {
            let line =
                serde_json::to_string(ind).map_err(|e| EvolutionError::Config(e.to_string()))?;
            text.push_str(&line);
            text.push('\n');
        }
        append(&self.individuals_path(), &text)
    }

    /// Appends rows to `generations.csv` (synced); returns the file's new length.
    pub fn append_generations(&self, rows: &[GenerationRow]) -> Result<u64> {
        let text: String = rows.iter().map(GenerationRow::to_csv).collect();
        append(&self.generations_path(), &text)
    }

    /// Writes `best.xml` and `best/gen_NNNN.xml`.
    pub fn write_best(&self, generation: u32, best: &Individual) -> Result<()> {
        write_atomic(&self.root.join("best.xml"), best.xml.as_bytes())?;
        write_atomic(
            &self
                .root
                .join("best")
                .join(format!("gen_{generation:04}.xml")),
            best.xml.as_bytes(),
        )
    }

    /// Writes the checkpoint atomically (temporary file, sync, rename).
    pub fn write_state(&self, state: &RunState) -> Result<()> {
        let text =
            serde_json::to_string(state).map_err(|e| EvolutionError::Config(e.to_string()))?;
        write_atomic(&self.state_path(), text.as_bytes())
    }

    /// Reads every line of `individuals.jsonl`.
    pub fn read_individuals(&self) -> Result<Vec<Individual>> {
        let p = self.individuals_path();
        let text = fs::read_to_string(&p).map_err(|e| EvolutionError::io(&p, e))?;
        parse_jsonl(&p, &text)
    }
}

/// Parses the non-blank lines of the JSONL file `path` holding `text`; an error names the line.
fn parse_jsonl<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<Vec<T>> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| EvolutionError::Corrupt {
                path: path.to_path_buf(),
                message: format!("line {}: {e}", i + 1),
            })
        })
        .collect()
}

/// Whether `dir` looks like a run directory (has `config.json` and `individuals.jsonl`).
pub fn is_run_dir(dir: &Path) -> bool {
    dir.join("config.json").is_file() && dir.join("individuals.jsonl").is_file()
}

/// The LLM operators' call log of the run in `dir` (`llm_calls.jsonl`).
pub fn llm_calls_path(dir: &Path) -> PathBuf {
    dir.join("llm_calls.jsonl")
}

/// Whether `dir` holds a run's checkpoint (`state.json`), i.e. a run that can be resumed.
pub fn has_checkpoint(dir: &Path) -> bool {
    dir.join("state.json").is_file()
}

/// The default place for what a tool makes from the run in `run`: a sibling named after it,
/// `runs/x` → `runs/x-<suffix>` (never inside the run directory).
pub fn beside(run: &Path, suffix: &str) -> PathBuf {
    let abs;
    let named = if run.file_name().is_some() {
        run
    } else {
        abs = std::path::absolute(run).unwrap_or_else(|_| run.to_path_buf());
        &abs
    };
    let name = named
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    named.with_file_name(format!("{name}-{suffix}"))
}

/// Parses `generations.csv` (header [`GENERATIONS_HEADER`]); errors name the line.
pub fn parse_generations(text: &str) -> std::result::Result<Vec<GenerationRow>, String> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == GENERATIONS_HEADER => {}
        Some((_, h)) => return Err(format!("header is `{h}`, expected `{GENERATIONS_HEADER}`")),
        None => return Ok(Vec::new()),
    }
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| GenerationRow::from_csv(l, i + 1))
        .collect()
}

fn append(path: &Path, text: &str) -> Result<u64> {
    let mut f = OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map_err(|e| EvolutionError::io(path, e))?;
    f.write_all(text.as_bytes())
        .map_err(|e| EvolutionError::io(path, e))?;
    f.sync_data().map_err(|e| EvolutionError::io(path, e))?;
    let len = f.metadata().map_err(|e| EvolutionError::io(path, e))?.len();
    Ok(len)
}

fn truncate(path: &Path, len: u64) -> Result<()> {
    let f = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| EvolutionError::io(path, e))?;
    let have = f.metadata().map_err(|e| EvolutionError::io(path, e))?.len();
    if have < len {
        return Err(EvolutionError::Corrupt {
            path: path.to_path_buf(),
            message: format!("is {have} bytes but the checkpoint recorded {len}"),
        });
    }
    f.set_len(len).map_err(|e| EvolutionError::io(path, e))
}

/// Writes a file so that readers see either the old or the new content, never a mix.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    mjcf::fsio::write_atomic(path, bytes).map_err(|e| EvolutionError::io(path, e))
}

/// Everything a run directory holds, read without changing it ([`RunDir::read`]), and the
/// choices reports and final evaluations make from it.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The directory.
    pub dir: PathBuf,
    /// Its configuration.
    pub config: EvolutionConfig,
    /// Every candidate, in the order they were logged.
    pub individuals: Vec<Individual>,
    /// Per generation and island statistics.
    pub generations: Vec<GenerationRow>,
    /// The last checkpoint (`None` before the seed generation was checkpointed).
    pub state: Option<RunState>,
    /// The settings resumes changed, in order (`config` is the result).
    pub config_history: Vec<ConfigChange>,
}

impl RunData {
    /// Reads the run directory `dir` (see [`RunDir::existing`]).
    pub fn load(dir: &Path) -> Result<RunData> {
        RunDir::existing(dir)?.read()
    }

    /// The `k` best generated designs (generation ≥ 1, not migrant copies, accepted), one per
    /// distinct design, best proxy fitness first (ties: lower id).
    pub fn top_generated(&self, k: usize) -> Vec<&Individual> {
        distinct_best(
            self.individuals
                .iter()
                .filter(|i| i.accepted() && i.generation > 0 && !i.is_migrant_copy()),
            k,
        )
    }

    /// The `k` best designs of any origin (seed designs included), distinct, best first.
    pub fn top_any(&self, k: usize) -> Vec<&Individual> {
        distinct_best(
            self.individuals
                .iter()
                .filter(|i| i.accepted() && !i.is_migrant_copy()),
            k,
        )
    }

    /// The seed designs (generation 0), one per distinct design, in id order.
    pub fn seed_designs(&self) -> Vec<&Individual> {
        let mut seen = std::collections::HashSet::new();
        self.individuals
            .iter()
            .filter(|i| i.generation == 0 && i.is_seed() && !i.xml_hash.is_empty())
            .filter(|i| seen.insert(i.xml_hash.clone()))
            .collect()
    }

    /// The individual with this id.
    pub fn individual(&self, id: IndividualId) -> Option<&Individual> {
        self.individuals.iter().find(|i| i.id == id)
    }
}

fn distinct_best<'a>(it: impl Iterator<Item = &'a Individual>, k: usize) -> Vec<&'a Individual> {
    let mut all: Vec<&Individual> = it.collect();
    all.sort_by(|a, b| crate::individual::best_first(a, b));
    let mut seen = std::collections::HashSet::new();
    all.into_iter()
        .filter(|i| seen.insert(i.xml_hash.clone()))
        .take(k)
        .collect()
}

/// A short, file-name-safe name for a seed design (`gym_hopper` for "seed design
/// gym_hopper.xml").
pub fn seed_name(ind: &Individual) -> String {
    let raw = ind
        .change
        .as_deref()
        .and_then(|c| c.strip_prefix("seed design "))
        .map(|s| s.trim_end_matches(".xml").to_string())
        .unwrap_or_else(|| format!("seed{}", ind.id));
    safe_name(&raw)
}

/// Keeps `[A-Za-z0-9_-]`, replacing anything else with `_`.
pub fn safe_name(raw: &str) -> String {
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generations_round_trip_and_errors_name_the_line() {
        let text = format!(
            "{GENERATIONS_HEADER}\n0,0,1.500000,1.000000,0.250000,3,3,0,0,2\n1,1,,,0.000000,0,4,4,0,\n"
        );
        let rows = parse_generations(&text).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].best, Some(1.5));
        assert_eq!(rows[0].best_id, Some(2));
        assert_eq!(rows[1].best, None);
        assert_eq!(rows[1].rejected, 4);
        let again: String = rows.iter().map(GenerationRow::to_csv).collect();
        assert_eq!(format!("{GENERATIONS_HEADER}\n{again}"), text);
        let bad = format!("{GENERATIONS_HEADER}\n0,0,x,1,0,3,3,0,0,2\n");
        let err = parse_generations(&bad).unwrap_err();
        assert!(err.contains("line 2") && err.contains("best"), "{err}");
        assert!(parse_generations("a,b\n").unwrap_err().contains("header"));
    }

    #[test]
    fn names_are_file_safe_and_outputs_go_beside_the_run() {
        assert_eq!(safe_name("gym hopper/1.xml"), "gym_hopper_1_xml");
        assert_eq!(
            beside(Path::new("runs/hopper-seed1"), "final"),
            Path::new("runs/hopper-seed1-final")
        );
        assert_eq!(
            beside(Path::new("runs/x/"), "report"),
            Path::new("runs/x-report")
        );
        assert!(!beside(Path::new("."), "report").starts_with("."));
    }
}
