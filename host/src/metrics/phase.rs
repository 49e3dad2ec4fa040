//! RMS wrapped phase difference, optionally after removing the best global phase offset.
//!
//! A constant phase is invisible (intensity is |U|^2), so two holograms that differ by one are the same
//! display; the offset-removed variant measures only what can be seen. Phases are in radians and wrapped
//! to (-pi, pi], so 3.1 and -3.1 differ by 0.083, not 6.2.

use super::error::{MetricError, check_finite, check_pair};
use crate::grid::{Field, Plane};
use std::f64::consts::{PI, TAU};

/// `x` wrapped to (-pi, pi] radians (NaN stays NaN).
pub fn wrap_phase(x: f64) -> f64 {
    let r = x.rem_euclid(TAU);
    // rem_euclid may round up to exactly TAU for tiny negative x; both branches then give 0.
    if r > PI { r - TAU } else { r }
}

/// How pixels are weighted in [`field_phase_error`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PhaseWeighting {
    /// Every pixel counts the same (pixels where either field is zero have difference 0: `atan2(0, 0)`).
    #[default]
    Uniform,
    /// Pixel weight `|a| |b|`: pixels whose phase is undefined (zero amplitude) count nothing, and the
    /// removed offset is then the one minimising `||a e^{-i theta} - b||`.
    Amplitude,
}

/// Options of the phase error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PhaseErrorOptions {
    /// Subtract the circular (weighted) mean of the difference before taking the RMS.
    pub remove_offset: bool,
    /// Pixel weights.
    pub weighting: PhaseWeighting,
}

/// A phase error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseError {
    /// Weighted RMS of the wrapped difference `a - b` (after offset removal, if asked), radians.
    pub rms_rad: f64,
    /// The removed global offset in (-pi, pi], radians; 0 when none was removed or the circular mean is
    /// undefined (the unit vectors sum to zero).
    pub offset_rad: f64,
}

/// Weighted RMS of wrapped differences, with optional circular-mean removal.
fn rms(what: &'static str, diffs: &[(f64, f64)], remove_offset: bool) -> Result<PhaseError, MetricError> {
    let wsum: f64 = diffs.iter().map(|&(_, w)| w).sum();
    if wsum.is_nan() || wsum <= 0.0 {
        return Err(MetricError::ZeroDenominator { what, quantity: "the sum of pixel weights", value: wsum });
    }
    let offset = if remove_offset {
        let (s, c) = diffs.iter().fold((0.0, 0.0), |(s, c), &(d, w)| (s + w * d.sin(), c + w * d.cos()));
        wrap_phase(s.atan2(c))
    } else {
        0.0
    };
    let sq: f64 = diffs.iter().map(|&(d, w)| w * wrap_phase(d - offset).powi(2)).sum();
    Ok(PhaseError { rms_rad: (sq / wsum).sqrt(), offset_rad: offset })
}

/// Phase error of the complex field `a` against `b` (complex amplitude): per pixel the wrapped
/// `arg(a conj(b))` (exact near +-pi, unlike subtracting two `arg`s), then the weighted RMS.
/// Fails when all weights are zero (amplitude weighting of zero fields).
pub fn field_phase_error(a: &Field, b: &Field, opts: &PhaseErrorOptions) -> Result<PhaseError, MetricError> {
    const WHAT: &str = "field_phase_error";
    check_pair(WHAT, a, b)?;
    if let Some(index) = a.data().iter().chain(b.data()).position(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(MetricError::NonFinite { what: WHAT, index: index % a.len() });
    }
    let diffs: Vec<(f64, f64)> = a
        .data()
        .iter()
        .zip(b.data())
        .map(|(p, q)| {
            let d = p * q.conj();
            let w = match opts.weighting {
                PhaseWeighting::Uniform => 1.0,
                PhaseWeighting::Amplitude => p.norm() * q.norm(),
            };
            (wrap_phase(d.im.atan2(d.re)), w)
        })
        .collect();
    rms(WHAT, &diffs, opts.remove_offset)
}

