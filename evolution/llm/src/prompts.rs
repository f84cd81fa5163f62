//! Prompt templates: the paper's Appendix C system and user messages with named `{field}`s.
//!
//! The defaults are the files in `assets/prompts/`, embedded at compile time; a directory of
//! replacements (`--prompts DIR`) may override any of them by file name. A template is checked
//! when it is loaded (every `{field}` must be one its kind knows, so a typo fails at start-up,
//! not in generation 5) and when it is rendered (every field it uses must be given). Values are
//! substituted in one pass, so braces inside an XML value are never read as fields. `{{` and
//! `}}` stand for literal braces.

use std::collections::BTreeMap;
use std::path::Path;

use thiserror::Error;

/// A template problem; each names the template and the field or position.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum PromptError {
    /// Rendering needs a field nobody provided.
    #[error("prompt template {template}: field {{{field}}} was not provided")]
    MissingField {
        /// Template file name.
        template: String,
        /// The field.
        field: String,
    },
    /// The template uses a field its kind does not have.
    #[error(
        "prompt template {template}: unknown field {{{field}}}; this template knows: {allowed}"
    )]
    UnknownField {
        /// Template file name.
        template: String,
        /// The field.
        field: String,
        /// The fields it may use.
        allowed: String,
    },
    /// A `{` or `}` that is neither a field nor an escape.
    #[error(
        "prompt template {template}, line {line}: stray {brace:?} (fields look like {{name}}; \
         write {{{{ or }}}} for a literal brace)"
    )]
    StrayBrace {
        /// Template file name.
        template: String,
        /// 1-based line.
        line: usize,
        /// The brace.
        brace: char,
    },
    /// A file in a prompts directory could not be read.
    #[error("prompt file {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// A `.txt` file in a prompts directory that is no known template (likely a misspelling).
    #[error("prompt file {path} is not a known template; expected one of: {expected}")]
    UnknownFile {
        /// The file.
        path: String,
        /// The known file names.
        expected: String,
    },
}

/// The templates MorphoGen uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PromptKind {
    /// Coding LLM system message (Appendix C).
    CoderSystem,
    /// Coding LLM user message for a mutation of one parent.
    MutationUser,
    /// Coding LLM user message for a crossover of several parents.
    CrossoverUser,
    /// One sampled parent inside [`PromptKind::CrossoverUser`]'s `{sampled_morphologies}`.
    SampledMorphology,
    /// Critic LLM system message (Appendix C).
    CriticSystem,
    /// Critic LLM user message.
    CriticUser,
    /// The repair turn sent after an answer failed validation.
    RepairUser,
}

const CURRENT: &[&str] = &[
    "current_xml",
    "current_fitness",
    "current_structure_tree",
    "current_critic_output",
];
const SAMPLED: &[&str] = &[
    "sampled_index",
    "sampled_xml",
    "sampled_fitness",
    "sampled_structure_tree",
    "sampled_critic_output",
];

impl PromptKind {
    /// Every kind.
    pub const ALL: [PromptKind; 7] = [
        PromptKind::CoderSystem,
        PromptKind::MutationUser,
        PromptKind::CrossoverUser,
        PromptKind::SampledMorphology,
        PromptKind::CriticSystem,
        PromptKind::CriticUser,
        PromptKind::RepairUser,
    ];

    /// File name in `assets/prompts/` or a `--prompts` directory.
    pub fn file_name(self) -> &'static str {
        match self {
            PromptKind::CoderSystem => "coder_system.txt",
            PromptKind::MutationUser => "mutation_user.txt",
            PromptKind::CrossoverUser => "crossover_user.txt",
            PromptKind::SampledMorphology => "sampled_morphology.txt",
            PromptKind::CriticSystem => "critic_system.txt",
            PromptKind::CriticUser => "critic_user.txt",
            PromptKind::RepairUser => "repair_user.txt",
        }
    }

    /// The fields a template of this kind may use.
    pub fn allowed_fields(self) -> Vec<&'static str> {
        let mut fields: Vec<&'static str> = match self {
            PromptKind::CoderSystem => vec!["design_bounds"],
            PromptKind::CriticSystem => vec![],
            PromptKind::MutationUser => [CURRENT, &["evolution_history", "design_bounds"]].concat(),
            PromptKind::CrossoverUser => [
                CURRENT,
                SAMPLED,
                &[
                    "sampled_morphologies",
                    "sampled_count",
                    "evolution_history",
                    "design_bounds",
                ],
            ]
            .concat(),
            PromptKind::SampledMorphology => SAMPLED.to_vec(),
            PromptKind::CriticUser => [CURRENT, &["task", "rollout_statistics"]].concat(),
            PromptKind::RepairUser => vec![
                "failure_reason",
                "attempt",
                "max_attempts",
                "expected_output",
            ],
        };
        if self != PromptKind::RepairUser {
            fields.push("task");
        }
        fields.sort_unstable();
        fields.dedup();
        fields
    }

    /// The built-in text (from `assets/prompts/`).
    pub fn builtin_text(self) -> &'static str {
        match self {
            PromptKind::CoderSystem => include_str!("../../../assets/prompts/coder_system.txt"),
            PromptKind::MutationUser => include_str!("../../../assets/prompts/mutation_user.txt"),
            PromptKind::CrossoverUser => include_str!("../../../assets/prompts/crossover_user.txt"),
            PromptKind::SampledMorphology => {
                include_str!("../../../assets/prompts/sampled_morphology.txt")
            }
            PromptKind::CriticSystem => include_str!("../../../assets/prompts/critic_system.txt"),
            PromptKind::CriticUser => include_str!("../../../assets/prompts/critic_user.txt"),
            PromptKind::RepairUser => include_str!("../../../assets/prompts/repair_user.txt"),
        }
    }
}

