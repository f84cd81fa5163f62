//! The XML layer: reads MJCF text with quick-xml into a small element tree that remembers where
//! every element and attribute came from (file, byte offset → line and column), and expands
//! `<include file>` in place (relative to the including file, falling back to the main file's
//! directory as MuJoCo does; a file included twice, which covers cycles, is an error).

use std::path::{Path, PathBuf};

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

use crate::error::{Diagnostic, MjcfError};

/// Deepest element nesting accepted (the loader recurses over bodies; this bounds the stack).
pub(crate) const MAX_DEPTH: usize = 200;
/// Most files one model may pull in through `<include>`.
const MAX_INCLUDES: usize = 100;
/// Largest XML file read (bytes).
const MAX_FILE_BYTES: u64 = 64 << 20;

/// Where something is: a file of the [`SourceMap`] and a byte offset in it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Pos {
    /// Index into [`SourceMap::files`].
    pub file: u32,
    /// Byte offset into that file's text.
    pub offset: u32,
}

/// One source text (the main file or an included one).
#[derive(Debug)]
pub(crate) struct SourceFile {
    /// Label used in messages.
    pub label: String,
    /// Directory relative references in this file resolve against.
    pub dir: PathBuf,
    text: String,
    line_starts: Vec<usize>,
}

/// All source texts of one model.
#[derive(Debug, Default)]
pub(crate) struct SourceMap {
    /// Files, the main file first.
    pub files: Vec<SourceFile>,
}

impl SourceMap {
    fn add(&mut self, label: String, dir: PathBuf, text: String) -> u32 {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        self.files.push(SourceFile {
            label,
            dir,
            text,
            line_starts,
        });
        (self.files.len() - 1) as u32
    }

    /// Label, 1-based line and 1-based column (in characters) of a position.
    pub fn locate(&self, pos: Pos) -> (String, usize, usize) {
        let Some(file) = self.files.get(pos.file as usize) else {
            return (String::new(), 0, 0);
        };
        let (line, col) = self.line_column(pos);
        (file.label.clone(), line, col)
    }

    /// 1-based line and column (in characters) of a position; (0, 0) for an unknown file.
    pub fn line_column(&self, pos: Pos) -> (usize, usize) {
        let Some(file) = self.files.get(pos.file as usize) else {
            return (0, 0);
        };
        let offset = (pos.offset as usize).min(file.text.len());
        let line = file.line_starts.partition_point(|&s| s <= offset);
        let start = file.line_starts[line.saturating_sub(1)];
        let col = file
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count())
            + 1;
        (line, col)
    }

    /// A diagnostic at a position.
    pub fn diag(&self, pos: Pos, path: &str, message: impl Into<String>) -> Diagnostic {
        let (file, line, column) = self.locate(pos);
        Diagnostic {
            file,
            line,
            column,
            path: path.to_string(),
            message: message.into(),
        }
    }
}

/// An attribute with the position of its name.
#[derive(Debug, Clone)]
pub(crate) struct Attr {
    /// Attribute name.
    pub name: String,
    /// Value with XML escapes resolved and whitespace normalised.
    pub value: String,
    /// Where the attribute is written.
    pub pos: Pos,
}

/// An element with its attributes and child elements (text content is ignored, as in MJCF).
#[derive(Debug, Clone)]
pub(crate) struct Element {
    /// Tag name.
    pub tag: String,
    /// Attributes in document order.
    pub attrs: Vec<Attr>,
    /// Child elements in document order.
    pub children: Vec<Element>,
    /// Where the start tag is.
    pub pos: Pos,
}

impl Element {
    /// The attribute with this name.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }
}

