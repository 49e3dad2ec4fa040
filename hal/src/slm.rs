//! The spatial light modulator seen from the hologram pipeline: a grid of phase pixels with a
//! few discrete phase levels (which depend on the wavelength), onto which a sequence of phase
//! frames is loaded, each shown in one colour for an exposure followed by a dark time.
//!
//! Frames are handed over as a [`PhaseSequence`] (a function from frame and pixel to a level)
//! rather than as buffers, so that a `no_std` driver can stream them without allocating.

use crate::error::{Error, ErrorKind};

/// A laser colour (which light source shows a frame): the core's own type, so that a colour means the same
/// channel (red 0, green 1, blue 2) from the engine to the lasers.
pub use rph_core::optics::Colour;

/// Size of the SLM in phase pixels (not in mirrors or memory cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Geometry {
    /// Phase pixels per row.
    pub width: u16,
    /// Rows.
    pub height: u16,
    /// Pixel pitch in nanometres.
    pub pitch_nm: u32,
}

/// The phase levels an SLM shows at one wavelength: the core's own type, so that the engine, the
/// simulation and the device quantise with one table and one nearest-level rule (on the circle,
/// NaN-free; [`PhaseLevels::nearest`]).
pub use rph_core::quantise::PhaseLevels;

/// How one frame of a sequence is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameTiming {
    /// Which light source is on while the frame is shown.
    pub colour: Colour,
    /// How long the frame is shown, microseconds.
    pub exposure_us: u32,
    /// Dark time after the exposure, microseconds.
    pub dark_us: u32,
}

/// A sequence of phase frames given as a function, so drivers can stream it without buffers.
pub trait PhaseSequence {
    /// Number of frames.
    fn frame_count(&self) -> usize;
    /// Timing and colour of frame `frame`.
    fn timing(&self, frame: usize) -> FrameTiming;
    /// Phase level (0..levels) of phase pixel (`x`, `y`) in frame `frame`.
    fn level(&self, frame: usize, x: u16, y: u16) -> u8;
}

/// What an SLM is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlmStatus {
    /// No sequence loaded.
    Idle,
    /// A sequence of this many frames is loaded and stopped.
    Loaded {
        /// Frames loaded.
        frames: u16,
    },
    /// The loaded sequence is being shown.
    Running {
        /// Frames loaded.
        frames: u16,
    },
}

/// A phase-only SLM.
pub trait Slm {
    /// The implementation's error.
    type Error: Error;
    /// Size in phase pixels.
    fn geometry(&self) -> Geometry;
    /// Phase of each level at `wavelength_nm`; `ErrorKind::InvalidArgument` for a wavelength the SLM
    /// cannot show (zero).
    fn phase_levels(&self, wavelength_nm: u32) -> Result<PhaseLevels, ErrorKind>;
    /// Stop anything running and load `seq` (it must match [`Slm::geometry`]).
    fn load<S: PhaseSequence>(&mut self, seq: &S) -> Result<(), Self::Error>;
    /// Start showing the loaded sequence (repeating).
    fn start(&mut self) -> Result<(), Self::Error>;
    /// Stop showing it.
    fn stop(&mut self) -> Result<(), Self::Error>;
    /// Current status.
    fn status(&mut self) -> Result<SlmStatus, Self::Error>;
}

/// A sequence given by two functions: [`from_fn`].
#[derive(Clone, Copy, Debug)]
pub struct FromFn<T, L> {
    frames: usize,
    timing: T,
    level: L,
}

/// The sequence of `frames` frames whose frame `j` is shown with `timing(j)` and has level
/// `level(j, x, y)` at phase pixel (`x`, `y`).
pub fn from_fn<T, L>(frames: usize, timing: T, level: L) -> FromFn<T, L>
where
    T: Fn(usize) -> FrameTiming,
    L: Fn(usize, u16, u16) -> u8,
{
    FromFn { frames, timing, level }
}

impl<T, L> PhaseSequence for FromFn<T, L>
where
    T: Fn(usize) -> FrameTiming,
    L: Fn(usize, u16, u16) -> u8,
{
    fn frame_count(&self) -> usize {
        self.frames
    }
    fn timing(&self, frame: usize) -> FrameTiming {
        (self.timing)(frame)
    }
    fn level(&self, frame: usize, x: u16, y: u16) -> u8 {
        (self.level)(frame, x, y)
    }
}
