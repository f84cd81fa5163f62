//! Which task: [`TaskKind`], the four built-in benchmarks, and [`TaskId`], the identifier
//! configs, requests, checkpoints and run directories carry (a built-in benchmark or the name
//! of a task a program brings with its own [`crate::TaskFactory`]). Both serialise as the
//! lowercase name (`"hopper"`, `"high_jump"`), so files stay readable.

use std::fmt;
use std::str::FromStr;

/// The four paper benchmarks.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    /// 2-D locomotion (planar root): forward velocity + 1.0 alive bonus.
    Hopper,
    /// 3-D locomotion (free root): torso forward velocity − 1e-4 · mean(u²).
    Ant,
    /// Swimming in a viscous fluid: x velocity − 1e-4 · mean(u²).
    Swimmer,
    /// Crossing gaps on platform terrain: forward velocity + 0.1 alive bonus.
    Gap,
}

impl TaskKind {
    /// All four, in the paper's order.
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Hopper,
        TaskKind::Ant,
        TaskKind::Swimmer,
        TaskKind::Gap,
    ];

    /// Unit vector in the ground plane (x, y) along which the task rewards progress and the
    /// score is measured: +x for all four benchmarks (their reward is the root's x velocity).
    pub fn forward(self) -> [f64; 2] {
        match self {
            TaskKind::Hopper | TaskKind::Ant | TaskKind::Swimmer | TaskKind::Gap => [1.0, 0.0],
        }
    }

    /// The lowercase name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Hopper => "hopper",
            TaskKind::Ant => "ant",
            TaskKind::Swimmer => "swimmer",
            TaskKind::Gap => "gap",
        }
    }
}

impl fmt::Display for TaskKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A task name that is not what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParseTaskError {
    /// Not one of the four built-in benchmarks.
    #[error("unknown task `{0}` (expected hopper, ant, swimmer or gap)")]
    Unknown(String),
    /// Not usable as a task name at all.
    #[error(
        "bad task name `{0}` (expected a non-empty name of lowercase letters, digits, `_` and `-`)"
    )]
    BadName(String),
}

impl FromStr for TaskKind {
    type Err = ParseTaskError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TaskKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ParseTaskError::Unknown(s.to_string()))
    }
}

/// The identifier of a task: a built-in benchmark, or a task defined by a program (its
/// [`crate::TaskFactory`] says which). Serialised as its name.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TaskId {
    /// One of the four benchmarks.
    Builtin(TaskKind),
    /// A task a program defines, by name (never a built-in name).
    Custom(String),
}

impl TaskId {
    /// A custom task's id. Errors on an empty name or one with characters other than lowercase
    /// ASCII letters, digits, `_` and `-`; a built-in name gives the built-in id.
    pub fn custom(name: &str) -> Result<TaskId, ParseTaskError> {
        name.parse()
    }

    /// The name (as on the command line and in files).
    pub fn name(&self) -> &str {
        match self {
            TaskId::Builtin(k) => k.name(),
            TaskId::Custom(name) => name,
        }
    }

    /// Unit vector in the ground plane along which the score is measured: the benchmark's
    /// [`TaskKind::forward`], +x for a custom task.
    pub fn forward(&self) -> [f64; 2] {
        self.kind().map_or([1.0, 0.0], TaskKind::forward)
    }

    /// The built-in benchmark, for a built-in id.
    pub fn kind(&self) -> Option<TaskKind> {
        match self {
            TaskId::Builtin(k) => Some(*k),
            TaskId::Custom(_) => None,
        }
    }
}

impl Default for TaskId {
    fn default() -> Self {
        TaskId::Builtin(TaskKind::Hopper)
    }
}

impl From<TaskKind> for TaskId {
    fn from(kind: TaskKind) -> Self {
        TaskId::Builtin(kind)
    }
}

impl PartialEq<TaskKind> for TaskId {
    fn eq(&self, other: &TaskKind) -> bool {
        self.kind() == Some(*other)
    }
}

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TaskId {
    type Err = ParseTaskError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Ok(kind) = s.parse::<TaskKind>() {
            return Ok(TaskId::Builtin(kind));
        }
        let ok = !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
        if ok {
            Ok(TaskId::Custom(s.to_string()))
        } else {
            Err(ParseTaskError::BadName(s.to_string()))
        }
    }
}

impl serde::Serialize for TaskId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for TaskId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_as_their_names() {
        for (text, id) in [
            ("\"hopper\"", TaskId::Builtin(TaskKind::Hopper)),
            ("\"gap\"", TaskId::Builtin(TaskKind::Gap)),
            ("\"high_jump\"", TaskId::Custom("high_jump".into())),
        ] {
            assert_eq!(serde_json::to_string(&id).unwrap(), text);
            assert_eq!(serde_json::from_str::<TaskId>(text).unwrap(), id);
        }
        // the same text as a TaskKind, so files written with either read with either
        assert_eq!(
            serde_json::to_string(&TaskKind::Swimmer).unwrap(),
            serde_json::to_string(&TaskId::from(TaskKind::Swimmer)).unwrap()
        );
    }

    #[test]
    fn bad_names_are_errors() {
        for bad in ["", "Hopper", "high jump", "a/b"] {
            let err = bad.parse::<TaskId>().unwrap_err();
            assert!(err.to_string().contains("bad task name"), "{bad}: {err}");
            assert!(serde_json::from_str::<TaskId>(&format!("\"{bad}\"")).is_err());
        }
        let err = "hoper".parse::<TaskKind>().unwrap_err().to_string();
        assert!(err.contains("unknown task `hoper`"), "{err}");
    }
}