/// Reads the main document and expands includes. `label` names the text in messages.
pub(crate) fn load_document(
    text: String,
    base_dir: &Path,
    label: &str,
) -> Result<(Element, SourceMap), MjcfError> {
    let mut sources = SourceMap::default();
    let file = sources.add(label.to_string(), base_dir.to_path_buf(), text);
    let root = parse_text(&sources, file).map_err(|d| MjcfError::Invalid(vec![d]))?;
    if root.tag != "mujoco" {
        return Err(MjcfError::Invalid(vec![sources.diag(
            root.pos,
            &root.tag,
            format!("the root element is <{}>, expected <mujoco>", root.tag),
        )]));
    }
    let mut state = IncludeState {
        main_dir: base_dir.to_path_buf(),
        included: Vec::new(),
        diags: Vec::new(),
    };
    let mut root = root;
    expand_includes(&mut root, base_dir, &mut sources, &mut state, "", 0);
    if state.diags.is_empty() {
        Ok((root, sources))
    } else {
        Err(MjcfError::Invalid(state.diags))
    }
}

struct IncludeState {
    main_dir: PathBuf,
    included: Vec<PathBuf>,
    diags: Vec<Diagnostic>,
}

fn expand_includes(
    elem: &mut Element,
    dir: &Path,
    sources: &mut SourceMap,
    state: &mut IncludeState,
    path: &str,
    depth: usize,
) {
    let children = std::mem::take(&mut elem.children);
    let mut out = Vec::with_capacity(children.len());
    let mut counts: Vec<(String, usize)> = Vec::new();
    for mut child in children {
        let index = bump(&mut counts, &child.tag);
        let child_path = join_path(path, &child.tag, None, index);
        if child.tag != "include" {
            expand_includes(&mut child, dir, sources, state, &child_path, depth);
            out.push(child);
            continue;
        }
        match include_file(&child, dir, sources, state, &child_path) {
            Some((mut root, inc_dir)) => {
                if depth + 1 > 20 {
                    state.diags.push(sources.diag(
                        child.pos,
                        &child_path,
                        "includes nested more than 20 deep",
                    ));
                    continue;
                }
                // The included root's children take the place of <include>; they may include
                // further files, relative to the included file.
                expand_includes(&mut root, &inc_dir, sources, state, path, depth + 1);
                out.extend(root.children);
            }
            None => continue,
        }
    }
    elem.children = out;
}

fn include_file(
    elem: &Element,
    dir: &Path,
    sources: &mut SourceMap,
    state: &mut IncludeState,
    path: &str,
) -> Option<(Element, PathBuf)> {
    let err = |sources: &SourceMap, state: &mut IncludeState, msg: String| {
        state.diags.push(sources.diag(elem.pos, path, msg));
    };
    if !elem.children.is_empty() {
        err(
            sources,
            state,
            "<include> cannot have child elements".into(),
        );
        return None;
    }
    if let Some(a) = elem.attrs.iter().find(|a| a.name != "file") {
        err(
            sources,
            state,
            format!(
                "unknown attribute '{}' on <include> (expected only 'file')",
                a.name
            ),
        );
        return None;
    }
    let Some(file) = elem.attr("file") else {
        err(sources, state, "<include> needs a 'file' attribute".into());
        return None;
    };
    if state.included.len() >= MAX_INCLUDES {
        err(
            sources,
            state,
            format!("more than {MAX_INCLUDES} included files"),
        );
        return None;
    }
    let rel = Path::new(&file.value);
    let candidates: Vec<PathBuf> = if rel.is_absolute() {
        vec![rel.to_path_buf()]
    } else {
        vec![dir.join(rel), state.main_dir.join(rel)]
    };
    let Some(found) = candidates.iter().find(|p| p.is_file()) else {
        err(
            sources,
            state,
            format!(
                "included file '{}' not found (looked for {})",
                file.value,
                candidates
                    .iter()
                    .map(|p| format!("'{}'", p.display()))
                    .collect::<Vec<_>>()
                    .join(" and ")
            ),
        );
        return None;
    };
    let key = found.canonicalize().unwrap_or_else(|_| found.clone());
    if state.included.contains(&key) {
        err(
            sources,
            state,
            format!(
                "file '{}' is already included (include cycle or repeated include)",
                file.value
            ),
        );
        return None;
    }
    state.included.push(key);
    let text = match read_limited(found) {
        Ok(t) => t,
        Err(e) => {
            err(
                sources,
                state,
                format!("cannot read included file '{}': {e}", found.display()),
            );
            return None;
        }
    };
    let inc_dir = found
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let id = sources.add(found.display().to_string(), inc_dir.clone(), text);
    match parse_text(sources, id) {
        Ok(root) => {
            if root.children.is_empty() {
                err(
                    sources,
                    state,
                    format!("included file '{}' is empty", file.value),
                );
                return None;
            }
            Some((root, inc_dir))
        }
        Err(d) => {
            state.diags.push(d);
            None
        }
    }
}