/// Phase error of two phase maps `a` and `b` (radians, e.g. SLM patterns), uniformly weighted: the RMS of
/// `wrap(a - b)`, optionally after removing its circular mean.
pub fn phase_map_error(a: &Plane, b: &Plane, remove_offset: bool) -> Result<PhaseError, MetricError> {
    const WHAT: &str = "phase_map_error";
    check_pair(WHAT, a, b)?;
    check_finite(WHAT, a.data())?;
    check_finite(WHAT, b.data())?;
    let diffs: Vec<(f64, f64)> = a.data().iter().zip(b.data()).map(|(p, q)| (wrap_phase(p - q), 1.0)).collect();
    rms(WHAT, &diffs, remove_offset)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use num_complex::Complex64;

    #[test]
    fn wrapping_near_pi() {
        assert_eq!(wrap_phase(PI), PI);
        assert_eq!(wrap_phase(-PI), PI);
        assert_eq!(wrap_phase(0.0), 0.0);
        assert_eq!(wrap_phase(-1e-300), 0.0);
        assert!((wrap_phase(3.0 * PI) - PI).abs() < 1e-15);
        assert!((wrap_phase(PI + 0.1) - (-PI + 0.1)).abs() < 1e-15);
        assert!((wrap_phase(-PI - 0.1) - (PI - 0.1)).abs() < 1e-15);
        assert!((wrap_phase(3.1 - (-3.1)) - (6.2 - TAU)).abs() < 1e-15);
        for k in -5..=5 {
            let x = 0.3 + k as f64 * TAU;
            assert!((wrap_phase(x) - 0.3).abs() < 1e-14, "{x}");
        }
        assert!(wrap_phase(f64::NAN).is_nan());
    }

    #[test]
    fn maps_across_the_cut_and_offsets() {
        // 3.1 against -3.1 is 0.0832 rad apart (2 pi - 6.2), not 6.2.
        let a = Grid::from_vec(2, 1, vec![3.1, 0.0]).unwrap();
        let b = Grid::from_vec(2, 1, vec![-3.1, 0.0]).unwrap();
        let e = phase_map_error(&a, &b, false).unwrap();
        assert!((e.rms_rad - (TAU - 6.2) / 2f64.sqrt()).abs() < 1e-14);
        // A constant offset of 2 rad, including across the cut, is removed completely.
        let p = Grid::from_fn(5, 4, |x, y| 0.7 * x as f64 - 1.3 * y as f64);
        let q = p.map(|v| v + 2.0 + TAU);
        let plain = phase_map_error(&p, &q, false).unwrap();
        assert!((plain.rms_rad - 2.0).abs() < 1e-12);
        let e = phase_map_error(&p, &q, true).unwrap();
        assert!(e.rms_rad < 1e-12 && (e.offset_rad + 2.0).abs() < 1e-12, "{e:?}");
        // Offset near pi: differences pi - 0.1 and -pi + 0.1 have circular mean pi, residual 0.1 each.
        let c = Grid::from_vec(2, 1, vec![PI - 0.1, -PI + 0.1]).unwrap();
        let e = phase_map_error(&c, &Grid::new(2, 1, 0.0), true).unwrap();
        assert!((e.offset_rad - PI).abs() < 1e-12 && (e.rms_rad - 0.1).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn fields_with_weights() {
        let b = Grid::from_fn(4, 3, |x, y| Complex64::from_polar(0.5 + x as f64, 0.4 * y as f64 - 1.0));
        let a = b.map(|z| z * Complex64::from_polar(2.0, 0.3));
        let plain = field_phase_error(&a, &b, &PhaseErrorOptions::default()).unwrap();
        assert!((plain.rms_rad - 0.3).abs() < 1e-14);
        let opts = PhaseErrorOptions { remove_offset: true, weighting: PhaseWeighting::Amplitude };
        let e = field_phase_error(&a, &b, &opts).unwrap();
        assert!(e.rms_rad < 1e-14 && (e.offset_rad - 0.3).abs() < 1e-14);
        // Hand-computed weights: differences 0.2 (weight 1 * 1) and 0 (weight 3 * 1): sqrt(0.04 / 4) = 0.1.
        let a = Grid::from_vec(2, 1, vec![Complex64::from_polar(1.0, 0.2), Complex64::new(3.0, 0.0)]).unwrap();
        let b = Grid::new(2, 1, Complex64::new(1.0, 0.0));
        let w = PhaseErrorOptions { remove_offset: false, weighting: PhaseWeighting::Amplitude };
        assert!((field_phase_error(&a, &b, &w).unwrap().rms_rad - 0.1).abs() < 1e-15);
    }

    #[test]
    fn zero_fields_are_defined() {
        let z = Grid::new(3, 3, Complex64::new(0.0, 0.0));
        let uniform = field_phase_error(&z, &z, &PhaseErrorOptions { remove_offset: true, ..Default::default() });
        assert_eq!(uniform.unwrap(), PhaseError { rms_rad: 0.0, offset_rad: 0.0 });
        let amp = PhaseErrorOptions { remove_offset: true, weighting: PhaseWeighting::Amplitude };
        assert!(matches!(field_phase_error(&z, &z, &amp), Err(MetricError::ZeroDenominator { .. })));
        assert!(matches!(
            phase_map_error(&Grid::new(0, 0, 0.0), &Grid::new(0, 0, 0.0), false),
            Err(MetricError::Empty { .. })
        ));
    }
}
