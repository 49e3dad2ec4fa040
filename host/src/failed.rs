//! A step that failed, with what it was doing: the context half of the library's typed errors.
//!
//! Library modules return their own error enums (thiserror); where a step calls into another module
//! whose error is only a cause (a scene generator, a writer, a kernel design), that error is kept whole
//! under a [`Failed`] naming the step, so that the CLI prints "what: why" with the chain intact.

/// The error of the step that failed, kept whole.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What a step was doing when it failed ("writing lae.rlae", "random scene 7"), and why.
#[derive(Debug, thiserror::Error)]
#[error("{what}")]
pub struct Failed {
    /// What was being done.
    pub what: String,
    /// Why it failed.
    #[source]
    pub cause: Cause,
}

/// Names what a fallible step was doing, as a [`Failed`].
pub trait Context<T> {
    /// `what` as the context of the error.
    fn context(self, what: &str) -> Result<T, Failed>;
    /// The context, formatted only on error.
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T, Failed>;
}

impl<T, E: Into<Cause>> Context<T> for Result<T, E> {
    fn context(self, what: &str) -> Result<T, Failed> {
        self.map_err(|e| Failed { what: what.to_string(), cause: e.into() })
    }
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T, Failed> {
        self.map_err(|e| Failed { what: what(), cause: e.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_cause_as_the_source() {
        let e = Err::<(), _>(std::io::Error::other("disk full")).context("writing x").unwrap_err();
        assert_eq!(e.to_string(), "writing x");
        assert_eq!(std::error::Error::source(&e).map(|c| c.to_string()).as_deref(), Some("disk full"));
    }
}
