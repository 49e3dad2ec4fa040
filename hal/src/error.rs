//! One small error vocabulary for every trait in this crate, in the embedded-hal style: each
//! implementation has its own error type, and callers that only need to decide what to do next
//! (retry, reconnect, give up) look at [`Error::kind`].

/// What went wrong, coarse enough to act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// No answer in time (a report or a reply did not arrive). Retrying may help.
    Timeout,
    /// The device is gone (unplugged, no USB subsystem, not found). Reconnect before retrying.
    Disconnected,
    /// Bytes that do not follow the protocol (bad length, wrong sequence number, short report).
    Protocol,
    /// The device answered with its error bit set (it refused or failed the command).
    Device,
    /// An argument outside what the device or the protocol accepts (size, index, exposure).
    InvalidArgument,
    /// A call in the wrong state (emit before arm, reconfigure while running).
    InvalidState,
    /// A pin, PWM or bus under a driver failed.
    Hardware,
    /// A caller-provided buffer was too small for the result.
    BufferTooSmall,
    /// Not supported by this implementation.
    Unsupported,
    /// Anything else.
    Other,
}

/// An error that can say which [`ErrorKind`] it is.
pub trait Error: core::fmt::Debug {
    /// The kind of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            ErrorKind::Timeout => "timeout",
            ErrorKind::Disconnected => "device disconnected or not present",
            ErrorKind::Protocol => "protocol violation",
            ErrorKind::Device => "the device reported an error",
            ErrorKind::InvalidArgument => "invalid argument",
            ErrorKind::InvalidState => "invalid state for this call",
            ErrorKind::Hardware => "hardware (pin, PWM or bus) failure",
            ErrorKind::BufferTooSmall => "buffer too small",
            ErrorKind::Unsupported => "unsupported",
            ErrorKind::Other => "other error",
        };
        f.write_str(s)
    }
}
