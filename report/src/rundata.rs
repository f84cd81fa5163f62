//! Reading a run directory without touching it (resuming truncates logs; reading must not):
//! `config.json`, `individuals.jsonl`, `generations.csv`, and `final.json` when `morphogen
//! final` has been run. Also the choice of which designs a report or a final evaluation is
//! about: the run's top generated designs and its seed designs.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use evolution::rundir::{GENERATIONS_HEADER, GenerationRow};
use evolution::{EvolutionConfig, Individual};

use crate::error::{ReportError, Result, read_to_string};
use crate::final_eval::FinalReport;

/// Everything a run directory holds that reports are made from.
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
    /// The final evaluation, when `final.json` exists.
    pub final_report: Option<FinalReport>,
}

/// Whether `dir` looks like a run directory (has `config.json` and `individuals.jsonl`).
pub fn is_run_dir(dir: &Path) -> bool {
    dir.join("config.json").is_file() && dir.join("individuals.jsonl").is_file()
}

impl RunData {
    /// Reads a run directory.
    pub fn load(dir: &Path) -> Result<RunData> {
        if !dir.is_dir() {
            return Err(ReportError::BadRun(format!(
                "{} is not a directory",
                dir.display()
            )));
        }
        if !is_run_dir(dir) {
            return Err(ReportError::BadRun(format!(
                "{} is not a run directory (no config.json and individuals.jsonl; make one with \
                 `morphogen evolve`)",
                dir.display()
            )));
        }
        let cfg_path = dir.join("config.json");
        let config: EvolutionConfig = serde_json::from_str(&read_to_string(&cfg_path)?)
            .map_err(|e| ReportError::format(&cfg_path, e.to_string()))?;
        let individuals = read_individuals(&dir.join("individuals.jsonl"))?;
        let gen_path = dir.join("generations.csv");
        let generations = if gen_path.is_file() {
            parse_generations(&read_to_string(&gen_path)?, &gen_path)?
        } else {
            Vec::new()
        };
        let final_path = dir.join("final.json");
        let final_report = if final_path.is_file() {
            Some(
                serde_json::from_str(&read_to_string(&final_path)?)
                    .map_err(|e| ReportError::format(&final_path, e.to_string()))?,
            )
        } else {
            None
        };
        Ok(RunData {
            dir: dir.to_path_buf(),
            config,
            individuals,
            generations,
            final_report,
        })
    }

    /// The task the run evolved designs for.
    pub fn task(&self) -> Result<tasks::TaskKind> {
        self.config.task.parse().map_err(|e: String| {
            ReportError::BadRun(format!("{}: {e}", self.dir.join("config.json").display()))
        })
    }

    /// The `k` best generated designs (generation ≥ 1, not migrant copies, accepted), one per
    /// distinct design, best proxy fitness first (ties: lower id).
    pub fn top_generated(&self, k: usize) -> Vec<&Individual> {
        distinct_best(
            self.individuals
                .iter()
                .filter(|i| i.accepted() && i.generation > 0 && i.operator != "migration"),
            k,
        )
    }

    /// The `k` best designs of any origin (seed designs included), distinct, best first.
    pub fn top_any(&self, k: usize) -> Vec<&Individual> {
        distinct_best(
            self.individuals
                .iter()
                .filter(|i| i.accepted() && i.operator != "migration"),
            k,
        )
    }

    /// The seed designs (generation 0), one per distinct design, in id order.
    pub fn seed_designs(&self) -> Vec<&Individual> {
        let mut seen = HashSet::new();
        self.individuals
            .iter()
            .filter(|i| i.generation == 0 && i.operator == "seed" && !i.xml_hash.is_empty())
            .filter(|i| seen.insert(i.xml_hash.clone()))
            .collect()
    }

    /// The individual with this id.
    pub fn individual(&self, id: u64) -> Option<&Individual> {
        self.individuals.iter().find(|i| i.id == id)
    }

    /// Progress recorded in the checkpoint (`state.json`), when there is one.
    pub fn progress(&self) -> Result<Option<RunProgress>> {
        let p = self.dir.join("state.json");
        if !p.is_file() {
            return Ok(None);
        }
        serde_json::from_str(&read_to_string(&p)?)
            .map(Some)
            .map_err(|e| ReportError::format(&p, e.to_string()))
    }
}

/// The counters of a run's checkpoint (the rest of `state.json` is not needed here).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
pub struct RunProgress {
    /// Generations completed.
    pub generation: u32,
    /// Evaluations run (cache hits excluded), the seed generation's included.
    pub evaluations: u64,
    /// Candidates rejected.
    pub rejected: u64,
}

/// A short, file-name-safe name for a seed design (`gym_hopper` for "seed design gym_hopper.xml").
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

fn distinct_best<'a>(it: impl Iterator<Item = &'a Individual>, k: usize) -> Vec<&'a Individual> {
    let mut all: Vec<&Individual> = it.collect();
    all.sort_by(|a, b| evolution::individual::best_first(a, b));
    let mut seen = HashSet::new();
    all.into_iter()
        .filter(|i| seen.insert(i.xml_hash.clone()))
        .take(k)
        .collect()
}

/// Reads `individuals.jsonl`: one [`Individual`] per non-empty line.
pub fn read_individuals(path: &Path) -> Result<Vec<Individual>> {
    let text = read_to_string(path)?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| ReportError::format(path, format!("line {}: {e}", i + 1)))
        })
        .collect()
}

/// Parses `generations.csv` (header [`GENERATIONS_HEADER`]); `path` names it in errors.
pub fn parse_generations(text: &str, path: &Path) -> Result<Vec<GenerationRow>> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == GENERATIONS_HEADER => {}
        Some((_, h)) => {
            return Err(ReportError::format(
                path,
                format!("header is `{h}`, expected `{GENERATIONS_HEADER}`"),
            ));
        }
        None => return Ok(Vec::new()),
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |what: &str| ReportError::format(path, format!("line {}: {what}", i + 1));
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 10 {
            return Err(bad(&format!("{} fields, expected 10", f.len())));
        }
        let opt_f64 = |s: &str, name: &str| -> Result<Option<f64>> {
            if s.is_empty() {
                Ok(None)
            } else {
                s.parse()
                    .map(Some)
                    .map_err(|_| bad(&format!("{name} `{s}` is not a number")))
            }
        };
        let int = |s: &str, name: &str| -> Result<u64> {
            s.parse()
                .map_err(|_| bad(&format!("{name} `{s}` is not a whole number")))
        };
        rows.push(GenerationRow {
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
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generations_round_trip_and_errors_name_the_line() {
        let text = format!(
            "{GENERATIONS_HEADER}\n0,0,1.500000,1.000000,0.250000,3,3,0,0,2\n1,1,,,0.000000,0,4,4,0,\n"
        );
        let rows = parse_generations(&text, Path::new("g.csv")).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].best, Some(1.5));
        assert_eq!(rows[0].best_id, Some(2));
        assert_eq!(rows[1].best, None);
        assert_eq!(rows[1].rejected, 4);
        let bad = format!("{GENERATIONS_HEADER}\n0,0,x,1,0,3,3,0,0,2\n");
        let err = parse_generations(&bad, Path::new("g.csv"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 2") && err.contains("best"), "{err}");
        let err = parse_generations("a,b\n", Path::new("g.csv"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("header"), "{err}");
    }

    #[test]
    fn names_are_file_safe() {
        assert_eq!(safe_name("gym hopper/1.xml"), "gym_hopper_1_xml");
    }
}
