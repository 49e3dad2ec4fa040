//! Structural similarity (Wang, Bovik, Sheikh, Simoncelli 2004) as scikit-image computes it.
//!
//! Matches `skimage.metrics.structural_similarity(a, b, gaussian_weights=True, sigma=1.5,
//! use_sample_covariance=False, data_range=R)`: a Gaussian window of radius `int(3.5 sigma + 0.5)` (11 x 11
//! at sigma 1.5, weights normalised to sum 1, as scipy's `gaussian_filter` with `truncate=3.5`), population
//! (not sample) covariances, `C1 = (K1 R)^2`, `C2 = (K2 R)^2`, and the mean of the SSIM map over the image
//! with the window radius cropped from every side. Because of that crop every averaged pixel's window lies
//! inside the image, so the border mode of the filter never matters and none is implemented.
//!
//! The data range is explicit: scikit-image's default for float images is 2 (the dtype range -1..1), which
//! is wrong for [0, 1] images, so we never guess it.

use super::error::{MetricError, check_finite, check_pair, check_positive};
use crate::grid::Plane;

/// SSIM constants. [`SsimParams::new`] gives Wang et al.'s values for a data range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SsimParams {
    /// Range of the values (max - min possible), e.g. 1 for [0, 1] images in any domain.
    pub data_range: f64,
    /// Standard deviation of the Gaussian window, pixels (1.5).
    pub sigma: f64,
    /// Luminance constant K1 (0.01).
    pub k1: f64,
    /// Contrast constant K2 (0.03).
    pub k2: f64,
}

impl SsimParams {
    /// Wang et al. 2004 constants (sigma 1.5, K1 0.01, K2 0.03) for `data_range`.
    pub fn new(data_range: f64) -> Self {
        SsimParams { data_range, sigma: 1.5, k1: 0.01, k2: 0.03 }
    }

    /// Window radius, scipy's `int(truncate * sigma + 0.5)` with `truncate = 3.5` (5 at sigma 1.5).
    fn radius(&self) -> usize {
        (3.5 * self.sigma + 0.5) as usize
    }

    fn check(&self, what: &'static str) -> Result<(), MetricError> {
        check_positive(what, "data_range", self.data_range)?;
        check_positive(what, "sigma", self.sigma)?;
        // Beyond this the window is larger than any image we accept anyway.
        if self.sigma > 1e6 {
            return Err(MetricError::Parameter {
                what,
                name: "sigma",
                value: self.sigma,
                reason: "must be at most 1e6",
            });
        }
        for (name, k) in [("k1", self.k1), ("k2", self.k2)] {
            if !(k.is_finite() && k >= 0.0) {
                return Err(MetricError::Parameter { what, name, value: k, reason: "must be finite and non-negative" });
            }
        }
        Ok(())
    }
}

/// The normalised 1-D Gaussian weights, as scipy's `_gaussian_kernel1d`.
fn gaussian_weights(sigma: f64, radius: usize) -> Vec<f64> {
    let r = radius as isize;
    let w: Vec<f64> = (-r..=r).map(|x| (-0.5 / (sigma * sigma) * (x * x) as f64).exp()).collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|v| v / sum).collect()
}

/// Mean SSIM of `a` against `b` (same domain; amplitude, linear intensity or sRGB, with `data_range` that
/// domain's range). Symmetric in its arguments. Images need at least `2 radius + 1` pixels per side (11 at
/// sigma 1.5), as scikit-image requires.
///
/// Two constant images give 1 when equal; with `K1 = K2 = 0` and zero images the map would be 0/0, which
/// is reported as an error rather than NaN.
pub fn ssim(a: &Plane, b: &Plane, params: &SsimParams) -> Result<f64, MetricError> {
    const WHAT: &str = "ssim";
    check_pair(WHAT, a, b)?;
    params.check(WHAT)?;
    let r = params.radius();
    let (w, h) = a.shape();
    let win = 2 * r + 1;
    if w < win || h < win {
        return Err(MetricError::TooSmall { what: WHAT, got: (w, h), min: win });
    }
    check_finite(WHAT, a.data())?;
    check_finite(WHAT, b.data())?;
    let g = gaussian_weights(params.sigma, r);
    let (vw, vh) = (w - 2 * r, h - 2 * r);
    // Horizontal pass over every row, only where the full window fits: five moments per sample.
    let mut horiz = vec![[0.0f64; 5]; vw * h];
    for y in 0..h {
        let (ra, rb) = (a.row(y), b.row(y));
        for x in 0..vw {
            let mut m = [0.0; 5];
            for (j, &gj) in g.iter().enumerate() {
                let (p, q) = (ra[x + j], rb[x + j]);
                m[0] += gj * p;
                m[1] += gj * q;
                m[2] += gj * p * p;
                m[3] += gj * q * q;
                m[4] += gj * p * q;
            }
            horiz[y * vw + x] = m;
        }
    }
    let c1 = (params.k1 * params.data_range).powi(2);
    let c2 = (params.k2 * params.data_range).powi(2);
    let mut total = 0.0;
    for y in 0..vh {
        for x in 0..vw {
            let mut m = [0.0; 5];
            for (j, &gj) in g.iter().enumerate() {
                let s = &horiz[(y + j) * vw + x];
                for (mi, si) in m.iter_mut().zip(s) {
                    *mi += gj * si;
                }
            }
            let [ux, uy, uxx, uyy, uxy] = m;
            let (vx, vy, vxy) = (uxx - ux * ux, uyy - uy * uy, uxy - ux * uy);
            let num = (2.0 * ux * uy + c1) * (2.0 * vxy + c2);
            let den = (ux * ux + uy * uy + c1) * (vx + vy + c2);
            if den == 0.0 {
                return Err(MetricError::ZeroDenominator { what: WHAT, quantity: "the SSIM denominator", value: den });
            }
            total += num / den;
        }
    }
    Ok(total / (vw * vh) as f64)
}

