//! The one error type of the reference optics: every input a file can reach fails here, never in a panic.

use crate::grid::ShapeError;

/// Why a reference computation refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// A scalar parameter is out of its domain (NaN, negative, too large, ...).
    #[error("{name} = {value}: {reason}")]
    Parameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// Two planes that must have the same shape do not.
    #[error("{what} is {got:?}, expected {expected:?} (width, height)")]
    Shape {
        /// Which plane, e.g. "LAE scale (layer 2, frame 0, green)".
        what: String,
        /// Its shape.
        got: (usize, usize),
        /// The shape required.
        expected: (usize, usize),
    },
    /// A count (layers, frames, planes) does not match.
    #[error("{what}: got {got}, expected {expected}")]
    Count {
        /// What was counted.
        what: &'static str,
        /// The count supplied.
        got: usize,
        /// The count required.
        expected: usize,
    },
    /// The MPI does not fit the optics configuration (layer count, diopters, resolution).
    #[error("MPI vs optics configuration: {0}")]
    Mismatch(#[from] crate::mpi::OpticsMismatch),
    /// The padded FFT grid would be too large to index or allocate.
    #[error("padded grid {width} x {height} exceeds the limit of {limit} samples per side")]
    TooLarge {
        /// Padded width.
        width: usize,
        /// Padded height.
        height: usize,
        /// The per-side limit.
        limit: usize,
    },
    /// A pupil view needs an eyepiece focal length, and this configuration has none (a single plane).
    #[error("pupil views need the eyepiece focal length; a single-plane configuration does not define one")]
    NoFocalLength,
    /// A grid's data length does not match its shape.
    #[error(transparent)]
    Grid(#[from] ShapeError),
}

/// Checks a scalar: finite and inside `ok`, else [`ReferenceError::Parameter`].
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: impl Fn(f64) -> bool,
    reason: &'static str,
) -> Result<f64, ReferenceError> {
    if value.is_finite() && ok(value) { Ok(value) } else { Err(ReferenceError::Parameter { name, value, reason }) }
}

/// Checks that a plane has the required shape.
pub(crate) fn check_shape(
    what: impl FnOnce() -> String,
    got: (usize, usize),
    expected: (usize, usize),
) -> Result<(), ReferenceError> {
    if got == expected { Ok(()) } else { Err(ReferenceError::Shape { what: what(), got, expected }) }
}
