//! Bracket notation: `{label child child …}`, e.g. `{a{b}{c}}` is a root `a` with children `b`
//! and `c`. The format used by the APTED and zss reference tools and by our test vectors.
//!
//! A label is every character between a node's `{` and its first child's `{` (or its own `}`),
//! spaces included; labels may be empty. `\{`, `\}` and `\\` write literal braces and
//! backslashes; any other backslash is an error. Blanks before the root's `{` and after its `}`
//! are ignored; anything else outside the root (or between a `}` and the next brace) is an
//! error with its column. Parsing and printing are iterative, so depth is unlimited.

use std::fmt::{Display, Write as _};

use crate::error::BracketError;
use crate::tree::{Tree, TreeBuilder};

/// Parses one tree in bracket notation.
///
/// ```
/// let t = ted::parse_bracket("{a{b}{c\\{1\\}}}").unwrap();
/// assert_eq!(t.labels(), &["a", "b", "c{1}"]);
/// assert!(ted::parse_bracket("{a}{b}").is_err());
/// ```
pub fn parse_bracket(text: &str) -> Result<Tree<String>, BracketError> {
    let mut chars = text.chars().enumerate().map(|(i, c)| (i + 1, c)).peekable();
    // skip leading blanks
    while chars.peek().is_some_and(|&(_, c)| c.is_whitespace()) {
        chars.next();
    }
    match chars.peek() {
        None => return Err(BracketError::Empty),
        Some(&(_, '{')) => {}
        Some(&(column, found)) => return Err(BracketError::ExpectedOpen { column, found }),
    }
    let mut builder = TreeBuilder::new();
    // columns of the open braces, innermost last
    let mut open_columns: Vec<usize> = Vec::new();
    // `Some(label)` while reading the label of the innermost open node
    let mut label: Option<String> = None;
    while let Some((column, c)) = chars.next() {
        match c {
            '{' => {
                if let Some(l) = label.take() {
                    builder.open(l);
                } else if open_columns.is_empty() && !builder.is_empty() {
                    return Err(BracketError::TrailingText { column, found: c });
                }
                open_columns.push(column);
                label = Some(String::new());
            }
            '}' => {
                if let Some(l) = label.take() {
                    builder.open(l);
                }
                if open_columns.pop().is_none() {
                    return Err(BracketError::UnmatchedClose { column });
                }
                // cannot fail: every pushed column opened a node
                builder
                    .close()
                    .map_err(|_| BracketError::UnmatchedClose { column })?;
            }
            '\\' if label.is_some() => match chars.next() {
                Some((_, e @ ('{' | '}' | '\\'))) => {
                    if let Some(l) = label.as_mut() {
                        l.push(e);
                    }
                }
                Some((_, found)) => return Err(BracketError::BadEscape { column, found }),
                None => return Err(BracketError::DanglingEscape { column }),
            },
            _ => {
                if let Some(l) = label.as_mut() {
                    l.push(c);
                } else if open_columns.is_empty() {
                    if !c.is_whitespace() {
                        return Err(BracketError::TrailingText { column, found: c });
                    }
                } else {
                    return Err(BracketError::StrayText { column, found: c });
                }
            }
        }
    }
    if let Some(&column) = open_columns.last() {
        return Err(BracketError::Unclosed {
            open: open_columns.len(),
            column,
        });
    }
    // a complete, single-rooted tree: the checks above rule out every builder error
    builder.finish().map_err(|_| BracketError::Empty)
}

/// Writes a tree in bracket notation, escaping `{`, `}` and `\` in labels, so the output
/// always parses back to the same tree.
///
/// ```
/// let t = ted::parse_bracket("{a{b\\}}{c}}").unwrap();
/// assert_eq!(ted::to_bracket(&t), "{a{b\\}}{c}}");
/// ```
pub fn to_bracket<L: Display>(tree: &Tree<L>) -> String {
    let mut out = String::with_capacity(tree.len() * 3);
    let mut label = String::new();
    // the nodes whose subtree is still open, with the end of their preorder range
    let mut open_ends: Vec<usize> = Vec::new();
    for i in 0..tree.len() {
        while open_ends.last().is_some_and(|&end| end <= i) {
            open_ends.pop();
            out.push('}');
        }
        out.push('{');
        label.clear();
        // writing into a String cannot fail
        let _ = write!(label, "{}", tree.label(i));
        for c in label.chars() {
            if matches!(c, '{' | '}' | '\\') {
                out.push('\\');
            }
            out.push(c);
        }
        open_ends.push(i + tree.size(i));
    }
    for _ in open_ends {
        out.push('}');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_trees() {
        let t = parse_bracket("{f{d{a}{c{b}}}{e}}").unwrap();
        assert_eq!(t.labels(), &["f", "d", "a", "c", "b", "e"]);
        assert_eq!(t.children(0).collect::<Vec<_>>(), vec![1, 5]);
        assert_eq!(t.children(1).collect::<Vec<_>>(), vec![2, 3]);
        assert_eq!(t.parent(4), Some(3));
    }

    #[test]
    fn labels_keep_spaces_and_may_be_empty() {
        let t = parse_bracket("  {hello world{}{ x }}\n").unwrap();
        assert_eq!(t.labels(), &["hello world", "", " x "]);
    }

    #[test]
    fn escapes_round_trip() {
        let t = parse_bracket(r"{a\{\}{b\\c}}").unwrap();
        assert_eq!(t.labels(), &["a{}", r"b\c"]);
        assert_eq!(to_bracket(&t), r"{a\{\}{b\\c}}");
        assert_eq!(parse_bracket(&to_bracket(&t)).unwrap(), t);
    }

    #[test]
    fn errors_name_the_problem_and_column() {
        use BracketError::*;
        assert_eq!(parse_bracket(""), Err(Empty));
        assert_eq!(parse_bracket("   "), Err(Empty));
        assert_eq!(
            parse_bracket("a{b}"),
            Err(ExpectedOpen {
                column: 1,
                found: 'a'
            })
        );
        assert_eq!(parse_bracket("{a}}"), Err(UnmatchedClose { column: 4 }));
        assert_eq!(parse_bracket("{a{b}"), Err(Unclosed { open: 1, column: 1 }));
        assert_eq!(
            parse_bracket("{a{b{c}"),
            Err(Unclosed { open: 2, column: 3 })
        );
        assert_eq!(
            parse_bracket("{a}{b}"),
            Err(TrailingText {
                column: 4,
                found: '{'
            })
        );
        assert_eq!(
            parse_bracket("{a} x"),
            Err(TrailingText {
                column: 5,
                found: 'x'
            })
        );
        assert_eq!(
            parse_bracket("{a{b}x}"),
            Err(StrayText {
                column: 6,
                found: 'x'
            })
        );
        assert_eq!(
            parse_bracket(r"{a\n}"),
            Err(BadEscape {
                column: 3,
                found: 'n'
            })
        );
        assert_eq!(parse_bracket("{a\\"), Err(DanglingEscape { column: 3 }));
        let msg = parse_bracket("{a{b}").unwrap_err().to_string();
        assert!(msg.contains("not closed"), "{msg}");
    }

    #[test]
    fn deep_chains_parse_and_print_iteratively() {
        let n = 50_000;
        let text = "{x".repeat(n) + &"}".repeat(n);
        let t = parse_bracket(&text).unwrap();
        assert_eq!(t.len(), n);
        assert_eq!(t.depth(), n);
        assert_eq!(to_bracket(&t), text);
    }
}