/// Mean over the three colour channels of [`ssim`], as scikit-image's `channel_axis=-1` does.
pub fn ssim_colour(a: &[Plane; 3], b: &[Plane; 3], params: &SsimParams) -> Result<f64, MetricError> {
    let mut sum = 0.0;
    for (p, q) in a.iter().zip(b) {
        sum += ssim(p, q, params)?;
    }
    Ok(sum / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    /// The golden inputs, computed identically here and in the Python snippet below (exact f64 arithmetic).
    fn inputs(w: usize, h: usize) -> (Plane, Plane, Plane) {
        let a = Grid::from_fn(w, h, |x, y| ((x * 7 + y * 13) % 17) as f64 / 16.0);
        let b = Grid::from_fn(w, h, |x, y| a[(x, y)] + ((x * x + 3 * y) % 5) as f64 / 40.0);
        let c = a.map(|v| 1.0 - v);
        (a, b, c)
    }

    fn crop(p: &Plane, w: usize, h: usize) -> Plane {
        Grid::from_fn(w, h, |x, y| p[(x, y)])
    }

    // Golden values from scikit-image 0.26.0 (scipy 1.17.1, numpy 2.4.6, float64), produced by:
    //
    //   import numpy as np
    //   from skimage.metrics import structural_similarity as ssim
    //   W, H = 16, 13
    //   y, x = np.mgrid[0:H, 0:W]
    //   a = ((x * 7 + y * 13) % 17) / 16.0
    //   b = a + ((x * x + 3 * y) % 5) / 40.0
    //   c = 1.0 - a
    //   kw = dict(gaussian_weights=True, sigma=1.5, use_sample_covariance=False)
    //   ssim(a, b, data_range=1.0, **kw)                   # 0.9885202940402602
    //   ssim(a, b, data_range=2.0, **kw)                   # 0.9886234636592346
    //   ssim(a, c, data_range=1.0, **kw)                   # -0.9892445755540672
    //   ssim(a[:11, :11], b[:11, :11], data_range=1.0, **kw)   # 0.9884650449291429
    //   rgb1 = np.stack([a, b, c], axis=-1); rgb2 = np.stack([b, c, a], axis=-1)
    //   ssim(rgb1, rgb2, data_range=1.0, channel_axis=-1, **kw) # -0.32588631246145927
    //
    // Both sides are f64 and differ only in summation order (scipy filters rows then columns; numpy's mean
    // is pairwise), a few ulp on values of order 1 over ~100 terms: 1e-12 is a generous bound.
    const TOL: f64 = 1e-12;

    #[test]
    fn matches_scikit_image() {
        let (a, b, c) = inputs(16, 13);
        let cases = [
            (ssim(&a, &b, &SsimParams::new(1.0)).unwrap(), 0.988_520_294_040_260_2),
            (ssim(&a, &b, &SsimParams::new(2.0)).unwrap(), 0.988_623_463_659_234_6),
            (ssim(&a, &c, &SsimParams::new(1.0)).unwrap(), -0.989_244_575_554_067_2),
            (ssim(&crop(&a, 11, 11), &crop(&b, 11, 11), &SsimParams::new(1.0)).unwrap(), 0.988_465_044_929_142_9),
            (
                ssim_colour(&[a.clone(), b.clone(), c.clone()], &[b, c, a], &SsimParams::new(1.0)).unwrap(),
                -0.325_886_312_461_459_27,
            ),
        ];
        for (i, (got, want)) in cases.into_iter().enumerate() {
            assert!((got - want).abs() < TOL, "case {i}: {got} against {want}");
        }
    }

    #[test]
    fn identical_and_symmetric() {
        let (a, b, _) = inputs(12, 14);
        let p = SsimParams::new(1.0);
        assert!((ssim(&a, &a, &p).unwrap() - 1.0).abs() < 1e-15);
        assert!((ssim(&a, &b, &p).unwrap() - ssim(&b, &a, &p).unwrap()).abs() < 1e-15);
        // Zero images: (C1)(C2) / (C1)(C2) = 1, never NaN.
        let z = Grid::new(11, 11, 0.0);
        assert_eq!(ssim(&z, &z, &p).unwrap(), 1.0);
        let k0 = SsimParams { k1: 0.0, k2: 0.0, ..p };
        assert!(matches!(ssim(&z, &z, &k0), Err(MetricError::ZeroDenominator { .. })));
    }

    #[test]
    fn rejects_bad_inputs() {
        let (a, b, _) = inputs(10, 12);
        let p = SsimParams::new(1.0);
        assert!(matches!(ssim(&a, &b, &p), Err(MetricError::TooSmall { min: 11, .. })));
        let (a, _, _) = inputs(12, 12);
        assert!(matches!(ssim(&a, &crop(&a, 11, 12), &p), Err(MetricError::ShapeMismatch { .. })));
        assert!(matches!(ssim(&a, &a, &SsimParams::new(0.0)), Err(MetricError::Parameter { .. })));
        assert!(matches!(ssim(&a, &a, &SsimParams { sigma: f64::NAN, ..p }), Err(MetricError::Parameter { .. })));
        assert!(matches!(ssim(&a, &a, &SsimParams { sigma: 1e300, ..p }), Err(MetricError::Parameter { .. })));
        let mut n = a.clone();
        n[(3, 4)] = f64::NAN;
        assert!(matches!(ssim(&a, &n, &p), Err(MetricError::NonFinite { .. })));
    }
}
