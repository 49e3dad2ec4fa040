//! Why an iterative baseline could not run.

use crate::grid::ShapeError;
use crate::reference::ReferenceError;

/// An error of [`super::gerchberg_saxton`], [`super::adam`] or [`super::FocalLoss`].
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// Not one distance per target, or none.
    #[error("focal loss: {distances} distances for {targets} targets (expected the same number, at least one)")]
    Counts {
        /// Distances given.
        distances: usize,
        /// Targets given.
        targets: usize,
    },
    /// A Gerchberg-Saxton target of another shape (width, height) than the starting phase.
    #[error("GS: target {0:?} vs start {1:?}")]
    GsShape((usize, usize), (usize, usize)),
    /// A focal-loss target of another shape (width, height) than the starting phase.
    #[error("focal loss: target shape {0:?} vs {1:?}")]
    LossShape((usize, usize), (usize, usize)),
    /// A hop of the loss (its name; the cause is the source).
    #[error("focal loss {0} hop")]
    Hop(&'static str, #[source] ReferenceError),
    /// The reference ASM refused.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// A plane of the wrong length (a bug).
    #[error(transparent)]
    Grid(#[from] ShapeError),
}
