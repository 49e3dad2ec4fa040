//! Linear amplitude encoders (LAE): per-pixel scale and bias of each layer's target amplitude.
//!
//! The layer source amplitude is `s * A + b` with `A` the target amplitude (square root of linear
//! intensity) and `s`, `b` per (layer, frame, colour, pixel) (docs/DESIGN.md section 3); identity (s = 1, b = 0) is
//! plain amplitude discard. [`apply`] does the arithmetic; [`LaeFile`] reads the tiled binary format of
//! `docs/LAE_FORMAT.md` zero-copy from `&[u8]`, validating everything and never panicking; [`write`](mod@write)
//! produces it into a caller's buffer.

mod apply;
mod error;
mod format;
mod gain;
mod reader;
pub mod write;

pub use crate::crc::crc32;
pub use apply::{apply, apply_identity};
pub use error::LaeError;
pub use format::{
    HEADER_LEN, HEADER_LEN_V2, HEADER_LEN_V3, HEADER_LEN_V4, LaeBinding, LaeHeader, MAGIC, MAX_GAIN, Storage,
    TRAILER_LEN, VERSION, optics_fingerprint,
};
pub use gain::gain_node;
pub use reader::{LaeFile, LaeTile, MAX_STEP};

#[cfg(test)]
mod tests;
