//! Typed errors of kernel design and kernel loading.

use core::fmt;

/// Why a kernel could not be designed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelError {
    /// K is not one of [`super::SUPPORTED_K`].
    UnsupportedSize(u32),
    /// The pitch is not finite and > 0 (metres).
    BadPitch(f64),
    /// The wavelength is not finite, > 0 and below 2 x pitch (metres).
    BadWavelength(f64),
    /// The gap is not finite, >= 0 and <= [`super::MAX_GAP_M`] (metres).
    BadGap(f64),
    /// The band fraction is not finite and in (0, 1].
    BadBand(f64),
    /// A merged kernel needs a gain-constrained design (chaining an unbounded one grows the field).
    UnboundedMerge,
    /// The layer range of a merged kernel is empty or past the last layer.
    BadLayerRange {
        /// First layer (its gap is not included).
        from: u32,
        /// Last layer (its gap is included).
        to: u32,
    },
    /// The least-squares system was singular (should not happen for valid inputs).
    Singular,
}

impl fmt::Display for KernelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            KernelError::UnsupportedSize(k) => write!(f, "kernel size {k}: expected one of 3, 5, 7, 9, 11, 13"),
            KernelError::BadPitch(p) => write!(f, "pitch {p} m: expected finite and > 0"),
            KernelError::BadWavelength(l) => write!(f, "wavelength {l} m: expected finite, > 0 and < 2 x pitch"),
            KernelError::BadGap(z) => write!(f, "gap {z} m: expected finite, >= 0 and <= {} m", super::MAX_GAP_M),
            KernelError::BadBand(b) => write!(f, "band fraction {b}: expected in (0, 1]"),
            KernelError::UnboundedMerge => write!(f, "merged kernels need a gain-constrained design"),
            KernelError::BadLayerRange { from, to } => write!(f, "layer range {from}..={to} is empty or too long"),
            KernelError::Singular => write!(f, "kernel least-squares system is singular"),
        }
    }
}

impl core::error::Error for KernelError {}

/// Why bytes were not accepted as a serialised kernel (see `docs/KERNELS.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FormatError {
    /// Fewer bytes than the header, or than the header says.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// More bytes than the header says.
    TrailingBytes {
        /// Bytes expected.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// The first four bytes are not `RPHK`.
    BadMagic,
    /// A version this loader does not read.
    UnsupportedVersion(u16),
    /// Unknown design code.
    BadDesign(u8),
    /// Unknown flag bits or non-zero reserved bytes.
    BadFlags,
    /// The tap count does not match K and the separable flag.
    BadTapCount(u16),
    /// A header value failed the same validation as kernel design.
    BadParameter(KernelError),
    /// An f32 tap is not finite or has |re| or |im| above [`super::MAX_TAP`].
    BadTap(usize),
    /// A Q1.15 tap differs from the rounded f32 tap.
    TapMismatch(usize),
    /// The CRC-32 does not match.
    BadChecksum {
        /// Stored value.
        stored: u32,
        /// Value computed over the bytes.
        computed: u32,
    },
    /// The output buffer is too small for [`super::Kernel::write_bytes`].
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
    },
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FormatError::Truncated { needed, got } => write!(f, "kernel file truncated: {got} of {needed} bytes"),
            FormatError::TrailingBytes { expected, got } => {
                write!(f, "kernel file has {got} bytes, expected {expected}")
            }
            FormatError::BadMagic => write!(f, "not a kernel file (magic is not RPHK)"),
            FormatError::UnsupportedVersion(v) => write!(f, "kernel file version {v} is not supported"),
            FormatError::BadDesign(d) => write!(f, "unknown kernel design code {d}"),
            FormatError::BadFlags => write!(f, "unknown flags or non-zero reserved bytes"),
            FormatError::BadTapCount(n) => write!(f, "tap count {n} does not match K and the separable flag"),
            FormatError::BadParameter(e) => write!(f, "bad header parameter: {e}"),
            FormatError::BadTap(i) => write!(f, "f32 tap {i} is not finite or out of range"),
            FormatError::TapMismatch(i) => write!(f, "Q1.15 tap {i} does not match its f32 tap"),
            FormatError::BadChecksum { stored, computed } => {
                write!(f, "checksum mismatch: stored {stored:#010x}, computed {computed:#010x}")
            }
            FormatError::BufferTooSmall { needed } => write!(f, "output buffer too small: {needed} bytes needed"),
        }
    }
}

impl core::error::Error for FormatError {}
