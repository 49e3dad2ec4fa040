//! Why a metric could not be computed.

/// A metric's inputs did not allow a meaningful number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    /// Two inputs that are compared sample by sample have different shapes.
    #[error("{what}: shapes differ, {a:?} against {b:?} (width, height)")]
    ShapeMismatch {
        /// Which comparison.
        what: &'static str,
        /// Shape of the first input.
        a: (usize, usize),
        /// Shape of the second input.
        b: (usize, usize),
    },
    /// An input has no samples.
    #[error("{what}: the input has no samples")]
    Empty {
        /// Which metric.
        what: &'static str,
    },
    /// An input sample is NaN or infinite.
    #[error("{what}: sample {index} is not finite")]
    NonFinite {
        /// Which metric.
        what: &'static str,
        /// Row-major index of the first offending sample.
        index: usize,
    },
    /// A parameter is out of its range.
    #[error("{what}: parameter {name} = {value} {reason}")]
    Parameter {
        /// Which metric.
        what: &'static str,
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The image is smaller than the metric's window.
    #[error("{what}: image is {got:?}, needs at least {min} x {min} pixels")]
    TooSmall {
        /// Which metric.
        what: &'static str,
        /// The image shape (width, height).
        got: (usize, usize),
        /// Smallest side accepted.
        min: usize,
    },
    /// No pixel was selected (an empty or all-false mask), so there is nothing to average.
    #[error("{what}: no pixel selected")]
    NoPixels {
        /// Which metric.
        what: &'static str,
    },
    /// The quantity divided by is zero (or negative where a mean intensity is expected).
    #[error("{what}: {quantity} is {value}, cannot divide by it")]
    ZeroDenominator {
        /// Which metric.
        what: &'static str,
        /// What would be divided by.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Fails unless `a` and `b` have the same shape and at least one sample.
pub(crate) fn check_pair<T, U>(
    what: &'static str,
    a: &crate::grid::Grid<T>,
    b: &crate::grid::Grid<U>,
) -> Result<(), MetricError> {
    if a.shape() != b.shape() {
        return Err(MetricError::ShapeMismatch { what, a: a.shape(), b: b.shape() });
    }
    if a.is_empty() {
        return Err(MetricError::Empty { what });
    }
    Ok(())
}

/// Fails on the first non-finite sample.
pub(crate) fn check_finite(what: &'static str, data: &[f64]) -> Result<(), MetricError> {
    match data.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(MetricError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Fails unless `value` is finite and above zero.
pub(crate) fn check_positive(what: &'static str, name: &'static str, value: f64) -> Result<(), MetricError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MetricError::Parameter { what, name, value, reason: "must be finite and above zero" })
    }
}
