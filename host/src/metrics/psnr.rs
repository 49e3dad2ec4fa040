//! Peak signal-to-noise ratio, after scaling the reconstruction to the target.
//!
//! A hologram's absolute brightness is arbitrary (laser power, the random-phase energy spread), so PSNR is
//! taken after a scale: the closed-form least-squares one (neural-holography, TMNH) or the mean ratio the
//! Instant RPH loss uses (docs/DESIGN.md section 7). Both functions return the scale, so the two can be compared.

use super::basic::{ls_scale_unchecked, scaled_mse};
use super::error::{MetricError, check_finite, check_pair, check_positive};
use crate::grid::Plane;

/// The default peak value: images normalised to [0, 1].
pub const DEFAULT_PEAK: f64 = 1.0;

/// A PSNR and how it was obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Psnr {
    /// `10 log10(peak^2 / mse)`, decibels; `f64::INFINITY` when the scaled reconstruction equals the target.
    pub db: f64,
    /// The scale applied to the reconstruction before the error was taken (1 for [`psnr`]).
    pub scale: f64,
    /// Mean squared error of the scaled reconstruction against the target.
    pub mse: f64,
}

fn checked(what: &'static str, recon: &Plane, target: &Plane, peak: f64) -> Result<(), MetricError> {
    check_pair(what, recon, target)?;
    check_positive(what, "peak", peak)?;
    check_finite(what, recon.data())?;
    check_finite(what, target.data())
}

fn finish(recon: &Plane, target: &Plane, peak: f64, scale: f64) -> Psnr {
    // A scale that overflowed (a denominator that is subnormal) is treated like a zero reconstruction.
    let scale = if scale.is_finite() { scale } else { 0.0 };
    let mse = scaled_mse(recon, target, scale);
    let db = if mse > 0.0 { 10.0 * (peak * peak / mse).log10() } else { f64::INFINITY };
    Psnr { db, scale, mse }
}

/// PSNR of `recon` against `target` without any scale (both in the same domain: amplitude, linear
/// intensity or sRGB; `peak` is the largest value of that domain, [`DEFAULT_PEAK`] for [0, 1] images).
pub fn psnr(recon: &Plane, target: &Plane, peak: f64) -> Result<Psnr, MetricError> {
    checked("psnr", recon, target, peak)?;
    Ok(finish(recon, target, peak, 1.0))
}

/// PSNR after the least-squares scale `s = sum(r t) / sum(r^2)` (neural-holography's metric; it applies
/// it to amplitudes, but any domain works as long as both inputs share it).
///
/// A zero reconstruction gets `s = 0`: the error is then `mean(t^2)`, and the PSNR is finite unless the
/// target is zero too (then `INFINITY`).
pub fn psnr_least_squares(recon: &Plane, target: &Plane, peak: f64) -> Result<Psnr, MetricError> {
    checked("psnr_least_squares", recon, target, peak)?;
    Ok(finish(recon, target, peak, ls_scale_unchecked(recon, target)))
}

