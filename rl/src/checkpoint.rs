//! Checkpoints: a directory with `weights.bpk` (burnpack, burn's record format) and
//! `meta.json` (architecture, task, robot hash, PPO config, observation and return
//! statistics, the robot's `EnvSpec`, steps trained, optional evaluation).
//!
//! A graph checkpoint loads for any robot of its task ([`Checkpoint::policy_for`] re-binds
//! it); an MLP checkpoint only for the robot it was trained on (same canonical hash, or the
//! same layout when a hash is missing) and is a clear error otherwise.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use tasks::{EnvSpec, TaskId};

use crate::config::{PolicyKind, PpoConfig};
use crate::error::{Result, RlError};
use crate::evaluate::EvalStats;
use crate::nets::PolicyNet;
use crate::normalizer::RunningMeanStd;
use crate::policy::{Policy, train_device};

/// File name of the metadata.
pub const META_FILE: &str = "meta.json";
/// File name of the weights.
pub const WEIGHTS_FILE: &str = "weights.bpk";
/// Format tag written into every checkpoint.
pub const FORMAT: &str = "morphogen-rl-checkpoint";
/// Current format version.
pub const VERSION: u32 = 1;

/// `PpoConfig` options added after format version 1 was fixed: a checkpoint whose config
/// lacks one was written before it existed, with the option off.
const LEGACY_OFF: [&str; 2] = ["gnn_root_input", "gnn_shared_trunk"];

/// Everything about a checkpoint except the weights.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckpointMeta {
    /// Always [`FORMAT`].
    pub format: String,
    /// Format version ([`VERSION`]).
    pub version: u32,
    /// Architecture.
    pub policy: PolicyKind,
    /// Task.
    pub task: TaskId,
    /// Canonical-XML hash of the robot the policy was last trained on (may be empty).
    pub robot_hash: String,
    /// Environment steps the policy has been trained for, over all runs.
    pub steps_trained: u64,
    /// PPO and network configuration.
    pub config: PpoConfig,
    /// Layout of the robot the policy was last trained on.
    pub spec: EnvSpec,
    /// Observation statistics.
    pub obs_norm: RunningMeanStd,
    /// Discounted-return statistics (reward scaling).
    pub return_stats: RunningMeanStd,
    /// Training seed.
    pub seed: u64,
    /// Deterministic evaluation at save time, if one was run.
    pub eval: Option<EvalStats>,
}

