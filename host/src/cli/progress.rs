//! Progress bars for long stages, silenced by `--quiet` or when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Creates progress bars with one policy for the whole command.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    quiet: bool,
}

impl Progress {
    /// `quiet` hides every bar (scripts, CI).
    pub fn new(quiet: bool) -> Self {
        Progress { quiet }
    }

    /// A bar of `len` steps labelled `what`.
    pub fn bar(&self, len: u64, what: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{msg:>24} [{bar:32}] {pos}/{len} {elapsed_precise} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(what.to_string());
        bar
    }

    /// Prints a warning or note, also when quiet (it tells the user about the result, not the progress).
    pub fn warn(&self, line: &str) {
        say_err!("{line}");
    }

    /// Prints a status line unless quiet.
    pub fn note(&self, line: &str) {
        if !self.quiet {
            say_err!("{line}");
        }
    }
}