/// PSNR after the mean-ratio scale `s = mean(t) / mean(r)` of the Instant RPH loss (docs/DESIGN.md section 7;
/// the paper applies it to linear intensity).
///
/// A reconstruction with zero mean gets `s = 0`, as in [`psnr_least_squares`].
pub fn psnr_mean_ratio(recon: &Plane, target: &Plane, peak: f64) -> Result<Psnr, MetricError> {
    checked("psnr_mean_ratio", recon, target, peak)?;
    let (sr, st) = recon.data().iter().zip(target.data()).fold((0.0, 0.0), |(a, b), (&r, &t)| (a + r, b + t));
    let scale = if sr != 0.0 { st / sr } else { 0.0 };
    Ok(finish(recon, target, peak, scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::rng::SplitMix64;

    #[test]
    fn exact_and_scaled_copies_are_infinite() {
        let t = Grid::from_fn(4, 3, |x, y| 0.1 + 0.05 * (x + 4 * y) as f64);
        let p = psnr(&t, &t, DEFAULT_PEAK).unwrap();
        assert_eq!((p.db, p.scale, p.mse), (f64::INFINITY, 1.0, 0.0));
        let r = t.map(|v| v * 0.25);
        let ls = psnr_least_squares(&r, &t, DEFAULT_PEAK).unwrap();
        assert!((ls.scale - 4.0).abs() < 1e-12 && ls.db > 250.0, "{ls:?}");
        let mr = psnr_mean_ratio(&r, &t, DEFAULT_PEAK).unwrap();
        assert!((mr.scale - 4.0).abs() < 1e-12 && mr.db > 250.0, "{mr:?}");
    }

    #[test]
    fn constant_error_hand_computed() {
        // Every sample off by 0.1: mse = 0.01, PSNR = 20 dB at peak 1 and 20 + 20 log10(2) at peak 2.
        let t = Grid::new(3, 3, 0.5);
        let r = Grid::new(3, 3, 0.6);
        let p = psnr(&r, &t, 1.0).unwrap();
        assert!((p.mse - 0.01).abs() < 1e-15 && (p.db - 20.0).abs() < 1e-12);
        assert!((psnr(&r, &t, 2.0).unwrap().db - (20.0 + 20.0 * 2f64.log10())).abs() < 1e-12);
        // Mean ratio on a constant image removes the error entirely: s = 0.5 / 0.6.
        let mr = psnr_mean_ratio(&r, &t, 1.0).unwrap();
        assert!((mr.scale - 0.5 / 0.6).abs() < 1e-15 && mr.mse < 1e-30);
    }

    #[test]
    fn least_squares_with_orthogonal_noise_matches_the_analytic_error() {
        // r = t + n with sum(n t) = 0: s = T / (T + N) and mse(s r, t) = T N / ((T + N) n), with T = |t|^2,
        // N = |n|^2, n the pixel count. t is constant 0.5 and n a +-0.1 checkerboard.
        let (w, h) = (8, 6);
        let t = Grid::new(w, h, 0.5);
        let r = Grid::from_fn(w, h, |x, y| 0.5 + if (x + y) % 2 == 0 { 0.1 } else { -0.1 });
        let n = (w * h) as f64;
        let (tt, nn) = (0.25 * n, 0.01 * n);
        let p = psnr_least_squares(&r, &t, 1.0).unwrap();
        assert!((p.scale - tt / (tt + nn)).abs() < 1e-14);
        let mse = tt * nn / ((tt + nn) * n);
        assert!((p.mse - mse).abs() < 1e-15);
        assert!((p.db + 10.0 * mse.log10()).abs() < 1e-10);
    }

    #[test]
    fn gaussian_noise_of_known_level() {
        // PSNR of t + N(0, sigma^2) is -20 log10(sigma) at peak 1; with 4096 samples the MSE estimate has a
        // relative spread of sqrt(2 / 4096) = 2.2 % (0.1 dB), so 0.5 dB is a 5-sigma bound.
        let mut rng = SplitMix64::new(7);
        let sigma = 0.02;
        let t = Grid::from_fn(64, 64, |x, y| 0.2 + 0.6 * ((x * y) % 17) as f64 / 16.0);
        let r = t.map(|v| v + sigma * rng.normal());
        let p = psnr(&r, &t, 1.0).unwrap();
        assert!((p.db - (-20.0 * sigma.log10())).abs() < 0.5, "{p:?}");
        let ls = psnr_least_squares(&r, &t, 1.0).unwrap();
        assert!(ls.db >= p.db - 1e-9, "the least-squares scale cannot do worse than s = 1");
    }

    #[test]
    fn zero_reconstruction_is_defined() {
        let t = Grid::new(2, 2, 0.5);
        let z = Grid::new(2, 2, 0.0);
        for p in [psnr_least_squares(&z, &t, 1.0).unwrap(), psnr_mean_ratio(&z, &t, 1.0).unwrap()] {
            assert_eq!(p.scale, 0.0);
            assert_eq!(p.mse, 0.25);
            assert!((p.db - 10.0 * 4f64.log10()).abs() < 1e-12);
        }
        assert_eq!(psnr_least_squares(&z, &z, 1.0).unwrap().db, f64::INFINITY);
        // A subnormal reconstruction would overflow the scale: treated as zero.
        let tiny = Grid::new(2, 2, 1e-310);
        assert_eq!(psnr_mean_ratio(&tiny, &Grid::new(2, 2, 1e10), 1.0).unwrap().scale, 0.0);
    }

    #[test]
    fn rejects_bad_inputs() {
        let a = Grid::new(2, 2, 0.5);
        assert!(matches!(psnr(&a, &Grid::new(2, 3, 0.5), 1.0), Err(MetricError::ShapeMismatch { .. })));
        assert!(matches!(psnr(&a, &a, 0.0), Err(MetricError::Parameter { name: "peak", .. })));
        assert!(matches!(psnr(&a, &a, f64::NAN), Err(MetricError::Parameter { .. })));
        let e: Plane = Grid::new(0, 0, 0.0);
        assert!(matches!(psnr_mean_ratio(&e, &e, 1.0), Err(MetricError::Empty { .. })));
        assert!(matches!(
            psnr_least_squares(&a, &Grid::new(2, 2, f64::INFINITY), 1.0),
            Err(MetricError::NonFinite { .. })
        ));
    }
}
