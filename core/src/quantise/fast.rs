//! Amplitude discard without a libm `atan2` per pixel: an octant-reduced polynomial arctangent with a
//! bounded error, and the nearest level of a phase already in [0, 2 pi) (no `fmod`). Branch-free selects
//! only, so a loop over a slice vectorises; the level choice equals the f64 quantiser's except within
//! [`FAST_PHASE_MAX_ERROR`] (plus the f32 rounding of a boundary) of a decision boundary, counted in the
//! tests.

use crate::error::LengthError;
use core::f32::consts::{FRAC_PI_2, PI, TAU};

use num_complex::Complex32;

use super::{PhaseLevels, QuantiseError};

/// Worst |[`phase_fast`] - exact phase| in radians (on the circle) for any finite, non-zero sample: the
/// polynomial's 3.7e-8 (7.1e-8 with its f32 coefficients), its f32 evaluation (1.5e-7 measured over
/// [0, 1]) and the octant reconstruction (three f32 roundings of results below 2 pi, 2.4e-7 each) sum to
/// under 9e-7; the tests measure the actual worst case over 4 M samples against f64 `atan2` and assert it
/// is below this bound.
pub const FAST_PHASE_MAX_ERROR: f32 = 1.0e-6;

/// atan(t) ~ t P(t^2) on [0, 1], P of degree 7: a minimax fit (Lawson-weighted least squares in f64,
/// coefficients rounded to f32), max error 7.1e-8 in exact arithmetic.
const ATAN: [f32; 8] =
    [0.99999934, -0.3332986, 0.19946566, -0.13908629, 0.09642197, -0.05591232, 0.021862954, -0.004054566];

/// The phase of a sample in [0, 2 pi) within [`FAST_PHASE_MAX_ERROR`] of `atan2`; 0 for a zero or
/// non-finite sample (as [`super::phase_of`]).
#[inline(always)]
pub fn phase_fast(v: Complex32) -> f32 {
    let (x, y) = (v.re, v.im);
    let (ax, ay) = (x.abs(), y.abs());
    let (mx, mn) = (ax.max(ay), ax.min(ay));
    // `&`, not `&&`: no branches, so that a loop over samples vectorises.
    let ok = x.is_finite() & y.is_finite() & (mx > 0.0);
    // t in [0, 1]; the select keeps a 0/0 out of the arithmetic (its lane is discarded below).
    let t = if ok { mn / mx } else { 0.0 };
    let s = t * t;
    let mut p = ATAN[7];
    for c in ATAN[..7].iter().rev() {
        p = p * s + c;
    }
    let a = p * t;
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    let a = if y < 0.0 { TAU - a } else { a };
    // -tiny + 2 pi rounds to 2 pi, which is 0 on the circle.
    if ok & (a < TAU) { a } else { 0.0 }
}

/// Level indices of every sample's [`phase_fast`] into `out` (same length).
pub fn quantise_field_fast(levels: &PhaseLevels, field: &[Complex32], out: &mut [u16]) -> Result<(), QuantiseError> {
    if out.len() != field.len() {
        return Err(QuantiseError::BufferLength(LengthError::exact("output", field.len(), out.len())));
    }
    // Phases a block at a time (a vectorised loop), then the level search per sample.
    let mut phase = [0.0f32; BLOCK];
    for (o, f) in out.chunks_mut(BLOCK).zip(field.chunks(BLOCK)) {
        let phase = &mut phase[..f.len()];
        for (p, &v) in phase.iter_mut().zip(f) {
            *p = phase_fast(v);
        }
        for (o, &p) in o.iter_mut().zip(phase.iter()) {
            *o = levels.nearest_reduced(p);
        }
    }
    Ok(())
}

/// Samples per block of [`quantise_field_fast`] (1 KiB of phases on the stack).
const BLOCK: usize = 256;

/// [`phase_fast`] of every sample into `out` (same length): continuous phases, no levels.
pub fn phases_fast(field: &[Complex32], out: &mut [f32]) -> Result<(), QuantiseError> {
    if out.len() != field.len() {
        return Err(QuantiseError::BufferLength(LengthError::exact("output", field.len(), out.len())));
    }
    for (o, &v) in out.iter_mut().zip(field) {
        *o = phase_fast(v);
    }
    Ok(())
}
