//! Why an LAE file or call was refused.

use crate::error::LengthError;
use core::fmt;

/// A refused LAE file, tile request or buffer. Reading never panics; it returns one of these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LaeError {
    /// Fewer bytes than the header, or than the header's dimensions imply (`got` of `expected`).
    Truncated {
        /// Bytes present.
        got: usize,
        /// Bytes the header implies.
        expected: usize,
    },
    /// More bytes than the header's dimensions imply.
    TrailingBytes {
        /// Bytes present.
        got: usize,
        /// Bytes the header implies.
        expected: usize,
    },
    /// The first four bytes are not `RLAE`.
    Magic,
    /// A version this reader does not know.
    Version(u16),
    /// A storage code other than 1 (i8) or 2 (i16).
    Storage(u8),
    /// A header field is out of range (zero, colours > 3, non-zero reserved, or sizes past `usize`).
    Header(&'static str),
    /// The CRC-32 trailer does not match the contents.
    Checksum {
        /// The trailer's value.
        stored: u32,
        /// The CRC-32 of the contents.
        computed: u32,
    },
    /// A tile's quantisation step is NaN, infinite, negative or above [`super::MAX_STEP`].
    Step {
        /// Tile record index.
        tile: usize,
    },
    /// A gain-map node is NaN, infinite, negative or above [`super::MAX_GAIN`] (version 4).
    Gain {
        /// Plane index in file order (layer, frame, colour).
        plane: usize,
        /// Node index in the plane's map (row-major).
        node: usize,
    },
    /// A (layer, frame, colour, tile) index past the file's dimensions.
    OutOfRange,
    /// A slice has the wrong length.
    BufferLength(LengthError),
    /// A value to encode is NaN or infinite.
    NotFinite,
}

impl fmt::Display for LaeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LaeError::Truncated { got, expected } => write!(f, "LAE file has {got} bytes, {expected} expected"),
            LaeError::TrailingBytes { got, expected } => {
                write!(f, "LAE file has {got} bytes, only {expected} expected")
            }
            LaeError::Magic => write!(f, "not an LAE file (magic is not RLAE)"),
            LaeError::Version(v) => write!(f, "LAE format version {v} is not supported"),
            LaeError::Storage(s) => write!(f, "LAE storage code {s} is not 1 (i8) or 2 (i16)"),
            LaeError::Header(what) => write!(f, "LAE header: {what}"),
            LaeError::Checksum { stored, computed } => {
                write!(f, "LAE checksum mismatch: stored {stored:#010x}, computed {computed:#010x}")
            }
            LaeError::Step { tile } => write!(f, "LAE tile {tile} has a non-finite or negative step"),
            LaeError::Gain { plane, node } => {
                write!(f, "LAE gain map of plane {plane}: node {node} is non-finite, negative or above 1e3")
            }
            LaeError::OutOfRange => write!(f, "LAE tile index out of range"),
            LaeError::BufferLength(e) => write!(f, "{e}"),
            LaeError::NotFinite => write!(f, "LAE values must be finite"),
        }
    }
}

impl core::error::Error for LaeError {}
