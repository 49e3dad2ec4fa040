//! The error of every `FromStr` over a closed set of spellings (`--levels`, scene names).

/// A spelling that is none of a closed set's: the value given and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{value:?}: expected {expected}")]
pub struct UnknownName {
    /// What was given.
    pub value: String,
    /// The spellings taken, as a phrase ("one of pillars, planes, random, chart").
    pub expected: &'static str,
}

impl UnknownName {
    /// `value` is none of `expected`.
    pub fn new(value: &str, expected: &'static str) -> Self {
        UnknownName { value: value.to_string(), expected }
    }
}
