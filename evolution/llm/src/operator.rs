//! [`LlmOperator`]: the coding LLM's mutation and crossover and the critic LLM's critique, each
//! one call that builds the Appendix C prompt from plain data, runs the repair conversation and
//! returns either an accepted child (its XML and whatever the caller's validator made of it) or
//! a [`Rejected`] with every reason. This is all the evolution engine's operator/critic adapters
//! need; they supply the data ([`MorphologyInfo`], history, rollout statistics) and a validator.

use std::sync::Arc;

use crate::client::{CallContext, ChatReply, ChatRequest, LlmClient};
use crate::extract::extract_xml;
use crate::prompts::{Fields, PromptError, PromptKind, PromptSet};
use crate::repair::{Rejected, converse};
use crate::wire::Message;

/// What the prompts say about one morphology.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphologyInfo {
    /// Its MJCF.
    pub xml: String,
    /// Its fitness (locomotion score), `None` if not evaluated.
    pub fitness: Option<f64>,
    /// Its kinematic tree as text (e.g. an indented body/joint list).
    pub structure_tree: String,
    /// The critique it received (its "focus areas"); empty if none.
    pub critic_output: String,
}

/// One earlier candidate, for `{evolution_history}`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HistoryEntry {
    /// Generation it was made in.
    pub generation: u32,
    /// Its id.
    pub id: String,
    /// Operator that made it (`mutate`, `crossover`, `seed`, …).
    pub operator: String,
    /// Parent ids.
    pub parents: Vec<String>,
    /// Its fitness, if it was evaluated.
    pub fitness: Option<f64>,
    /// Why it was rejected, if it was.
    pub rejection_reason: Option<String>,
}

/// `{evolution_history}` text: one line per entry, or "none yet".
pub fn format_history(entries: &[HistoryEntry]) -> String {
    if entries.is_empty() {
        return "none yet".to_string();
    }
    let lines: Vec<String> = entries
        .iter()
        .map(|e| {
            let origin = if e.parents.is_empty() {
                e.operator.clone()
            } else {
                format!("{} of {}", e.operator, e.parents.join(" + "))
            };
            let result = match (&e.rejection_reason, e.fitness) {
                (Some(r), _) => format!("rejected ({r})"),
                (None, Some(f)) => format!("Locomotion Score {}", fmt_fitness(Some(f))),
                (None, None) => "not evaluated".to_string(),
            };
            format!(
                "- generation {}, {} ({origin}): {result}",
                e.generation, e.id
            )
        })
        .collect();
    format!("\n{}", lines.join("\n"))
}

/// Input of one critique.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CriticInput {
    /// The morphology judged (`critic_output` is ignored).
    pub morphology: MorphologyInfo,
    /// The rollout statistics the built-in critic uses, as text (falls, joints at limits,
    /// saturated actuators, drift, contacts).
    pub rollout_statistics: String,
}

/// Labels a call in the log and fixes its sampling seed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CallTag {
    /// Free label, e.g. `generation 3 island 1`.
    pub label: Option<String>,
    /// The individual the call is for: the child it makes, or the design it critiques.
    pub individual: Option<u64>,
    /// Sampling seed for the request.
    pub seed: Option<u64>,
}

impl CallTag {
    fn context(&self, role: &str) -> CallContext {
        CallContext {
            label: self.label.clone(),
            individual: self.individual,
            ..CallContext::new(role)
        }
    }
}

/// A child the coding LLM produced and the validator accepted.
#[derive(Clone, Debug, PartialEq)]
pub struct Accepted<T> {
    /// The extracted MJCF.
    pub xml: String,
    /// What the validator returned for it.
    pub value: T,
    /// Answers it took.
    pub turns: u32,
    /// Why the earlier answers failed.
    pub failures: Vec<String>,
    /// The accepted reply (usage, reasoning).
    pub reply: ChatReply,
}

fn fmt_fitness(f: Option<f64>) -> String {
    match f {
        Some(v) if v.is_finite() => format!("{v:.2}"),
        Some(v) => format!("{v}"),
        None => "not evaluated yet".to_string(),
    }
}

fn or_none(s: &str, none: &str) -> String {
    if s.trim().is_empty() {
        none.to_string()
    } else {
        s.trim().to_string()
    }
}

