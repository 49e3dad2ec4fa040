//! How much of an image's error repeats with a period: the error's power at the period's spatial
//! harmonics against the power at every other frequency.
//!
//! A tile-periodic random phase can print its tile into the speckle: a pattern that PSNR does not see and
//! an eye does. Over a region that is a whole number of periods (`R_x = W / P_x` by `R_y = H / P_y`
//! copies), a pattern that repeats with the period has its power only at the harmonic bins
//! `(k R_x, l R_y)`; error without that structure spreads over all bins alike. The ratio of the mean power
//! at the harmonics (DC left out) to the mean power elsewhere is then 1 (0 dB) for error that does not
//! repeat, and grows with the share of the error that does. Its statistical spread is that of a mean of
//! `P_x P_y - 1` exponential variables: about `4.3 / sqrt(P_x P_y)` dB (0.07 dB at 64 x 64).

use num_complex::Complex64;

use super::MetricError;
use crate::grid::{Field, Plane};
use crate::reference::fft::Fft2;

/// The error's power at the harmonics of `(px, py)` over its power elsewhere, in dB, measured on the
/// top-left `floor(W / px) px x floor(H / py) py` pixels (a whole number of periods, at least two in
/// each direction).
pub fn harmonic_excess_db(error: &Plane, (px, py): (usize, usize)) -> Result<f64, MetricError> {
    const WHAT: &str = "harmonic excess";
    let (w, h) = error.shape();
    if let Some(index) = error.data().iter().position(|v| !v.is_finite()) {
        return Err(MetricError::NonFinite { what: WHAT, index });
    }
    if px == 0 || py == 0 {
        return Err(MetricError::Parameter { what: WHAT, name: "period", value: 0.0, reason: "must be at least 1" });
    }
    let (rx, ry) = (w / px, h / py);
    if rx < 2 || ry < 2 {
        return Err(MetricError::TooSmall { what: WHAT, got: (w, h), min: 2 * px.max(py) });
    }
    let (cw, ch) = (rx * px, ry * py);
    let mut grid = Field::from_fn(cw, ch, |x, y| Complex64::new(error.data()[y * w + x], 0.0));
    Fft2::new().forward(&mut grid);
    let (mut harmonic, mut nh, mut other, mut no) = (0.0, 0usize, 0.0, 0usize);
    for ky in 0..ch {
        for kx in 0..cw {
            if kx == 0 && ky == 0 {
                continue;
            }
            let p = grid.data()[ky * cw + kx].norm_sqr();
            if kx % rx == 0 && ky % ry == 0 {
                harmonic += p;
                nh += 1;
            } else {
                other += p;
                no += 1;
            }
        }
    }
    if nh == 0 || no == 0 || other <= 0.0 {
        return Err(MetricError::ZeroDenominator { what: WHAT, quantity: "the power off the harmonics", value: other });
    }
    Ok(10.0 * ((harmonic / nh as f64) / (other / no as f64)).log10())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn noise(w: usize, h: usize, seed: u64) -> Plane {
        let mut rng = SplitMix64::new(seed);
        Plane::from_fn(w, h, |_, _| rng.range(-1.0, 1.0))
    }

    /// White noise does not repeat: 0 dB within the spread the module docs derive (4.3 / 32 = 0.13 dB
    /// at 32 x 32; 0.5 dB is four of those).
    #[test]
    fn white_noise_shows_no_excess() {
        let e = harmonic_excess_db(&noise(256, 192, 3), (32, 32)).unwrap();
        assert!(e.abs() < 0.5, "{e}");
    }

    /// A pattern that repeats exactly has its power only at the harmonics; mixed with as much noise as
    /// pattern, the excess is about 10 log10(1 + copies) (harmonic bins hold the pattern's power once per
    /// copy): 8 x 6 = 48 copies, 16.9 dB; the test asks for it within 1 dB.
    #[test]
    fn a_repeated_tile_shows_its_copies() {
        let tile = noise(32, 32, 5);
        let n = noise(256, 192, 6);
        let mixed = Plane::from_fn(256, 192, |x, y| tile.data()[(y % 32) * 32 + x % 32] + n.data()[y * 256 + x]);
        let e = harmonic_excess_db(&mixed, (32, 32)).unwrap();
        let want = 10.0 * (1.0f64 + 48.0).log10();
        assert!((e - want).abs() < 1.0, "{e} against {want}");
        // A period that does not divide the frame is measured on the whole periods only.
        let e = harmonic_excess_db(&Plane::from_fn(250, 190, |x, y| mixed.data()[y * 256 + x]), (32, 32)).unwrap();
        assert!(e > 10.0, "{e}");
    }

    #[test]
    fn refuses_what_it_cannot_measure() {
        assert!(harmonic_excess_db(&noise(64, 64, 1), (0, 8)).is_err());
        assert!(harmonic_excess_db(&noise(64, 64, 1), (40, 8)).is_err());
        let mut p = noise(64, 64, 1);
        p.data_mut()[5] = f64::NAN;
        assert!(harmonic_excess_db(&p, (8, 8)).is_err());
        assert!(harmonic_excess_db(&Plane::new(64, 64, 0.0), (8, 8)).is_err());
    }
}
