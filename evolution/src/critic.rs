//! Critics: textual feedback on a design that names one concrete change (the paper's
//! "text-based gradient guidance", §4.2). The built-in [`HeuristicCritic`] reads the rollout
//! statistics; an LLM critic plugs into the same [`Critic`] trait.

use mjcf::Model;

use crate::individual::Individual;

/// A machine-readable form of the suggested change, so the built-in operator can follow it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Focus {
    /// Make this body's limb longer.
    LengthenLimb {
        /// Body name.
        body: String,
    },
    /// Make this body's limb shorter.
    ShortenLimb {
        /// Body name.
        body: String,
    },
    /// Make this body's limb thicker.
    ThickenLimb {
        /// Body name.
        body: String,
    },
    /// Widen this joint's range.
    WidenJointRange {
        /// Joint name.
        joint: String,
    },
    /// Raise the gear of the motor on this joint.
    RaiseGear {
        /// Joint name.
        joint: String,
    },
    /// Add a segment (body, hinge, motor) below this body.
    AddSegment {
        /// Body name.
        body: String,
    },
    /// Remove this body (a leaf) with its joint and motor.
    RemoveSegment {
        /// Body name.
        body: String,
    },
    /// Add a mirrored pair of limbs to the root.
    AddMirroredPair,
}

/// A critique: the text shown to people and LLMs, and the change it names.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Critique {
    /// The feedback, one or two sentences ending in one concrete change.
    pub text: String,
    /// The change, when the critic names one the built-in operator can apply.
    pub focus: Option<Focus>,
}

/// What a critic sees.
#[derive(Debug, Clone, Copy)]
pub struct CritiqueInput<'a> {
    /// The evaluated individual (fitness, stats, XML, tree text).
    pub individual: &'a Individual,
    /// Its compiled model, when it parsed.
    pub model: Option<&'a Model>,
    /// The task.
    pub task: &'a tasks::TaskId,
}

/// Something that critiques evaluated designs.
pub trait Critic: Send + Sync {
    /// A short name for logs (`heuristic`, `llm`).
    fn name(&self) -> &str;
    /// The critique of one evaluated design (`None` when there is nothing to go on).
    fn critique(&self, input: &CritiqueInput<'_>) -> Option<Critique>;
}

/// The built-in critic: rules over the rollout statistics, most severe problem first.
#[derive(Debug, Clone, Default)]
pub struct HeuristicCritic;

fn pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

impl Critic for HeuristicCritic {
    fn name(&self) -> &str {
        "heuristic"
    }

