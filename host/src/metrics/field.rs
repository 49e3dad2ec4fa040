//! Relative L2 error `||a - b|| / ||b||`: how the fast paths are compared with the float64 reference.

use super::error::{MetricError, check_finite, check_pair};
use crate::grid::{Field, Plane};

fn ratio(diff2: f64, ref2: f64) -> f64 {
    if ref2 > 0.0 {
        (diff2 / ref2).sqrt()
    } else if diff2 > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Relative L2 error of the complex field `a` against the reference field `b` (complex amplitude),
/// `sqrt(sum |a - b|^2 / sum |b|^2)`. Sensitive to a global phase; see [`super::phase`] for the phase
/// alone. A zero reference gives 0 when `a` is zero too and `INFINITY` otherwise (never NaN).
pub fn relative_l2(a: &Field, b: &Field) -> Result<f64, MetricError> {
    const WHAT: &str = "relative_l2";
    check_pair(WHAT, a, b)?;
    if let Some(index) = a.data().iter().chain(b.data()).position(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(MetricError::NonFinite { what: WHAT, index: index % a.len() });
    }
    let (d2, r2) =
        a.data().iter().zip(b.data()).fold((0.0, 0.0), |(d, r), (p, q)| (d + (p - q).norm_sqr(), r + q.norm_sqr()));
    Ok(ratio(d2, r2))
}

/// Relative L2 error of a real plane `a` against `b` (any domain, both the same), with the same zero
/// rules as [`relative_l2`].
pub fn relative_l2_plane(a: &Plane, b: &Plane) -> Result<f64, MetricError> {
    const WHAT: &str = "relative_l2_plane";
    check_pair(WHAT, a, b)?;
    check_finite(WHAT, a.data())?;
    check_finite(WHAT, b.data())?;
    let (d2, r2) = a.data().iter().zip(b.data()).fold((0.0, 0.0), |(d, r), (p, q)| (d + (p - q) * (p - q), r + q * q));
    Ok(ratio(d2, r2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use num_complex::Complex64;

    #[test]
    fn hand_computed() {
        let b = Grid::from_vec(2, 1, vec![Complex64::new(3.0, 0.0), Complex64::new(0.0, 4.0)]).unwrap();
        // a - b = (0, 0) and (1, 0): sqrt(1 / 25) = 0.2.
        let a = Grid::from_vec(2, 1, vec![Complex64::new(3.0, 0.0), Complex64::new(1.0, 4.0)]).unwrap();
        assert!((relative_l2(&a, &b).unwrap() - 0.2).abs() < 1e-15);
        // A global phase of pi counts fully: ||-b - b|| / ||b|| = 2.
        assert!((relative_l2(&b.map(|z| -z), &b).unwrap() - 2.0).abs() < 1e-15);
        let p = Grid::from_vec(2, 1, vec![1.0, 2.0]).unwrap();
        let q = Grid::from_vec(2, 1, vec![1.0, 0.0]).unwrap();
        assert_eq!(relative_l2_plane(&p, &q).unwrap(), 2.0);
    }

    #[test]
    fn zero_reference_and_bad_inputs() {
        let z = Grid::new(2, 2, Complex64::new(0.0, 0.0));
        let o = Grid::new(2, 2, Complex64::new(1.0, 0.0));
        assert_eq!(relative_l2(&z, &z).unwrap(), 0.0);
        assert_eq!(relative_l2(&o, &z).unwrap(), f64::INFINITY);
        assert_eq!(relative_l2(&z, &o).unwrap(), 1.0);
        assert!(matches!(
            relative_l2(&z, &Grid::new(4, 1, Complex64::new(0.0, 0.0))),
            Err(MetricError::ShapeMismatch { .. })
        ));
        let mut n = o.clone();
        n[(1, 1)] = Complex64::new(0.0, f64::NAN);
        assert!(matches!(relative_l2(&o, &n), Err(MetricError::NonFinite { index: 3, .. })));
    }
}
