//! `amplitude = s * A + b`, per pixel.

use super::LaeError;
use crate::error::LengthError;

/// `out[i] = scale[i] * amplitude[i] + bias[i]`; all four slices the same length.
pub fn apply(amplitude: &[f32], scale: &[f32], bias: &[f32], out: &mut [f32]) -> Result<(), LaeError> {
    let n = amplitude.len();
    for (what, got) in [("LAE scale", scale.len()), ("LAE bias", bias.len()), ("LAE output", out.len())] {
        if got != n {
            return Err(LaeError::BufferLength(LengthError::exact(what, n, got)));
        }
    }
    for (((o, &a), &s), &b) in out.iter_mut().zip(amplitude).zip(scale).zip(bias) {
        *o = s * a + b;
    }
    Ok(())
}

/// The identity encoder (s = 1, b = 0): plain amplitude discard, `out = amplitude`.
pub fn apply_identity(amplitude: &[f32], out: &mut [f32]) -> Result<(), LaeError> {
    if out.len() != amplitude.len() {
        return Err(LaeError::BufferLength(LengthError::exact("LAE output", amplitude.len(), out.len())));
    }
    out.copy_from_slice(amplitude);
    Ok(())
}