/// Named values for rendering.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Fields(BTreeMap<String, String>);

impl Fields {
    /// No fields.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set `name` to `value` (builder style).
    pub fn with(mut self, name: &str, value: impl Into<String>) -> Self {
        self.set(name, value);
        self
    }

    /// Set `name` to `value`.
    pub fn set(&mut self, name: &str, value: impl Into<String>) {
        self.0.insert(name.to_string(), value.into());
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.0.get(name).map(String::as_str)
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Piece {
    Text(String),
    Field(String),
}

/// A parsed template.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Template {
    name: String,
    pieces: Vec<Piece>,
}

fn is_field_char(c: char) -> bool {
    c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'
}

impl Template {
    /// Parse `text`; `name` is used in error messages.
    pub fn parse(name: &str, text: &str) -> Result<Self, PromptError> {
        let stray = |pos: usize, brace| PromptError::StrayBrace {
            template: name.to_string(),
            line: text[..pos].matches('\n').count() + 1,
            brace,
        };
        let mut pieces = Vec::new();
        let mut lit = String::new();
        let mut rest = text;
        while let Some(i) = rest.find(['{', '}']) {
            let pos = text.len() - rest.len() + i;
            lit.push_str(&rest[..i]);
            let tail = &rest[i..];
            if let Some(after) = tail.strip_prefix("{{") {
                lit.push('{');
                rest = after;
            } else if let Some(after) = tail.strip_prefix("}}") {
                lit.push('}');
                rest = after;
            } else if tail.starts_with('}') {
                return Err(stray(pos, '}'));
            } else {
                let body = &tail[1..];
                let end = body.find('}').ok_or_else(|| stray(pos, '{'))?;
                let field = &body[..end];
                if field.is_empty() || !field.chars().all(is_field_char) {
                    return Err(stray(pos, '{'));
                }
                if !lit.is_empty() {
                    pieces.push(Piece::Text(std::mem::take(&mut lit)));
                }
                pieces.push(Piece::Field(field.to_string()));
                rest = &body[end + 1..];
            }
        }
        lit.push_str(rest);
        if !lit.is_empty() {
            pieces.push(Piece::Text(lit));
        }
        Ok(Self {
            name: name.to_string(),
            pieces,
        })
    }