/// A policy with its metadata.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// Metadata.
    pub meta: CheckpointMeta,
    /// The policy, bound to the robot in `meta.spec`.
    pub policy: Policy,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RlError + '_ {
    move |source| RlError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl Checkpoint {
    /// Wraps `policy` with metadata describing it.
    pub fn new(policy: Policy, robot_hash: impl Into<String>, seed: u64) -> Self {
        let meta = CheckpointMeta {
            format: FORMAT.into(),
            version: VERSION,
            policy: policy.kind(),
            task: policy.spec().task.clone(),
            robot_hash: robot_hash.into(),
            steps_trained: policy.steps_trained(),
            config: policy.config().clone(),
            spec: policy.spec().clone(),
            obs_norm: policy.obs_normalizer().clone(),
            return_stats: policy.return_stats().clone(),
            seed,
            eval: None,
        };
        Checkpoint { meta, policy }
    }

    /// Writes `dir/meta.json` and `dir/weights.bpk` (creating `dir`). Each file is written to
    /// a temporary name first and renamed, so a crash never leaves a half-written checkpoint.
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<()> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let weights = dir.join(WEIGHTS_FILE);
        let tmp_w = dir.join(format!("{WEIGHTS_FILE}.tmp"));
        self.policy
            .burn_net(&train_device())
            .into_record()
            .save(&tmp_w)
            .map_err(|e| RlError::Weights {
                path: tmp_w.clone(),
                message: e.to_string(),
            })?;
        std::fs::rename(&tmp_w, &weights).map_err(io_err(&weights))?;
        let meta = dir.join(META_FILE);
        let text = serde_json::to_string_pretty(&self.meta).map_err(|source| RlError::Json {
            path: meta.clone(),
            source,
        })?;
        mjcf::fsio::write_atomic(&meta, text.as_bytes()).map_err(io_err(&meta))
    }

    /// Saves the checkpoint directory so that it appears complete or not at all: written
    /// beside `dir` under a temporary name, then renamed into place (a process killed half way
    /// leaves no half policy, and readers never see one).
    pub fn save_atomic(&self, dir: impl AsRef<Path>) -> Result<()> {
        let dir = dir.as_ref();
        let tmp = mjcf::fsio::tmp_dir_beside(dir);
        self.save(&tmp)?;
        mjcf::fsio::replace_dir(&tmp, dir).map_err(io_err(dir))
    }

    /// Reads only the metadata of the checkpoint in `dir`.
    pub fn load_meta(dir: impl AsRef<Path>) -> Result<CheckpointMeta> {
        let path = dir.as_ref().join(META_FILE);
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let json_err = |source| RlError::Json {
            path: path.clone(),
            source,
        };
        let mut value: serde_json::Value = serde_json::from_str(&text).map_err(json_err)?;
        if let Some(config) = value.get_mut("config").and_then(|c| c.as_object_mut()) {
            // Written before these graph options existed: keep the architecture it had then
            // (the current defaults may differ).
            for option in LEGACY_OFF {
                config
                    .entry(option)
                    .or_insert(serde_json::Value::Bool(false));
            }
        }
        let meta: CheckpointMeta = serde_json::from_value(value).map_err(json_err)?;
        if meta.format != FORMAT {
            return Err(RlError::Weights {
                path,
                message: format!("not a policy checkpoint (format `{}`)", meta.format),
            });
        }
        if meta.version != VERSION {
            return Err(RlError::Weights {
                path,
                message: format!(
                    "checkpoint format version {} (this build reads {VERSION})",
                    meta.version
                ),
            });
        }
        meta.config.validate()?;
        Ok(meta)
    }

    /// Loads the checkpoint in `dir`.
    pub fn load(dir: impl AsRef<Path>) -> Result<Checkpoint> {
        let dir = dir.as_ref();
        let meta = Self::load_meta(dir)?;
        let weights: PathBuf = dir.join(WEIGHTS_FILE);
        if !weights.is_file() {
            return Err(RlError::Io {
                path: weights,
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no weights file"),
            });
        }
        let fresh = Policy::new(meta.policy, &meta.spec, &meta.config, 0)?;
        let record = ModuleRecord::load(&weights).map_err(|e| RlError::Weights {
            path: weights.clone(),
            message: e.to_string(),
        })?;
        let net: PolicyNet = fresh
            .burn_net(&train_device())
            .try_load_record(record)
            .map_err(|e| RlError::Weights {
                path: weights.clone(),
                message: format!("{e} (the weights do not match the architecture in {META_FILE})"),
            })?;
        let policy = Policy::from_parts(
            meta.policy,
            &net,
            meta.spec.clone(),
            (meta.obs_norm.clone(), meta.return_stats.clone()),
            meta.steps_trained,
            meta.config.clone(),
        )?;
        Ok(Checkpoint { meta, policy })
    }

    /// The policy bound to the robot with layout `spec` and canonical hash `robot_hash`.
    /// A graph policy re-binds to any robot of the same task; an MLP policy only to the robot
    /// it was trained on.
    pub fn policy_for(&self, spec: &EnvSpec, robot_hash: &str) -> Result<Policy> {
        if self.meta.policy == PolicyKind::Mlp {
            let same_robot = if self.meta.robot_hash.is_empty() || robot_hash.is_empty() {
                *spec == self.meta.spec
            } else {
                robot_hash == self.meta.robot_hash
            };
            if !same_robot {
                return Err(RlError::Incompatible(format!(
                    "this MLP checkpoint was trained on robot {} and cannot drive robot {} (an \
                     MLP policy only fits the robot it was trained on; train a graph policy to \
                     transfer between morphologies)",
                    short(&self.meta.robot_hash),
                    short(robot_hash)
                )));
            }
        }
        self.policy.rebind(spec)
    }
}

fn short(hash: &str) -> &str {
    if hash.is_empty() {
        "<unknown>"
    } else {
        &hash[..hash.len().min(12)]
    }
}
