//! Why a long hop was refused.

use crate::error::LengthError;
use core::fmt;

/// A refused long-hop plan or call. No input makes the long hop panic; this is what it says instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LongHopError {
    /// A buffer has the wrong length.
    BufferLength(LengthError),
    /// No FFT of this length is available (microfft: powers of two 16..=4096 with the `size-4096` feature).
    UnsupportedFftSize(usize),
    /// The distance is NaN or infinite.
    Distance(f64),
    /// The taper fraction is outside [0, 1] or NaN.
    Taper(f64),
    /// The tolerance is outside the measured range [1e-4, 1e-2] the halo rule covers.
    Tolerance(f64),
    /// Without a band-edge taper no practical halo reaches a 1e-2..1e-4 tolerance (the hard band edge's
    /// impulse response has 1/x tails: 1700-10000 px; docs/DESIGN.md section 3).
    NoPracticalHalo,
    /// The tile leaves no output block (tile <= 2 halo), or its grid undersamples the chirp of H (the band
    /// limit binds below Nyquist, `tile < lambda |z| / p^2` within the Matsushima bound).
    TileTooSmall {
        /// Tile side, pixels.
        tile: usize,
        /// Halo, pixels.
        halo: usize,
    },
}

/// `Ok` when every `(what, got, expected)` length matches, else the first mismatch: the one buffer check
/// of the hops' entry points.
#[inline(always)]
pub(super) fn check_lengths<const N: usize>(lens: [(&'static str, usize, usize); N]) -> Result<(), LongHopError> {
    for (what, got, expected) in lens {
        LengthError::check_exact(what, expected, got).map_err(LongHopError::BufferLength)?;
    }
    Ok(())
}

impl fmt::Display for LongHopError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LongHopError::BufferLength(e) => write!(f, "{e}"),
            LongHopError::UnsupportedFftSize(n) => write!(f, "no {n}-point FFT (powers of two 16..=4096)"),
            LongHopError::Distance(z) => write!(f, "long-hop distance {z} m is not finite"),
            LongHopError::Taper(t) => write!(f, "band-edge taper {t} is not in [0, 1]"),
            LongHopError::Tolerance(t) => write!(f, "halo tolerance {t} is outside the measured 1e-4..=1e-2"),
            LongHopError::NoPracticalHalo => {
                write!(f, "a tiled long hop needs a band-edge taper (hard-edge halos are thousands of pixels)")
            }
            LongHopError::TileTooSmall { tile, halo } => {
                write!(f, "a {tile}-px tile with a {halo}-px halo leaves no output or undersamples H")
            }
        }
    }
}

impl core::error::Error for LongHopError {}