    fn critique(&self, input: &CritiqueInput<'_>) -> Option<Critique> {
        let stats = input.individual.stats.as_ref()?;
        let model = input.model?;
        if model.nbody() < 2 {
            return None;
        }
        let root = model.bodies[1].name.clone();
        let is_leaf = |name: &str| {
            model
                .body_id(name)
                .is_some_and(|b| model.bodies[b].children.is_empty())
        };
        let contact_of = |name: &str| {
            stats
                .contacts
                .iter()
                .find(|c| c.body == name)
                .map_or(0.0, |c| c.share)
        };
        let mut limbs: Vec<&crate::stats::ContactStat> =
            stats.contacts.iter().filter(|c| c.body != root).collect();
        limbs.sort_by(|a, b| b.share.total_cmp(&a.share).then(a.body.cmp(&b.body)));
        let busiest = limbs.first().map(|c| c.body.clone());

        // 1. falls early
        if stats.terminated && stats.steps * 2 < stats.horizon.max(1) {
            let root_contact = contact_of(&root);
            if root_contact > 0.2
                && let Some(leg) = busiest.clone()
            {
                return Some(Critique {
                    text: format!(
                        "The robot falls after {} of {} steps and its torso `{root}` touches the ground {} of the time: \
                         the legs are too short to hold it up. Lengthen the limb of body `{leg}` by about 20%.",
                        stats.steps,
                        stats.horizon,
                        pct(root_contact)
                    ),
                    focus: Some(Focus::LengthenLimb { body: leg }),
                });
            }
            if let Some(leg) = busiest.clone().filter(|b| is_leaf(b)) {
                return Some(Critique {
                    text: format!(
                        "The robot falls after {} of {} steps: its support is too narrow. \
                         Add a foot segment with its own hinge and motor below body `{leg}`.",
                        stats.steps, stats.horizon
                    ),
                    focus: Some(Focus::AddSegment { body: leg }),
                });
            }
            return Some(Critique {
                text: format!(
                    "The robot falls after {} of {} steps: the torso `{root}` is top-heavy. \
                     Shorten the torso limb by about 15% to lower the centre of mass.",
                    stats.steps, stats.horizon
                ),
                focus: Some(Focus::ShortenLimb { body: root }),
            });
        }
        // 2. saturated motors
        if let Some(a) = stats
            .actuators
            .iter()
            .filter(|a| a.saturated > 0.5)
            .max_by(|a, b| a.saturated.total_cmp(&b.saturated))
        {
            let gear = model
                .actuators
                .iter()
                .find(|x| model.joints.get(x.joint).is_some_and(|j| j.name == a.joint))
                .map_or(0.0, |x| x.gear[0]);
            return Some(Critique {
                text: format!(
                    "The motor on joint `{}` is saturated {} of the time: it lacks torque. \
                     Raise its gear from {:.0} to about {:.0}.",
                    a.joint,
                    pct(a.saturated),
                    gear,
                    gear * 1.3
                ),
                focus: Some(Focus::RaiseGear {
                    joint: a.joint.clone(),
                }),
            });
        }
        // 3. joints pinned at a limit
        if let Some(j) = stats
            .joints
            .iter()
            .filter(|j| j.at_limit > 0.3)
            .max_by(|a, b| a.at_limit.total_cmp(&b.at_limit))
        {
            let range = model
                .joint_id(&j.name)
                .map_or([0.0, 0.0], |i| model.joints[i].range);
            return Some(Critique {
                text: format!(
                    "Joint `{}` sits at a limit {} of the time: its range [{:.0}°, {:.0}°] is too tight. \
                     Widen it by about 30%.",
                    j.name,
                    pct(j.at_limit),
                    range[0].to_degrees(),
                    range[1].to_degrees()
                ),
                focus: Some(Focus::WidenJointRange {
                    joint: j.name.clone(),
                }),
            });
        }
        // 4. sideways drift
        if stats.lateral.abs() > 0.3 && stats.lateral.abs() > 0.5 * stats.forward.abs() {
            return Some(Critique {
                text: format!(
                    "The robot drifts {:.2} m sideways for {:.2} m forward: its gait is asymmetric. \
                     Add a mirrored pair of limbs to the torso.",
                    stats.lateral, stats.forward
                ),
                focus: Some(Focus::AddMirroredPair),
            });
        }
        // 5. a leaf limb that never reaches the ground
        if let Some(idle) = limbs
            .iter()
            .rev()
            .find(|c| c.share < 0.02 && is_leaf(&c.body))
        {
            return Some(Critique {
                text: format!(
                    "Limb `{}` never touches the ground and only adds mass. Lengthen it by about 20% so it \
                     reaches the ground and pushes.",
                    idle.body
                ),
                focus: Some(Focus::LengthenLimb {
                    body: idle.body.clone(),
                }),
            });
        }
        // 6. it works: push the stride
        let leg = busiest.unwrap_or(root);
        Some(Critique {
            text: format!(
                "The gait is stable ({} of {} steps, {:.2} m). Limb `{leg}` carries most ground contact ({}); \
                 lengthen it by about 15% for a longer stride.",
                stats.steps,
                stats.horizon,
                stats.distance,
                pct(contact_of(&leg))
            ),
            focus: Some(Focus::LengthenLimb { body: leg }),
        })
    }
}
