//! Pulling the MJCF document out of a model's answer: the last fenced block that holds one
//! (```` ```xml ```` preferred), else the raw text; within either, the last complete
//! `<mujoco …>…</mujoco>`. The errors are phrased so they can go straight back to the model in a
//! repair turn.

use thiserror::Error;

/// Why no MJCF document could be taken from an answer.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum ExtractError {
    /// The answer (after removing reasoning) is empty.
    #[error("the answer was empty; reply with the complete MuJoCo XML")]
    Empty,
    /// No `<mujoco` element in the answer.
    #[error(
        "no <mujoco>…</mujoco> document was found in the answer (it begins: \"{snippet}\"); \
         reply with the complete MuJoCo XML, starting with <mujoco"
    )]
    NotFound {
        /// The beginning of the answer, control characters escaped.
        snippet: String,
    },
    /// `<mujoco` opened but never closed: usually output cut off at the token limit.
    #[error(
        "the <mujoco> element is never closed (no </mujoco>), so the XML is incomplete; \
         reply with the whole document"
    )]
    Unclosed,
}

/// Languages of fenced blocks that are preferred when several blocks hold a document.
const XML_LANGS: &[&str] = &["xml", "mjcf", "mujoco"];

const OPEN: &str = "<mujoco";
const CLOSE: &str = "</mujoco>";

/// A fenced code block: its info string (lower-cased first word) and body.
struct Fence<'a> {
    lang: String,
    body: &'a str,
}

/// All ```` ``` ```` / `~~~` fenced blocks of `text`; an unclosed last block runs to the end.
fn fences(text: &str) -> Vec<Fence<'_>> {
    let mut out = Vec::new();
    let mut open: Option<(String, &str, usize)> = None; // (lang, marker, body start)
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        match &open {
            None => {
                for marker in ["```", "~~~"] {
                    if let Some(info) = trimmed.strip_prefix(marker) {
                        let lang = info.split_whitespace().next().unwrap_or("");
                        open = Some((lang.to_ascii_lowercase(), marker, offset + line.len()));
                        break;
                    }
                }
            }
            Some((lang, marker, start)) => {
                if trimmed.starts_with(marker) {
                    out.push(Fence {
                        lang: lang.clone(),
                        body: &text[*start..offset],
                    });
                    open = None;
                }
            }
        }
        offset += line.len();
    }
    if let Some((lang, _, start)) = open {
        out.push(Fence {
            lang,
            body: &text[start.min(text.len())..],
        });
    }
    out
}

/// Byte offset of the last `<mujoco` (followed by whitespace, `>` or `/`) before `limit`.
fn last_open_before(text: &str, limit: usize) -> Option<usize> {
    let mut search = &text[..limit];
    while let Some(pos) = search.rfind(OPEN) {
        let next = text[pos + OPEN.len()..].chars().next();
        if matches!(next, Some(c) if c.is_whitespace() || c == '>' || c == '/') {
            return Some(pos);
        }
        search = &search[..pos];
    }
    None
}

/// The last complete `<mujoco …>…</mujoco>` in `text`.
fn raw_document(text: &str) -> Result<&str, ExtractError> {
    match text.rfind(CLOSE) {
        Some(close) => match last_open_before(text, close) {
            Some(open) => Ok(&text[open..close + CLOSE.len()]),
            None => Err(not_found(text)),
        },
        None if last_open_before(text, text.len()).is_some() => Err(ExtractError::Unclosed),
        None => Err(not_found(text)),
    }
}

fn not_found(text: &str) -> ExtractError {
    let snippet: String = text
        .trim()
        .chars()
        .take(80)
        .flat_map(char::escape_debug)
        .collect();
    ExtractError::NotFound { snippet }
}

/// The MJCF document in `answer` (an answer with reasoning already removed, see
/// [`crate::split_thinking`]).
pub fn extract_xml(answer: &str) -> Result<String, ExtractError> {
    if answer.trim().is_empty() {
        return Err(ExtractError::Empty);
    }
    let blocks = fences(answer);
    let holding: Vec<&Fence> = blocks.iter().filter(|f| f.body.contains(OPEN)).collect();
    let chosen = holding
        .iter()
        .rev()
        .find(|f| XML_LANGS.contains(&f.lang.as_str()))
        .or_else(|| holding.last());
    let doc = match chosen {
        Some(block) => raw_document(block.body)?,
        None => raw_document(answer)?,
    };
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "<mujoco model=\"h\"><worldbody/></mujoco>";

    #[test]
    fn raw_fenced_and_preferred_fence() {
        assert_eq!(extract_xml(DOC).unwrap(), DOC);
        assert_eq!(extract_xml(&format!("Here:\n{DOC}\nDone.")).unwrap(), DOC);
        let fenced = format!("Sure!\n```xml\n<?xml version=\"1.0\"?>\n{DOC}\n```\nbye");
        assert_eq!(extract_xml(&fenced).unwrap(), DOC);
        let two = format!(
            "```\n<mujoco model=\"old\"></mujoco>\n```\n```xml\n{DOC}\n```\n```python\nx=1\n```"
        );
        assert_eq!(extract_xml(&two).unwrap(), DOC);
        // Two raw documents: the last complete one wins; <mujocoX is not an opening tag.
        let raw2 = format!("<mujoco model=\"a\"></mujoco> then <mujocox> {DOC}");
        assert_eq!(extract_xml(&raw2).unwrap(), DOC);
    }

    #[test]
    fn errors_name_the_problem() {
        assert_eq!(extract_xml("  "), Err(ExtractError::Empty));
        assert_eq!(
            extract_xml("```xml\n<mujoco model=\"a\"><worldbody>"),
            Err(ExtractError::Unclosed)
        );
        let err = extract_xml("def f():\n\treturn 1").unwrap_err();
        assert!(err.to_string().contains("def f():\\n\\treturn 1"), "{err}");
        assert!(matches!(
            extract_xml("<robot></robot>"),
            Err(ExtractError::NotFound { .. })
        ));
    }
}
