//! Speckle contrast `std / mean` of a reconstruction's linear intensity over regions where the target is
//! flat.
//!
//! Only flat regions separate speckle from image content: anywhere else the target's own variation would
//! count as noise. Fully developed speckle (exponential intensity statistics) has contrast 1; a
//! speckle-free reconstruction of a flat region has 0.

use super::error::{MetricError, check_finite, check_pair};
use crate::grid::{Grid, Plane};

/// How [`flat_mask`] finds flat regions of a target (linear intensity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatRegion {
    /// Half the side of the square window the local statistics are taken over (2: a 5 x 5 window).
    pub half_window: usize,
    /// Largest local (population) standard deviation of the target still called flat (absolute, in the
    /// target's units).
    pub max_std: f64,
    /// Smallest target value (the pixel's and its window's mean) accepted: dark regions carry no speckle
    /// statistics and would divide by almost zero.
    pub min_mean: f64,
}

impl Default for FlatRegion {
    /// A 5 x 5 window, local std at most 0.01, intensity at least 0.05 (for targets in [0, 1]).
    fn default() -> Self {
        FlatRegion { half_window: 2, max_std: 0.01, min_mean: 0.05 }
    }
}

/// A speckle contrast and the statistics it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeckleContrast {
    /// `std / mean` (population standard deviation).
    pub contrast: f64,
    /// Mean of the measured quantity over the selected pixels.
    pub mean: f64,
    /// Its population standard deviation.
    pub std: f64,
    /// Number of pixels used.
    pub pixels: usize,
}

/// Pixels where `target` (linear intensity) is flat: the `(2 half_window + 1)^2` window around the pixel
/// lies inside the image, its standard deviation is at most `max_std`, and both its mean and the pixel are
/// at least `min_mean`. Pixels nearer the border than `half_window` are never selected, so no padding rule
/// enters. Cost: `O(pixels * window)`, computed two-pass so the variance is never negative.
pub fn flat_mask(target: &Plane, region: &FlatRegion) -> Result<Grid<bool>, MetricError> {
    const WHAT: &str = "flat_mask";
    if target.is_empty() {
        return Err(MetricError::Empty { what: WHAT });
    }
    check_finite(WHAT, target.data())?;
    for (name, v) in [("max_std", region.max_std), ("min_mean", region.min_mean)] {
        if !v.is_finite() {
            return Err(MetricError::Parameter { what: WHAT, name, value: v, reason: "must be finite" });
        }
    }
    let (w, h) = target.shape();
    let hw = region.half_window;
    let mut mask = Grid::new(w, h, false);
    let side = match hw.checked_mul(2).and_then(|s| s.checked_add(1)) {
        Some(s) if s <= w && s <= h => s,
        _ => return Ok(mask),
    };
    let n = (side * side) as f64;
    for y in hw..h - hw {
        for x in hw..w - hw {
            let rows = || (y - hw..=y + hw).flat_map(|yy| target.row(yy)[x - hw..=x + hw].iter().copied());
            let mean = rows().sum::<f64>() / n;
            let var = rows().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
            mask[(x, y)] = var.sqrt() <= region.max_std && mean >= region.min_mean && target[(x, y)] >= region.min_mean;
        }
    }
    Ok(mask)
}

fn stats(what: &'static str, values: impl Iterator<Item = f64> + Clone) -> Result<SpeckleContrast, MetricError> {
    let (pixels, sum) = values.clone().fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    if pixels == 0 {
        return Err(MetricError::NoPixels { what });
    }
    let mean = sum / pixels as f64;
    if mean.is_nan() || mean <= 0.0 {
        return Err(MetricError::ZeroDenominator { what, quantity: "the mean over the region", value: mean });
    }
    let std = (values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / pixels as f64).sqrt();
    Ok(SpeckleContrast { contrast: std / mean, mean, std, pixels })
}

/// Speckle contrast `std(r) / mean(r)` of the reconstruction `recon` (linear intensity) over the pixels
/// where `mask` is true. Fails when the mask selects nothing or the mean there is not positive.
///
/// The mask should cover one flat level of the target: over several levels their differences add to the
/// std. [`speckle_contrast`] handles that by dividing by the target.
pub fn speckle_contrast_masked(recon: &Plane, mask: &Grid<bool>) -> Result<SpeckleContrast, MetricError> {
    const WHAT: &str = "speckle_contrast_masked";
    check_pair(WHAT, recon, mask)?;
    check_finite(WHAT, recon.data())?;
    stats(WHAT, recon.data().iter().zip(mask.data()).filter(|(_, m)| **m).map(|(&r, _)| r))
}