/// Reads a UTF-8 text file of at most [`MAX_FILE_BYTES`].
pub(crate) fn read_limited(path: &Path) -> std::io::Result<String> {
    let meta = std::fs::metadata(path)?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(std::io::Error::other(format!(
            "file is larger than {} MiB",
            MAX_FILE_BYTES >> 20
        )));
    }
    let bytes = std::fs::read(path)?;
    String::from_utf8(bytes)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "file is not UTF-8"))
}

/// Counts same-tag siblings: returns the 0-based index of this `tag` among its siblings so far.
pub(crate) fn bump(counts: &mut Vec<(String, usize)>, tag: &str) -> usize {
    if let Some((_, n)) = counts.iter_mut().find(|(t, _)| t == tag) {
        *n += 1;
        *n - 1
    } else {
        counts.push((tag.to_string(), 1));
        0
    }
}

/// `parent/tag[name]` or `parent/tag[index]`.
pub(crate) fn join_path(parent: &str, tag: &str, name: Option<&str>, index: usize) -> String {
    let leaf = match name {
        Some(n) if !n.is_empty() => format!("{tag}[{n}]"),
        _ => format!("{tag}[{index}]"),
    };
    if parent.is_empty() {
        leaf
    } else {
        format!("{parent}/{leaf}")
    }
}