fn fenced(xml: &str) -> String {
    format!("\n```xml\n{}\n```", xml.trim())
}

/// What a repair turn asks the coding LLM for.
const XML_EXPECTED: &str = "Return only the complete, valid MuJoCo XML.";
/// What a repair turn asks the critic for.
const CRITIC_EXPECTED: &str = "Answer with one concrete suggestion in plain text, without XML.";

/// Mutation, crossover and critique through one client and one prompt set.
#[derive(Clone, Debug)]
pub struct LlmOperator {
    client: Arc<LlmClient>,
    prompts: Arc<PromptSet>,
    task: String,
    design_bounds: String,
}

/// `{design_bounds}` when the caller states none.
const NO_BOUNDS: &str = "(none stated)";

impl LlmOperator {
    /// An operator for `task` (a short description, e.g. "hopper: hop forward as far as
    /// possible", available to every template as `{task}`).
    pub fn new(client: Arc<LlmClient>, prompts: Arc<PromptSet>, task: impl Into<String>) -> Self {
        Self {
            client,
            prompts,
            task: task.into(),
            design_bounds: NO_BOUNDS.to_string(),
        }
    }

    /// The same operator stating `bounds` (the limits the validator enforces, as text) in the
    /// coding prompts' `{design_bounds}`, so the first answer can respect them.
    pub fn with_design_bounds(mut self, bounds: impl Into<String>) -> Self {
        let bounds = bounds.into();
        self.design_bounds = if bounds.trim().is_empty() {
            NO_BOUNDS.to_string()
        } else {
            bounds
        };
        self
    }

    /// The client (its config and call log).
    pub fn client(&self) -> &Arc<LlmClient> {
        &self.client
    }

    fn current_fields(&self, m: &MorphologyInfo) -> Fields {
        Fields::new()
            .with("task", self.task.as_str())
            .with("design_bounds", self.design_bounds.as_str())
            .with("current_xml", fenced(&m.xml))
            .with("current_fitness", fmt_fitness(m.fitness))
            .with(
                "current_structure_tree",
                or_none(&m.structure_tree, "(not available)"),
            )
            .with(
                "current_critic_output",
                or_none(&m.critic_output, "(no critique yet)"),
            )
    }

    fn sampled_fields(&self, mut fields: Fields, index: usize, m: &MorphologyInfo) -> Fields {
        fields.set("sampled_index", index.to_string());
        fields.set("sampled_xml", fenced(&m.xml));
        fields.set("sampled_fitness", fmt_fitness(m.fitness));
        fields.set(
            "sampled_structure_tree",
            or_none(&m.structure_tree, "(not available)"),
        );
        fields.set(
            "sampled_critic_output",
            or_none(&m.critic_output, "(no critique yet)"),
        );
        fields
    }

    fn system(&self, kind: PromptKind) -> Result<Message, PromptError> {
        let fields = Fields::new()
            .with("task", self.task.as_str())
            .with("design_bounds", self.design_bounds.as_str());
        Ok(Message::system(self.prompts.render(kind, &fields)?))
    }

    /// System and user messages for mutating `parent`.
    pub fn mutation_messages(
        &self,
        parent: &MorphologyInfo,
        history: &str,
    ) -> Result<Vec<Message>, PromptError> {
        let fields = self
            .current_fields(parent)
            .with("evolution_history", history);
        Ok(vec![
            self.system(PromptKind::CoderSystem)?,
            Message::user(self.prompts.render(PromptKind::MutationUser, &fields)?),
        ])
    }

    /// System and user messages for crossing `parents[0]` (the current morphology) with the
    /// others (the sampled morphologies).
    pub fn crossover_messages(
        &self,
        parents: &[MorphologyInfo],
        history: &str,
    ) -> Result<Vec<Message>, PromptError> {
        let empty = MorphologyInfo::default();
        let current = parents.first().unwrap_or(&empty);
        let sampled = parents.get(1..).unwrap_or(&[]);
        let mut blocks = Vec::new();
        for (i, m) in sampled.iter().enumerate() {
            let f = self.sampled_fields(Fields::new().with("task", self.task.as_str()), i + 1, m);
            blocks.push(
                self.prompts
                    .render(PromptKind::SampledMorphology, &f)?
                    .trim_end()
                    .to_string(),
            );
        }
        let mut fields = self.current_fields(current);
        if let Some(first) = sampled.first() {
            fields = self.sampled_fields(fields, 1, first);
        }
        fields.set("sampled_morphologies", blocks.join("\n\n"));
        fields.set("sampled_count", sampled.len().to_string());
        fields.set("evolution_history", history);
        Ok(vec![
            self.system(PromptKind::CoderSystem)?,
            Message::user(self.prompts.render(PromptKind::CrossoverUser, &fields)?),
        ])
    }

