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

    /// The bounds as the lines the LLM prompts state (`{design_bounds}`): the same limits
    /// [`crate::edits::check_bounds`] enforces, so a model can meet them in its first answer.
    pub fn describe(&self) -> String {
        let r = |x: [f64; 2]| format!("{} to {} m", x[0], x[1]);
        let [h0, h1] = self.joint_half_range;
        [
            format!(
                "- Bodies (the worldbody itself not counted): {} to {}.",
                self.bodies[0], self.bodies[1]
            ),
            format!(
                "- Depth of the body tree: at most {} levels below the root body.",
                self.max_depth
            ),
            format!("- Child bodies of any one body: at most {}.", self.max_children),
            format!(
                "- Radius of capsule, cylinder and sphere geoms: {} on limbs, {} on the root body.",
                r(self.radius),
                r(self.root_radius)
            ),
            format!(
                "- Length of a limb capsule (fromto end to end, caps excluded): {}.",
                r(self.limb_length)
            ),
            format!("- Motor gear: {} to {}.", self.gear[0], self.gear[1]),
            format!(
                "- Hinge range half-width (half of max - min): {:.0} to {:.0} degrees ({h0:.3} to {h1:.3} rad).",
                h0.to_degrees(),
                h1.to_degrees()
            ),
            "- Every hinge below the root body has a motor; body, joint and actuator names are \
             unique."
                .to_string(),
        ]
        .join("\n")
    }

    /// Clamps a value into `[lo, hi]`.
    pub fn clamp(v: f64, range: [f64; 2]) -> f64 {
        v.clamp(range[0], range[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_states_every_bound_of_the_task() {
        let ant = DesignBounds::for_task(&tasks::TaskKind::Ant.into()).describe();
        for needle in [
            "3 to 29",
            "at most 4 levels",
            "at most 6",
            "0.03 to 0.1 m on limbs",
            "0.02 to 0.4 m on the root",
            "0.04 to 1 m",
            "gear: 10 to 400",
            "5 to 360 degrees (0.087 to 6.283 rad)",
        ] {
            assert!(ant.contains(needle), "{needle:?} missing from:\n{ant}");
        }
        assert!(DesignBounds::default().describe().contains("2 to 14"));
    }
}
