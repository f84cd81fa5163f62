//! Separating a model's reasoning from its answer when the server left the reasoning inside
//! `content`: `<think>…</think>` and the variants seen in the wild (`<thinking>`,
//! `<reasoning>`, `<thought>`, Kimi's `◁think▷`), a lone closing tag (Qwen3.5 and DeepSeek-R1
//! put the opening tag in the prompt), a truncated unclosed block, and gpt-oss harmony channels.

/// Opening and closing tags of reasoning blocks (matched ASCII-case-insensitively).
const TAGS: &[(&str, &str)] = &[
    ("<think>", "</think>"),
    ("<thinking>", "</thinking>"),
    ("<reasoning>", "</reasoning>"),
    ("<thought>", "</thought>"),
    ("◁think▷", "◁/think▷"),
];

/// gpt-oss harmony: the answer follows the last `final` channel marker.
const HARMONY_FINAL: &str = "<|channel|>final<|message|>";
/// Harmony end-of-message markers trimmed from the answer.
const HARMONY_ENDS: &[&str] = &["<|return|>", "<|end|>", "<|call|>"];

/// An answer with its reasoning taken out.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SplitAnswer {
    /// What the model answered, trimmed.
    pub answer: String,
    /// The reasoning that was removed (empty if none), trimmed.
    pub thought: String,
}

/// Last byte range `(start, end)` of any of `needles` in `hay` (ASCII-case-insensitive).
fn rfind_any(
    hay_lower: &str,
    needles: impl Iterator<Item = &'static str>,
) -> Option<(usize, usize)> {
    needles
        .filter_map(|n| hay_lower.rfind(n).map(|s| (s, s + n.len())))
        .max_by_key(|&(_, end)| end)
}

/// First byte range of any of `needles` in `hay` (ASCII-case-insensitive).
fn find_any(
    hay_lower: &str,
    needles: impl Iterator<Item = &'static str>,
) -> Option<(usize, usize)> {
    needles
        .filter_map(|n| hay_lower.find(n).map(|s| (s, s + n.len())))
        .min_by_key(|&(start, _)| start)
}

/// Strip reasoning out of `content`.
///
/// - harmony: everything after the last `<|channel|>final<|message|>` is the answer;
/// - a closing tag anywhere: everything up to and including the **last** one is reasoning
///   (this covers complete blocks and a lone `</think>`);
/// - an opening tag with no closing tag (the model ran out of tokens while thinking): the text
///   before it is the answer, the rest is reasoning;
/// - otherwise the whole content is the answer.
pub fn split_thinking(content: &str) -> SplitAnswer {
    let lower = content.to_ascii_lowercase();
    if let Some(pos) = lower.rfind(HARMONY_FINAL) {
        let mut answer = &content[pos + HARMONY_FINAL.len()..];
        for end in HARMONY_ENDS {
            if let Some(cut) = answer.find(end) {
                answer = &answer[..cut];
            }
        }
        return SplitAnswer {
            answer: answer.trim().to_string(),
            thought: content[..pos].trim().to_string(),
        };
    }
    if let Some((start, end)) = rfind_any(&lower, TAGS.iter().map(|t| t.1)) {
        let mut thought = &content[..start];
        if let Some((_, open_end)) =
            find_any(&thought.to_ascii_lowercase(), TAGS.iter().map(|t| t.0))
        {
            thought = &thought[open_end..];
        }
        return SplitAnswer {
            answer: content[end..].trim().to_string(),
            thought: thought.trim().to_string(),
        };
    }
    if let Some((start, end)) = find_any(&lower, TAGS.iter().map(|t| t.0)) {
        return SplitAnswer {
            answer: content[..start].trim().to_string(),
            thought: content[end..].trim().to_string(),
        };
    }
    SplitAnswer {
        answer: content.trim().to_string(),
        thought: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(s: &str) -> (String, String) {
        let r = split_thinking(s);
        (r.answer, r.thought)
    }

    #[test]
    fn complete_block_lone_close_and_variants() {
        assert_eq!(
            split("<think>hmm</think>\n<mujoco/>"),
            ("<mujoco/>".into(), "hmm".into())
        );
        assert_eq!(
            split("plan plan\n</think>\nANSWER"),
            ("ANSWER".into(), "plan plan".into())
        );
        assert_eq!(split("<THINKING>a</THINKING>b"), ("b".into(), "a".into()));
        assert_eq!(
            split("<reasoning>a</reasoning> b"),
            ("b".into(), "a".into())
        );
        assert_eq!(split("<thought>a</thought>b"), ("b".into(), "a".into()));
        assert_eq!(split("◁think▷a◁/think▷b"), ("b".into(), "a".into()));
        // Two blocks: everything up to the last close tag is reasoning.
        assert_eq!(split("<think>a</think>x<think>b</think>y").0, "y");
    }

    #[test]
    fn unclosed_block_harmony_and_plain() {
        assert_eq!(
            split("<think>still going"),
            ("".into(), "still going".into())
        );
        assert_eq!(split("pre <think>cut"), ("pre".into(), "cut".into()));
        assert_eq!(
            split(
                "<|channel|>analysis<|message|>think<|end|><|start|>assistant<|channel|>final<|message|>ANS<|return|>"
            ),
            (
                "ANS".into(),
                "<|channel|>analysis<|message|>think<|end|><|start|>assistant".into()
            )
        );
        assert_eq!(split("  just text "), ("just text".into(), "".into()));
    }
}