/// Parses one source file of the map into its root element.
fn parse_text(sources: &SourceMap, file: u32) -> Result<Element, Diagnostic> {
    let text = &sources.files[file as usize].text;
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let pos_of = |offset: u64| Pos {
        file,
        offset: u32::try_from(offset).unwrap_or(u32::MAX),
    };
    loop {
        let start = reader.buffer_position();
        let event = match reader.read_event() {
            Ok(ev) => ev,
            Err(e) => {
                return Err(sources.diag(
                    pos_of(reader.error_position()),
                    &stack_path(&stack),
                    format!("malformed XML: {e}"),
                ));
            }
        };
        match event {
            Event::Start(e) | Event::Empty(e) if root.is_some() && stack.is_empty() => {
                let _ = e;
                return Err(sources.diag(
                    pos_of(start),
                    "",
                    "more than one root element (expected a single <mujoco>)",
                ));
            }
            Event::Start(e) => {
                if stack.len() >= MAX_DEPTH {
                    return Err(sources.diag(
                        pos_of(start),
                        &stack_path(&stack),
                        format!("elements nested more than {MAX_DEPTH} deep"),
                    ));
                }
                stack.push(element(sources, file, &e, start, &stack)?);
            }
            Event::Empty(e) => {
                let el = element(sources, file, &e, start, &stack)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::End(_) => {
                let Some(el) = stack.pop() else {
                    return Err(sources.diag(pos_of(start), "", "unexpected closing tag"));
                };
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::Eof => break,
            // Text, comments, declarations, processing instructions and DTDs carry nothing
            // for MJCF.
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(sources.diag(
            open.pos,
            &stack_path(&stack),
            format!("unexpected end of file: <{}> is not closed", open.tag),
        ));
    }
    root.ok_or_else(|| sources.diag(pos_of(0), "", "no root element (expected <mujoco>)"))
}

fn stack_path(stack: &[Element]) -> String {
    stack
        .iter()
        .map(|e| e.tag.as_str())
        .collect::<Vec<_>>()
        .join("/")
}

fn element(
    sources: &SourceMap,
    file: u32,
    e: &BytesStart<'_>,
    start: u64,
    stack: &[Element],
) -> Result<Element, Diagnostic> {
    let pos = Pos {
        file,
        offset: u32::try_from(start).unwrap_or(u32::MAX),
    };
    let tag = e.name().as_ref().to_string();
    let raw: &str = e;
    let mut attrs = Vec::new();
    let mut iter = e.attributes();
    iter.with_checks(true);
    for a in iter {
        let a = a.map_err(|err| {
            sources.diag(
                pos,
                &format!("{}/{tag}", stack_path(stack)),
                format!("malformed attribute: {err}"),
            )
        })?;
        let name = a.key.as_ref().to_string();
        let value = a
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|err| {
                sources.diag(
                    pos,
                    &format!("{}/{tag}", stack_path(stack)),
                    format!("malformed value of attribute '{name}': {err}"),
                )
            })?
            .into_owned();
        // Position of the attribute name inside the start tag (the tag text starts after '<').
        let rel = find_attr(raw, &name).unwrap_or(0);
        let apos = Pos {
            file,
            offset: u32::try_from(start + 1 + rel as u64).unwrap_or(u32::MAX),
        };
        attrs.push(Attr {
            name,
            value,
            pos: apos,
        });
    }
    Ok(Element {
        tag,
        attrs,
        children: Vec::new(),
        pos,
    })
}

/// Byte offset of `name=` (as a whole word) in the raw start-tag text.
fn find_attr(raw: &str, name: &str) -> Option<usize> {
    let bytes = raw.as_bytes();
    let mut from = 0;
    while let Some(i) = raw.get(from..)?.find(name) {
        let at = from + i;
        let before_ok = at > 0 && bytes[at - 1].is_ascii_whitespace();
        let rest = raw.get(at + name.len()..)?.trim_start();
        if before_ok && rest.starts_with('=') {
            return Some(at);
        }
        from = at + name.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_line_and_column() {
        let text = "<mujoco>\n  <worldbody>\n    <geom  size=\"1\"/>\n  </worldbody>\n</mujoco>\n";
        let (root, map) = load_document(text.to_string(), Path::new("."), "t.xml").unwrap();
        let geom = &root.children[0].children[0];
        assert_eq!(map.locate(geom.pos), ("t.xml".to_string(), 3, 5));
        assert_eq!(map.locate(geom.attrs[0].pos), ("t.xml".to_string(), 3, 12));
    }

    #[test]
    fn malformed_xml_is_an_error_with_a_line() {
        let text = "<mujoco>\n<worldbody>\n</mujoco>\n";
        let err = load_document(text.to_string(), Path::new("."), "t.xml").unwrap_err();
        let d = &err.diagnostics()[0];
        assert!(d.line >= 2, "{d}");
        assert!(d.message.contains("malformed XML"), "{d}");
    }

    #[test]
    fn root_must_be_mujoco() {
        let err = load_document("<robot/>".into(), Path::new("."), "t.xml").unwrap_err();
        assert!(err.to_string().contains("expected <mujoco>"), "{err}");
    }

    #[test]
    fn includes_are_expanded_and_cycles_rejected() {
        let dir = std::env::temp_dir().join(format!("mjcf_inc_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(
            dir.join("sub/a.xml"),
            "<mujoco><option timestep=\"0.01\"/><include file=\"b.xml\"/></mujoco>",
        )
        .unwrap();
        std::fs::write(
            dir.join("sub/b.xml"),
            "<mujoco><size njmax=\"5\"/></mujoco>",
        )
        .unwrap();
        std::fs::write(
            dir.join("sub/c.xml"),
            "<mujoco><include file=\"c.xml\"/></mujoco>",
        )
        .unwrap();
        let text = "<mujoco><include file=\"sub/a.xml\"/></mujoco>".to_string();
        let (root, _) = load_document(text, &dir, "main.xml").unwrap();
        let tags: Vec<_> = root.children.iter().map(|c| c.tag.as_str()).collect();
        assert_eq!(tags, ["option", "size"]);
        let text = "<mujoco><include file=\"sub/c.xml\"/></mujoco>".to_string();
        let err = load_document(text, &dir, "main.xml").unwrap_err();
        assert!(err.to_string().contains("already included"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
