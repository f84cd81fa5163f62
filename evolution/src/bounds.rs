//! Design bounds: the box every candidate must stay inside (sizes, gears, joint ranges, body
//! counts). Defaults follow Transform2Act's design space for each task (`t2a.md` §2.2),
//! widened where seed designs from other sources need room.

/// Limits on a design. Operators clamp their edits to these; validation rejects designs
/// outside them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DesignBounds {
    /// Radius of a limb capsule, m (default: [0.03, 0.08], the hopper's).
    pub radius: [f64; 2],
    /// Radius of any geom of the root body, m (default: [0.02, 0.4]).
    pub root_radius: [f64; 2],
    /// Length of a limb capsule (end to end, without the caps), m (default: [0.04, 1.2]).
    pub limb_length: [f64; 2],
    /// Actuator gear (default: [10, 400]; T2A uses [20, 400], the NGE hopper seed has 10).
    pub gear: [f64; 2],
    /// Half-width of a hinge's range, rad (default: [0.087, 6.2832], 5° to 360°).
    pub joint_half_range: [f64; 2],
    /// Bodies excluding the world (default: [2, 14]).
    pub bodies: [usize; 2],
    /// Deepest body below the root (root = 0) (default: 4).
    pub max_depth: usize,
    /// Children of one body (default: 3).
    pub max_children: usize,
}

impl Default for DesignBounds {
    fn default() -> Self {
        DesignBounds {
            radius: [0.03, 0.08],
            root_radius: [0.02, 0.4],
            limb_length: [0.04, 1.2],
            gear: [10.0, 400.0],
            joint_half_range: [5f64.to_radians(), 360f64.to_radians()],
            bodies: [2, 14],
            max_depth: 4,
            max_children: 3,
        }
    }
}

impl DesignBounds {
    /// The bounds for a task (custom tasks get the defaults).
    pub fn for_task(task: &tasks::TaskId) -> Self {
        use tasks::TaskKind;
        match task.kind() {
            Some(TaskKind::Ant) => DesignBounds {
                radius: [0.03, 0.10],
                limb_length: [0.04, 1.0],
                bodies: [3, 29],
                max_children: 6,
                ..DesignBounds::default()
            },
            Some(TaskKind::Swimmer) => DesignBounds {
                radius: [0.06, 0.20],
                limb_length: [0.1, 3.0],
                gear: [10.0, 300.0],
                ..DesignBounds::default()
            },
            _ => DesignBounds::default(),
        }
    }

    /// Clamps a value into `[lo, hi]`.
    pub fn clamp(v: f64, range: [f64; 2]) -> f64 {
        v.clamp(range[0], range[1])
    }
}
