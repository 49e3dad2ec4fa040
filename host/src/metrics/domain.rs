//! Conversions from linear intensity to the other two domains metrics are reported in.
//!
//! neural-holography reports PSNR/SSIM on amplitude, linear intensity and sRGB; converting with one
//! function keeps the three consistent.

use crate::grid::Plane;

/// The domain a plane's values are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// Field amplitude |U| = sqrt(intensity).
    Amplitude,
    /// Linear intensity |U|^2 (what the eye integrates; MPI colour is stored decoded to this).
    Linear,
    /// sRGB-encoded display value (IEC 61966-2-1) of the intensity clipped to [0, 1].
    Srgb,
}

impl Domain {
    /// Lower-case name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Amplitude => "amp",
            Domain::Linear => "lin",
            Domain::Srgb => "srgb",
        }
    }
}

/// A linear-intensity plane converted to `domain`. Negative intensities (rounding) count as 0 for the
/// amplitude, so the result is never NaN for finite input.
pub fn to_domain(linear: &Plane, domain: Domain) -> Plane {
    match domain {
        Domain::Amplitude => linear.map(|&v| v.max(0.0).sqrt()),
        Domain::Linear => linear.clone(),
        Domain::Srgb => linear.map(|&v| crate::srgb::encode(v)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn known_values() {
        let p = Grid::from_vec(2, 1, vec![0.25, -1e-18]).unwrap();
        assert_eq!(to_domain(&p, Domain::Amplitude).data(), &[0.5, 0.0]);
        assert_eq!(to_domain(&p, Domain::Linear), p);
    }
}