    /// Parse `text` as a template of `kind`, rejecting fields the kind does not know.
    pub fn parse_kind(kind: PromptKind, name: &str, text: &str) -> Result<Self, PromptError> {
        let template = Self::parse(name, text)?;
        let allowed = kind.allowed_fields();
        if let Some(field) = template
            .fields()
            .into_iter()
            .find(|f| !allowed.contains(&f.as_str()))
        {
            return Err(PromptError::UnknownField {
                template: name.to_string(),
                field,
                allowed: allowed
                    .iter()
                    .map(|f| format!("{{{f}}}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        Ok(template)
    }

    /// The template's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The distinct fields it uses, in order of first use.
    pub fn fields(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for p in &self.pieces {
            if let Piece::Field(f) = p
                && !out.contains(f)
            {
                out.push(f.clone());
            }
        }
        out
    }

    /// Substitute `values`; a field that is not given is an error naming it.
    pub fn render(&self, values: &Fields) -> Result<String, PromptError> {
        let mut out = String::new();
        for p in &self.pieces {
            match p {
                Piece::Text(t) => out.push_str(t),
                Piece::Field(f) => {
                    out.push_str(values.get(f).ok_or_else(|| PromptError::MissingField {
                        template: self.name.clone(),
                        field: f.clone(),
                    })?)
                }
            }
        }
        Ok(out)
    }
}

/// One template per [`PromptKind`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PromptSet {
    templates: BTreeMap<PromptKind, Template>,
}

impl PromptSet {
    /// The built-in templates (the `assets/prompts/` files compiled in).
    pub fn builtin() -> Result<Self, PromptError> {
        let mut templates = BTreeMap::new();
        for kind in PromptKind::ALL {
            templates.insert(
                kind,
                Template::parse_kind(kind, kind.file_name(), kind.builtin_text())?,
            );
        }
        Ok(Self { templates })
    }

    /// The built-in templates, with every file of `dir` named like a template replacing it.
    /// Any other `.txt` file in `dir` is an error (a misspelt template would otherwise be
    /// silently ignored); other files are ignored.
    pub fn load_dir(dir: &Path) -> Result<Self, PromptError> {
        let io = |path: &Path, e: std::io::Error| PromptError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let mut set = Self::builtin()?;
        let entries = std::fs::read_dir(dir).map_err(|e| io(dir, e))?;
        let expected = PromptKind::ALL.map(PromptKind::file_name).join(", ");
        let mut paths: Vec<_> = entries
            .map(|e| e.map(|e| e.path()).map_err(|err| io(dir, err)))
            .collect::<Result<_, _>>()?;
        paths.sort();
        for path in paths {
            if path.extension().and_then(|e| e.to_str()) != Some("txt") {
                continue;
            }
            let file = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let kind = PromptKind::ALL
                .into_iter()
                .find(|k| k.file_name() == file)
                .ok_or_else(|| PromptError::UnknownFile {
                    path: path.display().to_string(),
                    expected: expected.clone(),
                })?;
            let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
            set.templates.insert(
                kind,
                Template::parse_kind(kind, &path.display().to_string(), &text)?,
            );
        }
        Ok(set)
    }

    /// The template of `kind`.
    pub fn get(&self, kind: PromptKind) -> &Template {
        // Every constructor fills all kinds.
        &self.templates[&kind]
    }

    /// Render the template of `kind`.
    pub fn render(&self, kind: PromptKind, values: &Fields) -> Result<String, PromptError> {
        self.get(kind).render(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_templates_parse_and_use_the_paper_fields() {
        let set = PromptSet::builtin().unwrap();
        assert_eq!(
            set.get(PromptKind::MutationUser).fields(),
            [
                "current_xml",
                "current_fitness",
                "current_structure_tree",
                "current_critic_output",
                "evolution_history"
            ]
        );
        assert!(
            set.get(PromptKind::CrossoverUser)
                .fields()
                .contains(&"sampled_morphologies".to_string())
        );
        assert_eq!(set.get(PromptKind::CoderSystem).fields(), ["design_bounds"]);
        let system = set
            .render(
                PromptKind::CoderSystem,
                &Fields::new().with("design_bounds", "- at most 14 bodies"),
            )
            .unwrap();
        assert!(system.contains("MuJoCo XML") && system.contains("- at most 14 bodies"));
    }

    #[test]
    fn render_substitutes_once_and_names_missing_fields() {
        let t = Template::parse("t", "a {x} b {{literal}} {y}").unwrap();
        let out = t
            .render(&Fields::new().with("x", "{y}").with("y", "<mujoco/>"))
            .unwrap();
        assert_eq!(out, "a {y} b {literal} <mujoco/>");
        let err = t.render(&Fields::new().with("x", "1")).unwrap_err();
        assert_eq!(
            err.to_string(),
            "prompt template t: field {y} was not provided"
        );
    }

    #[test]
    fn bad_templates_are_rejected_with_their_position() {
        let err = Template::parse("t", "ok\n{\"json\": 1}").unwrap_err();
        assert!(
            matches!(
                err,
                PromptError::StrayBrace {
                    line: 2,
                    brace: '{',
                    ..
                }
            ),
            "{err}"
        );
        assert!(matches!(
            Template::parse("t", "a } b"),
            Err(PromptError::StrayBrace { brace: '}', .. })
        ));
        assert!(matches!(
            Template::parse("t", "a {open"),
            Err(PromptError::StrayBrace { .. })
        ));
        let err = Template::parse_kind(PromptKind::MutationUser, "m", "{current_critic_ouput}")
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("unknown field {current_critic_ouput}"),
            "{err}"
        );
    }
}