/// Speckle contrast of `recon` (linear intensity) over the flat regions of `target` (linear intensity)
/// found by [`flat_mask`], measured on the ratio `r / t`, so that flat regions at different levels
/// do not add their level differences to the std. On a single flat level this is `std(r) / mean(r)`;
/// `mean` and `std` are those of the ratio, and any global scale of `recon` cancels.
pub fn speckle_contrast(recon: &Plane, target: &Plane, region: &FlatRegion) -> Result<SpeckleContrast, MetricError> {
    const WHAT: &str = "speckle_contrast";
    check_pair(WHAT, recon, target)?;
    check_finite(WHAT, recon.data())?;
    if region.min_mean.is_nan() || region.min_mean <= 0.0 {
        return Err(MetricError::Parameter {
            what: WHAT,
            name: "min_mean",
            value: region.min_mean,
            reason: "must be above zero: the target divides the reconstruction",
        });
    }
    let mask = flat_mask(target, region)?;
    let ratio = recon.data().iter().zip(target.data()).zip(mask.data()).filter(|(_, m)| **m).map(|((&r, &t), _)| r / t);
    stats(WHAT, ratio)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Intensity of a circular complex Gaussian field: exponentially distributed, contrast 1.
    fn speckle(w: usize, h: usize, level: &Plane, seed: u64) -> Plane {
        let mut rng = SplitMix64::new(seed);
        Grid::from_fn(w, h, |x, y| {
            let (re, im) = (rng.normal(), rng.normal());
            level[(x, y)] * 0.5 * (re * re + im * im)
        })
    }

    #[test]
    fn fully_developed_speckle_has_contrast_one() {
        // 128 x 128 samples; the estimator's standard error for exponential statistics is about
        // sqrt(2 / n) ~ 1.1e-2 here, so 0.05 is a ~4.5-sigma bound.
        let t = Grid::new(128, 128, 0.5);
        let r = speckle(128, 128, &t, 42);
        let s = speckle_contrast(&r, &t, &FlatRegion::default()).unwrap();
        assert_eq!(s.pixels, 124 * 124);
        assert!((s.contrast - 1.0).abs() < 0.05, "{s:?}");
        let m = speckle_contrast_masked(&r, &flat_mask(&t, &FlatRegion::default()).unwrap()).unwrap();
        assert!((m.contrast - s.contrast).abs() < 1e-12, "one level: ratio and plain agree");
    }

    #[test]
    fn two_levels_with_an_edge() {
        // Left half 0.2, right half 0.8: the 5 x 5 windows straddling the edge (4 columns) are not flat.
        let t = Grid::from_fn(64, 32, |x, _| if x < 32 { 0.2 } else { 0.8 });
        let mask = flat_mask(&t, &FlatRegion::default()).unwrap();
        assert_eq!(mask.data().iter().filter(|m| **m).count(), (60 - 4) * 28);
        assert!(!mask[(30, 10)] && !mask[(33, 10)] && mask[(29, 10)] && mask[(34, 10)]);
        // A speckle-free reconstruction (any scale): 0 by the ratio, the level mix by the plain variant.
        let r = t.map(|v| 3.0 * v);
        assert!(speckle_contrast(&r, &t, &FlatRegion::default()).unwrap().contrast < 1e-15);
        assert!(speckle_contrast_masked(&r, &mask).unwrap().contrast > 0.5);
        let s = speckle_contrast(&speckle(64, 32, &t, 3), &t, &FlatRegion::default()).unwrap();
        assert!((s.contrast - 1.0).abs() < 0.1, "{s:?}");
    }

    #[test]
    fn hand_computed_masked() {
        // Values 1, 3 selected: mean 2, std 1, contrast 0.5.
        let r = Grid::from_vec(3, 1, vec![1.0, 100.0, 3.0]).unwrap();
        let m = Grid::from_vec(3, 1, vec![true, false, true]).unwrap();
        assert_eq!(
            speckle_contrast_masked(&r, &m).unwrap(),
            SpeckleContrast { contrast: 0.5, mean: 2.0, std: 1.0, pixels: 2 }
        );
    }

    #[test]
    fn degenerate_inputs_are_errors_not_nan() {
        let t = Grid::new(8, 8, 0.5);
        let z = Grid::new(8, 8, 0.0);
        assert!(matches!(speckle_contrast(&z, &t, &FlatRegion::default()), Err(MetricError::ZeroDenominator { .. })));
        // Dark target: nothing flat and bright enough.
        assert!(matches!(speckle_contrast(&t, &z, &FlatRegion::default()), Err(MetricError::NoPixels { .. })));
        // Window larger than the image, or absurdly large.
        let big = FlatRegion { half_window: 4, ..FlatRegion::default() };
        assert!(flat_mask(&t, &big).unwrap().data().iter().all(|m| !m));
        let huge = FlatRegion { half_window: usize::MAX, ..FlatRegion::default() };
        assert!(flat_mask(&t, &huge).unwrap().data().iter().all(|m| !m));
        let bad = FlatRegion { min_mean: 0.0, ..FlatRegion::default() };
        assert!(matches!(speckle_contrast(&t, &t, &bad), Err(MetricError::Parameter { .. })));
        assert!(matches!(speckle_contrast_masked(&t, &Grid::new(2, 2, true)), Err(MetricError::ShapeMismatch { .. })));
        assert!(matches!(flat_mask(&Grid::new(0, 3, 0.0), &FlatRegion::default()), Err(MetricError::Empty { .. })));
    }
}
