//! The crate's error types: building trees ([`TreeError`]), reading bracket notation
//! ([`BracketError`]), computing distances ([`TedError`]), reading robots
//! ([`KinematicError`]) and computing diversity statistics ([`DiversityError`]).

/// A [`TreeBuilder`](crate::TreeBuilder) was used wrongly.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TreeError {
    /// `finish` with no node.
    #[error("the tree has no nodes")]
    Empty,
    /// `finish` with nodes still open.
    #[error("{open} node(s) still open")]
    Unclosed {
        /// How many.
        open: usize,
    },
    /// `close` with nothing open.
    #[error("close without a matching open")]
    CloseWithoutOpen,
    /// More than one top-level node.
    #[error("more than one root")]
    SeveralRoots,
}

/// Bracket notation that does not describe exactly one tree. Positions are 1-based character
/// columns in the input as given (before trimming).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BracketError {
    /// Nothing but whitespace.
    #[error("empty input: expected a tree such as {{a{{b}}{{c}}}}")]
    Empty,
    /// The first non-blank character is not `{`.
    #[error("column {column}: expected '{{' to start the tree, found {found:?}")]
    ExpectedOpen {
        /// Where.
        column: usize,
        /// What was there.
        found: char,
    },
    /// A `}` with no open node.
    #[error("column {column}: unmatched '}}'")]
    UnmatchedClose {
        /// Where.
        column: usize,
    },
    /// The input ended inside a node.
    #[error(
        "unexpected end of input: {open} node(s) not closed (the last opened at column {column})"
    )]
    Unclosed {
        /// How many nodes were still open.
        open: usize,
        /// Column of the innermost unclosed `{`.
        column: usize,
    },
    /// Text between a closing `}` and the next `{`/`}` (labels belong right after `{`).
    #[error(
        "column {column}: unexpected {found:?} after a closed node (labels go right after '{{')"
    )]
    StrayText {
        /// Where.
        column: usize,
        /// What was there.
        found: char,
    },
    /// Something after the root was closed.
    #[error("column {column}: text after the end of the tree: {found:?}")]
    TrailingText {
        /// Where.
        column: usize,
        /// What was there.
        found: char,
    },
    /// A backslash not followed by `{`, `}` or `\`.
    #[error("column {column}: bad escape '\\{found}' (only \\{{, \\}} and \\\\ are escapes)")]
    BadEscape {
        /// Where the backslash is.
        column: usize,
        /// The character after it.
        found: char,
    },
    /// A backslash at the very end.
    #[error("column {column}: the input ends with a lone backslash")]
    DanglingEscape {
        /// Where the backslash is.
        column: usize,
    },
}

/// A distance could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TedError {
    /// The cost model returned a negative, infinite or NaN cost.
    #[error("the cost model returned an invalid {op} cost {value} (costs must be finite and >= 0)")]
    InvalidCost {
        /// `delete`, `insert` or `rename`.
        op: &'static str,
        /// The value returned.
        value: f64,
    },
    /// The dynamic-programming tables would exceed the configured size.
    #[error(
        "trees too large: {n} x {m} nodes need {cells} table cells, more than the limit of {limit} \
         (raise TedOptions::max_cells)"
    )]
    TooLarge {
        /// Nodes of the first tree.
        n: usize,
        /// Nodes of the second tree.
        m: usize,
        /// Cells needed.
        cells: u128,
        /// The limit.
        limit: usize,
    },
}

/// A robot model could not be turned into a kinematic tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicError {
    /// The model has no body besides the world.
    #[error("the model has no bodies (only the world body)")]
    NoBodies,
    /// A body refers to a parent, joint or geom that does not exist (a malformed model).
    #[error("malformed model: body {body} refers to {what} {index}, which does not exist")]
    BadReference {
        /// The body index.
        body: usize,
        /// `parent`, `child`, `joint`, `geom` or `actuator`.
        what: &'static str,
        /// The missing index.
        index: usize,
    },
    /// The parent links do not form a tree rooted at the world body.
    #[error("malformed model: body {body} is not reachable from the world body")]
    NotATree {
        /// A body that is not reachable (or is reached twice).
        body: usize,
    },
    /// A geom or joint has a non-finite number.
    #[error("body {body}: non-finite {what}")]
    NonFinite {
        /// The body index.
        body: usize,
        /// Which attribute.
        what: &'static str,
    },
    /// The distance computation failed.
    #[error(transparent)]
    Ted(#[from] TedError),
}

/// Diversity statistics could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiversityError {
    /// A histogram specification with no bins or a non-positive / non-finite width.
    #[error("invalid bins: {0}")]
    InvalidBins(String),
    /// A robot has no limb with a finite length, so it has no length distribution.
    #[error("robot {index} has no limbs to build a length distribution from")]
    NoLimbs {
        /// Its position in the input.
        index: usize,
    },
    /// A limb length is negative or not finite.
    #[error("robot {index}: invalid limb length {value}")]
    InvalidLength {
        /// Its position in the input.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Means over pairs need at least two robots.
    #[error("need at least two robots for pairwise diversity, got {0}")]
    TooFew(usize),
    /// A distance failed.
    #[error(transparent)]
    Ted(#[from] TedError),
}
