//! Amplitude discard: complex field -> phase -> level index.

use crate::error::LengthError;
use core::f32::consts::TAU;

use num_complex::Complex32;

use super::{PhaseLevels, QuantiseError};

/// The phase of a field sample in [0, 2 pi), by `atan2`; 0 for a zero sample (either sign of zero) and for a
/// NaN or infinite component, where the phase is undefined (such pixels carry no energy; docs/DESIGN.md section 4).
pub fn phase_of(v: Complex32) -> f32 {
    if !(v.re.is_finite() && v.im.is_finite()) || (v.re == 0.0 && v.im == 0.0) {
        return 0.0;
    }
    let p = libm::atan2f(v.im, v.re);
    let p = if p < 0.0 { p + TAU } else { p };
    // -tiny + 2 pi rounds to 2 pi, which is 0 on the circle.
    if p < TAU { p } else { 0.0 }
}

/// Quantises phases (radians, any range; NaN/inf -> level 0) to level indices.
pub fn quantise_phases(levels: &PhaseLevels, phases: &[f32], out: &mut [u16]) -> Result<(), QuantiseError> {
    if out.len() != phases.len() {
        return Err(QuantiseError::BufferLength(LengthError::exact("output", phases.len(), out.len())));
    }
    for (o, &p) in out.iter_mut().zip(phases) {
        *o = levels.nearest(p);
    }
    Ok(())
}

/// Amplitude discard and quantisation in one pass: the level index of [`phase_of`] of every sample.
pub fn quantise_field(levels: &PhaseLevels, field: &[Complex32], out: &mut [u16]) -> Result<(), QuantiseError> {
    if out.len() != field.len() {
        return Err(QuantiseError::BufferLength(LengthError::exact("output", field.len(), out.len())));
    }
    for (o, &v) in out.iter_mut().zip(field) {
        *o = levels.nearest(phase_of(v));
    }
    Ok(())
}
