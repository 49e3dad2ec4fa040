//! Zero padding for linear (non-wrapping) convolution, and the padded FFT grid.
//!
//! The ASM multiplies spectra, which is a *circular* convolution: light that leaves one side of the grid
//! comes back on the other. Padding each side by the diffraction spread `|z| tan(asin(lambda / 2p)) / p`
//! (the farthest any propagating order travels) keeps the cropped output free of wrap-around (docs/DESIGN.md
//! section 3). The padded sides are then rounded up to 2-3-5-7-smooth FFT sizes; the extra goes to the
//! right and bottom, so the field always sits at offset (pad, pad).

use super::error::{ReferenceError, check};
use super::fft::smooth_size;

/// The largest padded side accepted, samples (a 65536 x 65536 complex grid is already 64 GiB).
pub const MAX_PADDED_SIDE: usize = 65_536;

/// How much zero padding a propagation uses per side.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Padding {
    /// The diffraction spread over the propagation distance, rounded up (the default).
    #[default]
    Spread,
    /// A multiple of the diffraction spread, rounded up (finite, >= 0). The hard band edge makes the padded
    /// result converge slowly: ~7e-3 relative L2 at 1x, ~3e-3 at 2x, ~2e-3 at 3x on a random field.
    SpreadMultiple(f64),
    /// Exactly this many pixels per side (then rounded up to a smooth FFT size on the right/bottom).
    Pixels(usize),
    /// No padding, no size rounding: a periodic (circular) propagation on the field's own grid.
    Periodic,
}

impl Padding {
    /// Pixels per side for a diffraction spread of `spread_px` pixels.
    pub fn per_side(&self, spread_px: f64) -> Result<usize, ReferenceError> {
        let spread = check("diffraction spread (px)", spread_px, |s| s >= 0.0, "finite and >= 0")?;
        let px = match *self {
            Padding::Spread => spread.ceil(),
            Padding::SpreadMultiple(m) => {
                let m = check("padding spread multiple", m, |m| m >= 0.0, "finite and >= 0")?;
                (m * spread).ceil()
            }
            Padding::Pixels(p) => return Ok(p),
            Padding::Periodic => return Ok(0),
        };
        if px <= MAX_PADDED_SIDE as f64 {
            Ok(px as usize)
        } else {
            Err(ReferenceError::Parameter {
                name: "padding per side (px)",
                value: px,
                reason: "the padded grid would exceed MAX_PADDED_SIDE",
            })
        }
    }
}

/// Lateral spread of the diffraction cone over `z`, pixels: `|z| tan(asin(lambda / 2 pitch)) / pitch`.
///
/// The same formula as `Optics::spread_px`, for callers that have a raw pitch and wavelength.
pub fn spread_px(pitch: f64, wavelength: f64, z: f64) -> f64 {
    z.abs() * (wavelength / (2.0 * pitch)).asin().tan() / pitch
}

/// Where a `width` x `height` field sits inside its padded FFT grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PaddedGrid {
    /// Padded width (FFT length along x).
    pub width: usize,
    /// Padded height (FFT length along y).
    pub height: usize,
    /// Column of the field's first sample.
    pub left: usize,
    /// Row of the field's first sample.
    pub top: usize,
}

impl PaddedGrid {
    /// The grid for a `width` x `height` field padded by `pad` per side. With `periodic`, `pad` must be 0
    /// and the sizes stay exact (rounding them up would change the period); otherwise the sides are rounded
    /// up to smooth FFT sizes.
    pub fn new(width: usize, height: usize, pad: usize, periodic: bool) -> Result<Self, ReferenceError> {
        let too_large = |w: usize, h: usize| ReferenceError::TooLarge { width: w, height: h, limit: MAX_PADDED_SIDE };
        let side = |n: usize| -> Option<usize> {
            let raw = n.checked_add(pad.checked_mul(2)?)?;
            if periodic { Some(raw) } else { smooth_size(raw.min(MAX_PADDED_SIDE + 1)) }
        };
        match (side(width), side(height)) {
            (Some(w), Some(h)) if w <= MAX_PADDED_SIDE && h <= MAX_PADDED_SIDE => {
                Ok(PaddedGrid { width: w, height: h, left: pad, top: pad })
            }
            (w, h) => Err(too_large(w.unwrap_or(usize::MAX), h.unwrap_or(usize::MAX))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_spreads_at_100_mm() {
        // docs/DESIGN.md section 3 quotes 193 / 223 / 283 px for 450 / 520 / 660 nm at 100 mm, 10.8 um: the
        // spreads are 192.9 / 222.97 / 283.09 px, so rounded up (no wrap-around) the red one is 284, as
        // `Optics::long_hop_padding_px` also gives.
        for (lambda, px) in [(450e-9, 193), (520e-9, 223), (660e-9, 284)] {
            let pad = Padding::Spread.per_side(spread_px(10.8e-6, lambda, 0.1)).unwrap();
            assert_eq!(pad, px, "{lambda}");
        }
        assert_eq!(spread_px(10.8e-6, 520e-9, -0.1), spread_px(10.8e-6, 520e-9, 0.1));
    }

    #[test]
    fn padding_options() {
        assert_eq!(Padding::SpreadMultiple(2.0).per_side(10.2).unwrap(), 21);
        assert_eq!(Padding::Pixels(7).per_side(1000.0).unwrap(), 7);
        assert_eq!(Padding::Periodic.per_side(1000.0).unwrap(), 0);
        assert!(Padding::SpreadMultiple(f64::NAN).per_side(1.0).is_err());
        assert!(Padding::SpreadMultiple(-1.0).per_side(1.0).is_err());
        assert!(Padding::Spread.per_side(f64::INFINITY).is_err());
        assert!(Padding::Spread.per_side(1e12).is_err());
    }

    #[test]
    fn padded_grids() {
        let g = PaddedGrid::new(1280, 800, 283, false).unwrap();
        assert_eq!(g, PaddedGrid { width: 1875, height: 1372, left: 283, top: 283 });
        let p = PaddedGrid::new(11, 13, 0, true).unwrap();
        assert_eq!((p.width, p.height), (11, 13));
        assert!(PaddedGrid::new(10, 10, usize::MAX / 2, false).is_err());
        assert!(PaddedGrid::new(10, 10, MAX_PADDED_SIDE, false).is_err());
    }
}
