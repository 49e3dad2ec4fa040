//! Why a level table or a quantisation call was refused.

use crate::error::LengthError;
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
    BufferLength(LengthError),
    /// Level indices were asked for without levels (continuous phases).
    NoLevels,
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
            QuantiseError::BufferLength(e) => write!(f, "{e}"),
            QuantiseError::NoLevels => write!(f, "level indices need phase levels"),
        }
    }
}
