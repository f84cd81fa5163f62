//! Typed reading of one element's attributes (after default classes are merged in), recording
//! a located diagnostic for every malformed value and, at the end, for every attribute the
//! element does not accept.

use std::cell::{Cell, RefCell};

use crate::error::Diagnostic;
use crate::xml::{Attr, Pos, SourceMap};

/// Shared state of one load: the sources (for positions) and the diagnostics found so far.
pub(crate) struct Ctx<'a> {
    /// Source texts.
    pub sources: &'a SourceMap,
    /// Problems found so far, in order.
    pub diags: RefCell<Vec<Diagnostic>>,
}

impl<'a> Ctx<'a> {
    /// New context over these sources.
    pub fn new(sources: &'a SourceMap) -> Self {
        Ctx {
            sources,
            diags: RefCell::new(Vec::new()),
        }
    }

    /// Records a problem at `pos`.
    pub fn error(&self, pos: Pos, path: &str, message: impl Into<String>) {
        let d = self.sources.diag(pos, path, message);
        let mut diags = self.diags.borrow_mut();
        // The same bad value in a default class is met by every element using the class.
        if !diags.iter().any(|e| {
            e.file == d.file && e.line == d.line && e.column == d.column && e.message == d.message
        }) {
            diags.push(d);
        }
    }
}

/// An attribute value with where it was written (on the element or in a default class).
#[derive(Debug, Clone)]
pub(crate) struct Item {
    /// Attribute name.
    pub name: String,
    /// Value text.
    pub value: String,
    /// Where it was written.
    pub pos: Pos,
    /// Whether it was written on the element itself (not inherited from a class).
    pub own: bool,
}

impl Item {
    /// From an element attribute.
    pub fn own(a: &Attr) -> Self {
        Item {
            name: a.name.clone(),
            value: a.value.clone(),
            pos: a.pos,
            own: true,
        }
    }
}

/// Attributes whose value may list fewer numbers than the full vector: the given numbers
/// replace the leading entries and the rest keep the inherited values (MuJoCo semantics).
pub(crate) const PARTIAL: &[&str] = &[
    "size",
    "friction",
    "solref",
    "solimp",
    "solreflimit",
    "solimplimit",
    "solreffriction",
    "solimpfriction",
    "gear",
    "gainprm",
    "biasprm",
    "dynprm",
    "stiffness",
    "damping",
    "fluidcoef",
    "o_solref",
    "o_solimp",
    "o_friction",
    "surfacevel",
];

/// Lays `own` over `base`: later wins; partial vectors merge token by token.
pub(crate) fn overlay(base: &mut Vec<Item>, own: impl IntoIterator<Item = Item>) {
    for item in own {
        if let Some(old) = base.iter_mut().find(|b| b.name == item.name) {
            if PARTIAL.contains(&item.name.as_str()) {
                let new_tokens: Vec<&str> = item.value.split_whitespace().collect();
                let old_tokens: Vec<&str> = old.value.split_whitespace().collect();
                let mut merged: Vec<&str> = new_tokens.clone();
                if old_tokens.len() > new_tokens.len() {
                    merged.extend_from_slice(&old_tokens[new_tokens.len()..]);
                }
                old.value = merged.join(" ");
            } else {
                old.value = item.value;
            }
            old.pos = item.pos;
            old.own = item.own;
        } else {
            base.push(item);
        }
    }
}

/// Largest magnitude accepted for a number (so that squares and sums cannot overflow).
pub(crate) const MAX_MAGNITUDE: f64 = 1e20;

/// Tri-state `limited`-style keyword.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Tri {
    /// `false`.
    False,
    /// `true`.
    True,
    /// `auto` (the default).
    Auto,
}

/// Typed access to the merged attributes of one element.
pub(crate) struct Reader<'c, 'a> {
    ctx: &'c Ctx<'a>,
    /// Element path for messages.
    pub path: String,
    /// Tag for messages.
    pub tag: String,
    /// Position of the element.
    pub pos: Pos,
    items: Vec<Item>,
    used: Vec<Cell<bool>>,
}

impl<'c, 'a> Reader<'c, 'a> {
    /// A reader over merged `items`.
    pub fn new(ctx: &'c Ctx<'a>, tag: &str, path: &str, pos: Pos, items: Vec<Item>) -> Self {
        let used = items.iter().map(|_| Cell::new(false)).collect();
        Reader {
            ctx,
            path: path.to_string(),
            tag: tag.to_string(),
            pos,
            items,
            used,
        }
    }

    fn item(&self, name: &str) -> Option<&Item> {
        let i = self.items.iter().position(|it| it.name == name)?;
        self.used[i].set(true);
        Some(&self.items[i])
    }

    /// Whether the attribute is present (marks it as accepted).
    pub fn has(&self, name: &str) -> bool {
        self.item(name).is_some()
    }

    /// Whether the attribute is written on the element itself (does not mark it).
    pub fn has_own(&self, name: &str) -> bool {
        self.items.iter().any(|it| it.name == name && it.own)
    }

    /// Marks attributes as accepted without reading them (they have no effect we model).
    pub fn accept(&self, names: &[&str]) {
        for n in names {
            self.item(n);
        }
    }

    /// Records a problem at the attribute (or at the element when `attr` is `None` or absent).
    pub fn error(&self, attr: Option<&str>, message: impl Into<String>) {
        let pos = attr
            .and_then(|a| self.items.iter().find(|it| it.name == a))
            .map_or(self.pos, |it| it.pos);
        self.ctx.error(pos, &self.path, message);
    }

