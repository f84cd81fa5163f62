//! Which task: the four built-in benchmarks.

/// The four paper benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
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

impl std::fmt::Display for TaskKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TaskKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TaskKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown task `{s}` (expected hopper, ant, swimmer or gap)"))
    }
}
