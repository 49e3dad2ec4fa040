//! Building blocks shared by the metrics: mean, MSE, the closed-form least-squares scale.
//!
//! These are domain-agnostic: they compare whatever the planes hold (amplitude, linear intensity or sRGB),
//! and the caller names the domain when reporting.

use super::error::{MetricError, check_finite, check_pair};
use crate::grid::Plane;

/// Mean of all samples of a plane (any domain). Fails on an empty plane or a non-finite sample.
pub fn mean(plane: &Plane) -> Result<f64, MetricError> {
    if plane.is_empty() {
        return Err(MetricError::Empty { what: "mean" });
    }
    check_finite("mean", plane.data())?;
    Ok(plane.data().iter().sum::<f64>() / plane.len() as f64)
}

/// Mean of each colour plane (red, green, blue), e.g. to colour-balance a reconstruction against a
/// target per channel as the paper's loss does (any domain).
pub fn mean_per_colour(planes: &[Plane; 3]) -> Result<[f64; 3], MetricError> {
    Ok([mean(&planes[0])?, mean(&planes[1])?, mean(&planes[2])?])
}

/// Mean squared error `mean((a - b)^2)` (any domain; both in the same one).
pub fn mse(a: &Plane, b: &Plane) -> Result<f64, MetricError> {
    check_pair("mse", a, b)?;
    check_finite("mse", a.data())?;
    check_finite("mse", b.data())?;
    Ok(scaled_mse(a, b, 1.0))
}

/// `mean((s a - b)^2)` for inputs already checked.
pub(crate) fn scaled_mse(a: &Plane, b: &Plane, s: f64) -> f64 {
    let sum: f64 = a.data().iter().zip(b.data()).map(|(&x, &y)| (s * x - y) * (s * x - y)).sum();
    sum / a.len() as f64
}

/// The scale `s = sum(r t) / sum(r^2)` that minimises `||s r - t||^2` (reconstruction `r`, target `t`,
/// any domain; neural-holography applies it to amplitudes).
///
/// A zero reconstruction (`sum(r^2) = 0`) has no best scale; it returns 0, so that the scaled
/// reconstruction stays zero and the error is the target's energy (never NaN).
pub fn least_squares_scale(recon: &Plane, target: &Plane) -> Result<f64, MetricError> {
    check_pair("least_squares_scale", recon, target)?;
    check_finite("least_squares_scale", recon.data())?;
    check_finite("least_squares_scale", target.data())?;
    Ok(ls_scale_unchecked(recon, target))
}

pub(crate) fn ls_scale_unchecked(recon: &Plane, target: &Plane) -> f64 {
    let (rt, rr) =
        recon.data().iter().zip(target.data()).fold((0.0, 0.0), |(rt, rr), (&r, &t)| (rt + r * t, rr + r * r));
    if rr > 0.0 { rt / rr } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    fn plane(w: usize, h: usize, v: &[f64]) -> Plane {
        Grid::from_vec(w, h, v.to_vec()).unwrap()
    }

    #[test]
    fn hand_computed() {
        let a = plane(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        let b = plane(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert_eq!(mean(&a).unwrap(), 2.5);
        // (0 + 1 + 4 + 9) / 4
        assert_eq!(mse(&a, &b).unwrap(), 3.5);
        // sum(r t) = 10, sum(r^2) = 30
        assert!((least_squares_scale(&a, &b).unwrap() - 1.0 / 3.0).abs() < 1e-15);
        let m = mean_per_colour(&[a.clone(), b.clone(), plane(1, 1, &[0.5])]).unwrap();
        assert_eq!(m, [2.5, 1.0, 0.5]);
    }

    #[test]
    fn scale_recovers_a_known_factor() {
        let t = Grid::from_fn(5, 3, |x, y| (x * 3 + y) as f64 * 0.1);
        let r = t.map(|v| v / 7.0);
        assert!((least_squares_scale(&r, &t).unwrap() - 7.0).abs() < 1e-12);
    }

    #[test]
    fn zero_reconstruction_and_bad_inputs() {
        let z = plane(2, 1, &[0.0, 0.0]);
        let t = plane(2, 1, &[1.0, 0.5]);
        assert_eq!(least_squares_scale(&z, &t).unwrap(), 0.0);
        assert!(matches!(mse(&z, &plane(1, 2, &[0.0, 0.0])), Err(MetricError::ShapeMismatch { .. })));
        assert!(matches!(mean(&plane(0, 0, &[])), Err(MetricError::Empty { .. })));
        assert!(matches!(mse(&z, &plane(2, 1, &[0.0, f64::NAN])), Err(MetricError::NonFinite { index: 1, .. })));
    }
}
