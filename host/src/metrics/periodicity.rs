//! How much of an image's error repeats with a period: the error's power at the period's spatial
//! harmonics against the power at the neighbouring frequencies.
//!
//! A tile-periodic random phase can print its tile into the speckle: a pattern that PSNR does not see and
//! an eye does. Over a region that is a whole number of periods (`R_x = W / P_x` by `R_y = H / P_y`
//! copies), a pattern that repeats with the period has its power only at the harmonic bins
//! `(k R_x, l R_y)`; error without that structure has about the same power there as at the bins next to
//! them (its spectrum varies slowly from bin to bin, white or not). The ratio of the harmonics' mean power
//! to the mean power of bins half-way to the next harmonics (a ring of eight around each; on the axes,
//! where the straight edges of a scene put lines of power, the four non-harmonic bins nearest the
//! half-way point either side along the axis; DC left out) is then 1 (0 dB) for error that does not
//! repeat, and grows with the share that does. Half-way, because a scene's content modulates a periodic
//! share and spreads each harmonic over the bins next to it. A scene's own spectrum can still bias the
//! null by a dB or two (measure free phases at the same period beside periodic ones). Statistical spread:
//! the error is real, so its bins come in conjugate pairs, about `P_x P_y / 2` independent harmonic
//! powers (exponential variables) against eight times as many neighbours, about `6.5 / sqrt(P_x P_y)` dB
//! (0.1 dB at 64 x 64, 0.2 dB at 32 x 32).

use num_complex::Complex64;

use super::MetricError;
use crate::grid::{Field, Plane};
use crate::reference::fft::Fft2;

/// The error's power at the harmonics of `(px, py)` over its power at their neighbours, in dB, on the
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
    let power = |kx: usize, ky: usize| grid.data()[(ky % ch) * cw + kx % cw].norm_sqr();
    // The neighbours are the bins half-way to the next harmonics, where a periodic share spread by the
    // scene's envelope has faded: the ring of eight around the bin, or on an axis (where the straight
    // edges of a scene put lines of power) the four non-harmonic bins nearest the half-way point either
    // side along the axis. The offsets are the same for every harmonic (taken modulo the grid).
    let along = |r: usize, n: usize| -> Vec<usize> {
        let mut d: Vec<usize> = (1..r).collect();
        d.sort_by_key(|&d| d.abs_diff(r / 2));
        d.truncate(4);
        d.into_iter().flat_map(|d| [d, 8 * n - d]).collect()
    };
    let on_x: Vec<(usize, usize)> = along(rx, cw).into_iter().map(|d| (d, 0)).collect();
    let on_y: Vec<(usize, usize)> = along(ry, ch).into_iter().map(|d| (0, d)).collect();
    let (hx, hy) = ((rx / 2).max(1), (ry / 2).max(1));
    let (mx, my) = (8 * cw - hx, 8 * ch - hy);
    let around = [(hx, 0), (mx, 0), (0, hy), (0, my), (hx, hy), (mx, hy), (hx, my), (mx, my)];
    let (mut harmonic, mut neighbours, mut count) = (0.0, 0.0, 0usize);
    for i in 0..px {
        for j in 0..py {
            if i == 0 && j == 0 {
                continue;
            }
            let (kx, ky) = (i * rx, j * ry);
            harmonic += power(kx, ky);
            let ring: &[(usize, usize)] = if ky == 0 {
                &on_x
            } else if kx == 0 {
                &on_y
            } else {
                &around
            };
            for &(dx, dy) in ring {
                neighbours += power(kx + dx, ky + dy);
                count += 1;
            }
        }
    }
    // Harmonics and neighbours counted alike: each harmonic stands for one bin, each ring for its mean.
    let (nh, nr) = ((px * py - 1) as f64, count as f64);
    let other = neighbours / nr * nh;
    if count == 0 || other.is_nan() || other <= 0.0 {
        return Err(MetricError::ZeroDenominator {
            what: WHAT,
            quantity: "the power beside the harmonics",
            value: other,
        });
    }
    // No power at all at the harmonics reads as -200 dB rather than minus infinity.
    Ok(10.0 * (harmonic / other).max(1e-20).log10())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn noise(w: usize, h: usize, seed: u64) -> Plane {
        let mut rng = SplitMix64::new(seed);
        Plane::from_fn(w, h, |_, _| rng.range(-1.0, 1.0))
    }

    /// Error that does not repeat: 0 dB within the spread the module docs derive (6.5 / 32 = 0.2 dB at
    /// 32 x 32; 0.8 dB is four of those), for white noise and for low-pass noise, whose power falls
    /// from the centre of the spectrum outwards (a comparison with all other frequencies would not be 0 dB
    /// there).
    #[test]
    fn error_that_does_not_repeat_shows_no_excess() {
        let white = noise(256, 192, 3);
        let e = harmonic_excess_db(&white, (32, 32)).unwrap();
        assert!(e.abs() < 0.8, "white: {e}");
        let d = white.data();
        let smooth = Plane::from_fn(256, 192, |x, y| {
            (d[y * 256 + x] + d[y * 256 + (x + 1) % 256] + d[((y + 1) % 192) * 256 + x]) / 3.0
        });
        let e = harmonic_excess_db(&smooth, (32, 32)).unwrap();
        assert!(e.abs() < 0.8, "steep spectrum: {e}");
    }

    /// A pattern that repeats exactly has its power only at the harmonics; mixed with as much noise as
    /// pattern (share 1/2), the excess is 10 log10(1 + copies) (harmonic bins hold the pattern's power
    /// once per copy, the neighbours only the noise): 8 x 6 = 48 copies, 16.9 dB; asked within 1 dB.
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
        // The smallest regions are measured (or refused), never a panic: a period of one pixel has no
        // harmonic but DC; two periods of two pixels wrap the rings round the spectrum.
        assert!(harmonic_excess_db(&noise(2, 2, 4), (1, 1)).is_err());
        assert!(harmonic_excess_db(&noise(4, 4, 4), (2, 2)).unwrap().is_finite());
    }
}