    /// System and user messages for critiquing a morphology.
    pub fn critic_messages(&self, input: &CriticInput) -> Result<Vec<Message>, PromptError> {
        let fields = self.current_fields(&input.morphology).with(
            "rollout_statistics",
            or_none(&input.rollout_statistics, "(not available)"),
        );
        Ok(vec![
            self.system(PromptKind::CriticSystem)?,
            Message::user(self.prompts.render(PromptKind::CriticUser, &fields)?),
        ])
    }

    fn ask_xml<T, E: std::fmt::Display>(
        &self,
        role: &str,
        messages: Result<Vec<Message>, PromptError>,
        tag: &CallTag,
        mut validate: impl FnMut(&str) -> Result<T, E>,
    ) -> Result<Accepted<T>, Rejected> {
        let messages = messages.map_err(|e| Rejected {
            reasons: vec![format!("prompt: {e}")],
            turns: 0,
            llm_error: None,
        })?;
        let ctx = tag.context(role);
        let request = ChatRequest {
            seed: tag.seed,
            ..ChatRequest::new(messages)
        };
        let done = converse(
            &self.client,
            &self.prompts,
            request,
            &ctx,
            XML_EXPECTED,
            |reply| {
                let xml = extract_xml(&reply.answer).map_err(|e| e.to_string())?;
                let value = validate(&xml).map_err(|e| e.to_string())?;
                Ok::<_, String>((xml, value))
            },
        )?;
        let (xml, value) = done.value;
        Ok(Accepted {
            xml,
            value,
            turns: done.turns,
            failures: done.failures,
            reply: done.reply,
        })
    }

    /// Ask the coding LLM for a mutation of `parent`; `validate` checks the extracted XML
    /// (parse, tree checks, stability rollout…) and returns the reason when it fails, which is
    /// sent back in a repair turn.
    pub fn mutate<T, E: std::fmt::Display>(
        &self,
        parent: &MorphologyInfo,
        history: &str,
        tag: &CallTag,
        validate: impl FnMut(&str) -> Result<T, E>,
    ) -> Result<Accepted<T>, Rejected> {
        self.ask_xml(
            "mutate",
            self.mutation_messages(parent, history),
            tag,
            validate,
        )
    }

    /// Ask the coding LLM for a crossover of `parents` (at least two; `parents[0]` is the
    /// current morphology); `validate` as for [`LlmOperator::mutate`].
    pub fn crossover<T, E: std::fmt::Display>(
        &self,
        parents: &[MorphologyInfo],
        history: &str,
        tag: &CallTag,
        validate: impl FnMut(&str) -> Result<T, E>,
    ) -> Result<Accepted<T>, Rejected> {
        if parents.len() < 2 {
            return Err(Rejected {
                reasons: vec![format!(
                    "crossover needs at least two parents, got {}",
                    parents.len()
                )],
                turns: 0,
                llm_error: None,
            });
        }
        self.ask_xml(
            "crossover",
            self.crossover_messages(parents, history),
            tag,
            validate,
        )
    }

