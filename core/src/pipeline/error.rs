//! Why the pipeline refused to run.

use crate::error::LengthError;
use core::fmt;

use crate::crsd::CrsdError;

/// A pipeline error: bad geometry, a buffer too short, a source that failed, or a refused C-RSD step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PipelineError {
    /// A geometry field is out of range.
    Geometry {
        /// Which field.
        what: &'static str,
        /// Its value.
        value: u32,
    },
    /// The geometry's buffers overflow `usize`.
    TooLarge,
    /// A caller buffer is shorter (or, for the front rows, not exactly as long) as required.
    Buffer(LengthError),
    /// The number of gap kernels is not `layers - 1`.
    Kernels {
        /// Kernels required.
        expected: usize,
        /// Kernels given.
        got: usize,
    },
    /// The band index is past the last band.
    Band {
        /// Band asked for.
        band: u32,
        /// Bands in the frame.
        bands: u32,
    },
    /// The MPI source could not give a row.
    Source {
        /// Layer.
        layer: u32,
        /// Row.
        row: u32,
    },
    /// A merged step does not span at least two gaps inside the frame's layers.
    Merged {
        /// Its first layer.
        from: u32,
        /// Its last layer.
        to: u32,
        /// Layers in the frame.
        layers: u32,
    },
    /// A C-RSD step refused its tiles (kernel size or separability differ from the geometry).
    Step(CrsdError),
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PipelineError::Geometry { what, value } => write!(f, "pipeline geometry: {what} = {value} is out of range"),
            PipelineError::TooLarge => write!(f, "pipeline buffers overflow usize"),
            PipelineError::Buffer(e) => write!(f, "pipeline buffer: {e}"),
            PipelineError::Kernels { expected, got } => write!(f, "{got} gap kernels, {expected} required"),
            PipelineError::Band { band, bands } => write!(f, "band {band} of a frame of {bands} bands"),
            PipelineError::Source { layer, row } => write!(f, "the MPI source failed at layer {layer}, row {row}"),
            PipelineError::Merged { from, to, layers } => write!(
                f,
                "merged step from layer {from} to {to}: needs from + 2 <= to <= {} ({layers} layers)",
                layers.saturating_sub(1)
            ),
            PipelineError::Step(e) => write!(f, "C-RSD step: {e}"),
        }
    }
}

impl core::error::Error for PipelineError {}

impl From<CrsdError> for PipelineError {
    fn from(e: CrsdError) -> Self {
        PipelineError::Step(e)
    }
}
