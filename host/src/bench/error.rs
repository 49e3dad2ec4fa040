//! Why a bench run stopped.

use crate::baseline::BaselineError;
use crate::engine::EngineError;
use crate::failed::Failed;

use super::scores::ScoreError;

/// What went wrong in `rph bench`'s library half.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The engine refused or failed a row's configuration.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A baseline (Gerchberg-Saxton, Adam) failed.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    /// Scoring a row against the reference failed.
    #[error(transparent)]
    Score(#[from] ScoreError),
    /// Another step failed (the scenes, the optics at the bench's size, the long hops).
    #[error(transparent)]
    Failed(#[from] Failed),
    /// A row the plan cannot run: a bug in the plan.
    #[error("the bench plan: {0}")]
    Plan(String),
}