    /// Raw text.
    pub fn str(&self, name: &str) -> Option<String> {
        self.item(name).map(|it| it.value.clone())
    }

    fn numbers(&self, name: &str) -> Option<Result<Vec<f64>, ()>> {
        let it = self.item(name)?;
        let mut out = Vec::new();
        for tok in it.value.split_whitespace() {
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() && x.abs() <= MAX_MAGNITUDE => out.push(x),
                Ok(x) if x.is_finite() => {
                    self.error(
                        Some(name),
                        format!(
                            "attribute '{name}' of <{}>: {tok} is out of range (|x| must be at most {MAX_MAGNITUDE:e})",
                            self.tag
                        ),
                    );
                    return Some(Err(()));
                }
                Ok(_) => {
                    self.error(
                        Some(name),
                        format!(
                            "attribute '{name}' of <{}>: '{tok}' is not a finite number",
                            self.tag
                        ),
                    );
                    return Some(Err(()));
                }
                Err(_) => {
                    self.error(
                        Some(name),
                        format!(
                            "attribute '{name}' of <{}>: '{tok}' is not a number",
                            self.tag
                        ),
                    );
                    return Some(Err(()));
                }
            }
        }
        Some(Ok(out))
    }

    /// A single number.
    pub fn f64(&self, name: &str) -> Option<f64> {
        self.vec::<1>(name).map(|v| v[0])
    }

    /// Exactly `N` numbers.
    pub fn vec<const N: usize>(&self, name: &str) -> Option<[f64; N]> {
        let v = self.numbers(name)?.ok()?;
        if v.len() != N {
            self.error(
                Some(name),
                format!(
                    "attribute '{name}' of <{}> needs {N} number{}, got {}",
                    self.tag,
                    if N == 1 { "" } else { "s" },
                    v.len()
                ),
            );
            return None;
        }
        let mut out = [0.0; N];
        out.copy_from_slice(&v);
        Some(out)
    }

    /// Up to `N` numbers replacing the leading entries of `base`; returns the vector and how
    /// many numbers were given (0 when absent).
    pub fn partial<const N: usize>(&self, name: &str, base: [f64; N]) -> ([f64; N], usize) {
        let Some(Ok(v)) = self.numbers(name) else {
            return (base, 0);
        };
        if v.len() > N || v.is_empty() {
            self.error(
                Some(name),
                format!(
                    "attribute '{name}' of <{}> needs 1 to {N} numbers, got {}",
                    self.tag,
                    v.len()
                ),
            );
            return (base, 0);
        }
        let mut out = base;
        out[..v.len()].copy_from_slice(&v);
        (out, v.len())
    }

    /// An integer.
    pub fn int(&self, name: &str) -> Option<i64> {
        let it = self.item(name)?;
        match it.value.trim().parse::<i64>() {
            Ok(x) => Some(x),
            Err(_) => {
                self.error(
                    Some(name),
                    format!(
                        "attribute '{name}' of <{}>: '{}' is not an integer",
                        self.tag, it.value
                    ),
                );
                None
            }
        }
    }

    /// Several integers (exactly `N`).
    pub fn ints<const N: usize>(&self, name: &str) -> Option<[i64; N]> {
        let it = self.item(name)?;
        let parsed: Result<Vec<i64>, _> = it
            .value
            .split_whitespace()
            .map(|t| t.parse::<i64>())
            .collect();
        match parsed {
            Ok(v) if v.len() == N => {
                let mut out = [0; N];
                out.copy_from_slice(&v);
                Some(out)
            }
            _ => {
                self.error(
                    Some(name),
                    format!(
                        "attribute '{name}' of <{}> needs {N} integers, got '{}'",
                        self.tag, it.value
                    ),
                );
                None
            }
        }
    }

    /// One of the given keywords.
    pub fn keyword<T: Copy>(&self, name: &str, table: &[(&str, T)]) -> Option<T> {
        let it = self.item(name)?;
        let v = it.value.trim();
        if let Some((_, t)) = table.iter().find(|(k, _)| *k == v) {
            return Some(*t);
        }
        let expected: Vec<String> = table.iter().map(|(k, _)| format!("'{k}'")).collect();
        self.error(
            Some(name),
            format!(
                "attribute '{name}' of <{}>: '{v}' is not one of {}",
                self.tag,
                expected.join(", ")
            ),
        );
        None
    }

    /// `true` / `false`.
    pub fn bool(&self, name: &str) -> Option<bool> {
        self.keyword(name, &[("false", false), ("true", true)])
    }

    /// `false` / `true` / `auto`.
    pub fn tri(&self, name: &str) -> Option<Tri> {
        self.keyword(
            name,
            &[
                ("false", Tri::False),
                ("true", Tri::True),
                ("auto", Tri::Auto),
            ],
        )
    }

    /// All attributes not read or accepted so far, as (name, value) pairs, marking them used.
    pub fn rest(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (i, it) in self.items.iter().enumerate() {
            if !self.used[i].get() {
                self.used[i].set(true);
                out.push((it.name.clone(), it.value.clone()));
            }
        }
        out
    }

    /// Reports every attribute that was neither read nor accepted as unknown.
    pub fn finish(self) {
        for (i, it) in self.items.iter().enumerate() {
            if !self.used[i].get() {
                self.ctx.error(
                    it.pos,
                    &self.path,
                    format!(
                        "unknown or unsupported attribute '{}' on <{}>",
                        it.name, self.tag
                    ),
                );
            }
        }
    }
}
