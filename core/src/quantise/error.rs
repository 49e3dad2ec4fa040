//! Why a level table or a quantisation call was refused.

use core::fmt;

/// A refused level table or buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuantiseError {
    /// Uniform levels need 1..=16 bits.
    Bits(u32),
    /// A table needs 1..=[`super::MAX_TABLE_LEVELS`] levels.
    LevelCount(usize),
    /// A level or a wavelength is NaN or infinite, a wavelength is not positive, or a level's magnitude
    /// exceeds 1e6 rad (so that levels stay finite in f32).
    NotFinite(f64),
    /// Input and output slices differ in length.
    BufferLength {
        /// Output samples.
        got: usize,
        /// Input samples.
        expected: usize,
    },
}

impl fmt::Display for QuantiseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QuantiseError::Bits(b) => write!(f, "uniform phase levels need 1..=16 bits, got {b}"),
            QuantiseError::LevelCount(n) => {
                write!(f, "a phase level table needs 1..={} levels, got {n}", super::MAX_TABLE_LEVELS)
            }
            QuantiseError::NotFinite(v) => {
                write!(f, "phase level or wavelength {v}: expected finite, positive wavelengths and |level| <= 1e6 rad")
            }
            QuantiseError::BufferLength { got, expected } => {
                write!(f, "output holds {got} samples, the input {expected}")
            }
        }
    }
}