    /// Ask the critic LLM for the focus areas of a morphology: its answer without reasoning,
    /// cut to `critic_max_chars`. An empty answer is repaired like invalid XML.
    pub fn critique(&self, input: &CriticInput, tag: &CallTag) -> Result<String, Rejected> {
        let messages = self.critic_messages(input).map_err(|e| Rejected {
            reasons: vec![format!("prompt: {e}")],
            turns: 0,
            llm_error: None,
        })?;
        let config = self.client.config();
        let ctx = tag.context("critic");
        let request = ChatRequest {
            model: Some(config.critic_model().to_string()),
            seed: tag.seed,
            ..ChatRequest::new(messages)
        };
        let max_chars = config.critic_max_chars;
        let done = converse(
            &self.client,
            &self.prompts,
            request,
            &ctx,
            CRITIC_EXPECTED,
            |reply| {
                let text = reply.answer.trim();
                if text.is_empty() {
                    return Err("the critique was empty");
                }
                Ok(match text.char_indices().nth(max_chars) {
                    Some((cut, _)) => format!("{}…", &text[..cut]),
                    None => text.to_string(),
                })
            },
        )?;
        Ok(done.value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::LlmConfig;

    fn op() -> LlmOperator {
        let client =
            LlmClient::with_key(LlmConfig::new("http://127.0.0.1:9/v1", "m"), None).unwrap();
        LlmOperator::new(
            Arc::new(client),
            Arc::new(PromptSet::builtin().unwrap()),
            "hopper",
        )
    }

    fn morph(name: &str, fitness: f64) -> MorphologyInfo {
        MorphologyInfo {
            xml: format!("<mujoco model=\"{name}\"/>"),
            fitness: Some(fitness),
            structure_tree: format!("torso-{name}"),
            critic_output: format!("focus-{name}"),
        }
    }

    #[test]
    fn mutation_prompt_carries_every_field() {
        let msgs = op().mutation_messages(&morph("a", 12.345), "HIST").unwrap();
        assert_eq!(msgs.len(), 2);
        assert!(msgs[0].content.starts_with("You are an expert in robotics"));
        let user = &msgs[1].content;
        for needle in [
            "```xml\n<mujoco model=\"a\"/>\n```",
            "Locomotion Score: 12.35",
            "torso-a",
            "focus-a",
            "HIST",
        ] {
            assert!(user.contains(needle), "missing {needle:?} in {user}");
        }
        assert!(!user.contains('{'), "unfilled field in {user}");
    }

    #[test]
    fn crossover_prompt_lists_every_sampled_parent() {
        let msgs = op()
            .crossover_messages(&[morph("a", 1.0), morph("b", 2.0), morph("c", 3.0)], "H")
            .unwrap();
        let user = &msgs[1].content;
        assert_eq!(
            user.matches("Sampled Morphology Information").count(),
            2,
            "{user}"
        );
        for needle in [
            "model=\"a\"",
            "model=\"b\"",
            "model=\"c\"",
            "focus-b",
            "torso-c",
            "Score: 3.00",
        ] {
            assert!(user.contains(needle), "missing {needle:?}");
        }
        let rejected = op()
            .crossover(&[morph("a", 1.0)], "", &CallTag::default(), |_| {
                Ok::<(), String>(())
            })
            .unwrap_err();
        assert!(rejected.reasons[0].contains("at least two parents"));
    }

    #[test]
    fn critic_prompt_and_history_format() {
        let input = CriticInput {
            morphology: morph("a", 5.0),
            rollout_statistics: "fell at t=0.4 s".into(),
        };
        let msgs = op().critic_messages(&input).unwrap();
        assert!(
            msgs[0]
                .content
                .starts_with("You are a robotics expert acting as a critic")
        );
        for needle in [
            "Task: hopper",
            "model=\"a\"",
            "Score: 5.00",
            "torso-a",
            "fell at t=0.4 s",
        ] {
            assert!(msgs[1].content.contains(needle), "missing {needle:?}");
        }
        assert_eq!(format_history(&[]), "none yet");
        let h = format_history(&[
            HistoryEntry {
                generation: 1,
                id: "#3".into(),
                operator: "mutate".into(),
                parents: vec!["#1".into()],
                fitness: Some(10.0),
                rejection_reason: None,
            },
            HistoryEntry {
                generation: 1,
                id: "#4".into(),
                operator: "crossover".into(),
                parents: vec!["#1".into(), "#2".into()],
                fitness: None,
                rejection_reason: Some("unstable".into()),
            },
        ]);
        assert!(
            h.contains("- generation 1, #3 (mutate of #1): Locomotion Score 10.00"),
            "{h}"
        );
        assert!(
            h.contains("#4 (crossover of #1 + #2): rejected (unstable)"),
            "{h}"
        );
    }
}
