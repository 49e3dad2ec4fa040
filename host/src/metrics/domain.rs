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

/// sRGB encoding of one linear intensity, clipped to [0, 1] first (NaN maps to 0).
pub fn linear_to_srgb(v: f64) -> f64 {
    let v = if v > 0.0 { v.min(1.0) } else { 0.0 };
    if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}

/// A linear-intensity plane converted to `domain`. Negative intensities (rounding) count as 0 for the
/// amplitude, so the result is never NaN for finite input.
pub fn to_domain(linear: &Plane, domain: Domain) -> Plane {
    match domain {
        Domain::Amplitude => linear.map(|&v| v.max(0.0).sqrt()),
        Domain::Linear => linear.clone(),
        Domain::Srgb => linear.map(|&v| linear_to_srgb(v)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn known_values() {
        // sRGB: 0.5 linear encodes to 0.7353569830524495 (1.055 * 0.5^(1/2.4) - 0.055).
        assert!((linear_to_srgb(0.5) - 0.735_356_983_052_449_5).abs() < 1e-15);
        assert!((linear_to_srgb(0.001) - 0.012_92).abs() < 1e-17);
        assert!((linear_to_srgb(2.0) - 1.0).abs() < 1e-15);
        assert_eq!(linear_to_srgb(-1.0), 0.0);
        assert_eq!(linear_to_srgb(f64::NAN), 0.0);
        let p = Grid::from_vec(2, 1, vec![0.25, -1e-18]).unwrap();
        assert_eq!(to_domain(&p, Domain::Amplitude).data(), &[0.5, 0.0]);
        assert_eq!(to_domain(&p, Domain::Linear), p);
    }
}
