//! The error of every directory format's reader and writer: which file, and what is wrong with it.

use std::path::Path;

/// Why a file (or a directory of files) could not be loaded or saved; names the offending file, as the
/// CLI's one-line messages need.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {problem}")]
pub struct FileError {
    /// The file or directory at fault.
    pub origin: String,
    /// What is wrong.
    pub problem: String,
}

impl FileError {
    /// `problem` at `origin`.
    pub fn new(origin: impl AsRef<Path>, problem: impl std::fmt::Display) -> Self {
        FileError { origin: origin.as_ref().display().to_string(), problem: problem.to_string() }
    }
}

/// `Err(FileError::new(origin, problem))`: the readers' early return.
pub(crate) fn fail<T>(origin: impl AsRef<Path>, problem: impl std::fmt::Display) -> Result<T, FileError> {
    Err(FileError::new(origin, problem))
}
