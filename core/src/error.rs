//! The one "buffer of the wrong length" error every stage of the core reports.

use core::fmt;

/// A caller buffer (or table, or FFT) that does not have the length a call needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthError {
    /// Which buffer.
    pub what: &'static str,
    /// Elements required (exactly, or at least: see [`LengthError::at_least`]).
    pub expected: usize,
    /// Elements given.
    pub got: usize,
    /// `true`: any length from `expected` up is accepted; `false`: exactly `expected`.
    pub at_least: bool,
}

impl LengthError {
    /// A buffer that must hold exactly `expected` elements.
    pub const fn exact(what: &'static str, expected: usize, got: usize) -> Self {
        LengthError { what, expected, got, at_least: false }
    }

    /// A buffer that must hold at least `expected` elements.
    pub const fn at_least(what: &'static str, expected: usize, got: usize) -> Self {
        LengthError { what, expected, got, at_least: true }
    }

    /// `Ok` if `got` is exactly `expected`, else the error.
    pub const fn check_exact(what: &'static str, expected: usize, got: usize) -> Result<(), LengthError> {
        if got == expected { Ok(()) } else { Err(LengthError::exact(what, expected, got)) }
    }

    /// `Ok` if `got` is at least `expected`, else the error.
    pub const fn check_at_least(what: &'static str, expected: usize, got: usize) -> Result<(), LengthError> {
        if got >= expected { Ok(()) } else { Err(LengthError::at_least(what, expected, got)) }
    }
}

impl fmt::Display for LengthError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let need = if self.at_least { "at least " } else { "" };
        write!(f, "{} holds {} elements, {need}{} needed", self.what, self.got, self.expected)
    }
}

impl core::error::Error for LengthError {}
