//! Why a training run could not start, go on, or be written.

use crate::budget::BudgetError;
use crate::failed::Failed;
use crate::io::read::ReadError;

/// What went wrong in `rph train`'s library half; every message names the flag or the file at fault.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A setting that cannot run: names the flag, its value and what was expected.
    #[error("{0}")]
    Setting(String),
    /// The run needs more memory than the budget (names the flags that set the size).
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// A file that could not be read, or is not as long as its header says (names it).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A checkpoint or LAE file that is not one, or not for this run.
    #[error("{0}")]
    Mismatch(String),
    /// A step of the run failed: what it was doing, with the step's own error as the source.
    #[error(transparent)]
    Failed(#[from] Failed),
}

/// Returns `TrainError::Setting` with the formatted message unless `cond` holds: the settings checks'
/// one shape.
macro_rules! refuse_unless {
    ($cond:expr, $($message:tt)+) => {
        if !$cond {
            return Err($crate::train::TrainError::Setting(format!($($message)+)));
        }
    };
}
pub(crate) use refuse_unless;
