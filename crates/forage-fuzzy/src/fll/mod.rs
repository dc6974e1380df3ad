//! FuzzyLite Language (FLL) reader and writer.
//!
//! The reader is line based like fuzzylite's `FllImporter`: `#` starts a comment anywhere,
//! blank lines are skipped, each statement is `key: value`, and the sections `Engine:`,
//! `InputVariable:`, `OutputVariable:` and `RuleBlock:` collect the properties that follow.
//! Rules are resolved after the whole file is read, so blocks may precede variables.
//!
//! `read` holds the statement reader, `rule` both directions of the rule grammar,
//! `write` the writer and `num` the number spelling all three share; this module
//! keeps the entry points and what they share.
mod num;
mod read;
mod rule;
mod write;

pub use num::fmt_num;
pub use read::parse;
pub use rule::rule_text;
pub use write::write;

/// A FLL parse error: 1-based line and column and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct FllError {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column (in characters) of the offending token.
    pub column: usize,
    /// What was found and what was expected.
    pub message: String,
}

/// Words that cannot name a variable or term because the rule grammar uses them.
const RESERVED: [&str; 12] = [
    "if",
    "then",
    "is",
    "and",
    "or",
    "with",
    "not",
    "very",
    "somewhat",
    "extremely",
    "seldom",
    "any",
];

/// One source line with helpers to turn sub-slices into columns.
#[derive(Clone, Copy)]
struct Src<'a> {
    no: usize,
    text: &'a str,
}

impl<'a> Src<'a> {
    /// Column of a sub-slice of this line (1-based, in characters).
    fn col_of(&self, sub: &str) -> usize {
        let start = self.text.as_ptr() as usize;
        let p = sub.as_ptr() as usize;
        let byte = p.saturating_sub(start).min(self.text.len());
        // `sub` comes from `text`, so `byte` is a char boundary; fall back safely anyway.
        self.text.get(..byte).map_or(1, |s| s.chars().count() + 1)
    }
    /// An error on this line at the column of `sub`.
    fn err(&self, sub: &str, msg: impl Into<String>) -> FllError {
        FllError {
            line: self.no,
            column: self.col_of(sub),
            message: msg.into(),
        }
    }
}
