//! The run directory: everything a run writes, and the checkpoint it resumes from.
//!
//! ```text
//! DIR/config.json          the run's configuration
//! DIR/state.json           checkpoint after the last completed generation (atomic rename)
//! DIR/individuals.jsonl    every candidate, accepted or rejected, one JSON object per line
//! DIR/generations.csv      per generation and island: best, mean, diversity, counts
//! DIR/best.xml             best design so far
//! DIR/best/gen_NNNN.xml    best design after each generation
//! DIR/policies/            π0 and the policies of current members (elite policies)
//! ```
//!
//! The log files are only ever appended to; the checkpoint records their lengths, and resuming
//! first truncates them back to those lengths, so whatever an interrupted generation had
//! written is dropped and that generation is redone exactly.

use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::config::EvolutionConfig;
use crate::error::{EvolutionError, Result};
use crate::evaluate::EvalResult;
use crate::individual::{Individual, IndividualId};
use crate::population::Population;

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
    fn to_csv(&self) -> String {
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
        let text = serde_json::to_string_pretty(config)
            .map_err(|e| EvolutionError::Config(e.to_string()))?;
        write_atomic(&dir.root.join("config.json"), text.as_bytes())?;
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
        let cfg_path = dir.root.join("config.json");
        let text = fs::read_to_string(&cfg_path).map_err(|e| EvolutionError::io(&cfg_path, e))?;
        let config: EvolutionConfig =
            serde_json::from_str(&text).map_err(|e| EvolutionError::Corrupt {
                path: cfg_path.clone(),
                message: e.to_string(),
            })?;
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
        text.lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| {
                serde_json::from_str(l).map_err(|e| EvolutionError::Corrupt {
                    path: p.clone(),
                    message: format!("line {}: {e}", i + 1),
                })
            })
            .collect()
    }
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
    let tmp = path.with_extension("tmp");
    {
        let mut f = File::create(&tmp).map_err(|e| EvolutionError::io(&tmp, e))?;
        f.write_all(bytes)
            .map_err(|e| EvolutionError::io(&tmp, e))?;
        f.sync_all().map_err(|e| EvolutionError::io(&tmp, e))?;
    }
    fs::rename(&tmp, path).map_err(|e| EvolutionError::io(path, e))
}
