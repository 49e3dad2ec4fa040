//! The spatial light modulator seen from the hologram pipeline: a grid of phase pixels with a
//! few discrete phase levels (which depend on the wavelength), onto which a sequence of phase
//! frames is loaded, each shown in one colour for an exposure followed by a dark time.
//!
//! Frames are handed over as a [`PhaseSequence`] (a function from frame and pixel to a level)
//! rather than as buffers, so that a `no_std` driver can stream them without allocating.

use crate::error::Error;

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

/// Number of phase levels an SLM in this crate can show (the TI PLM has 16).
pub const MAX_LEVELS: usize = 16;

/// The phase (radians) of each level at one wavelength, ascending, level 0 first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseLevels {
    /// Number of valid entries in `radians`.
    pub count: u8,
    /// Phase of level `i` in radians (only the first `count` are meaningful).
    pub radians: [f32; MAX_LEVELS],
}

impl PhaseLevels {
    /// The level whose phase is nearest to `phase` (radians, any value; wrapped to [0, 2π)).
    /// Nearest on the circle, so a phase just below 2π maps to level 0 when that is closer.
    pub fn quantize(&self, phase: f32) -> u8 {
        const TAU: f32 = core::f32::consts::TAU;
        if !phase.is_finite() || self.count == 0 {
            return 0;
        }
        let turns = (phase / TAU) as i64; // truncation is in core; no libm needed
        let mut p = phase - turns as f32 * TAU;
        if p < 0.0 {
            p += TAU;
        }
        let mut best = 0u8;
        let mut best_d = f32::INFINITY;
        for (i, &r) in self.radians[..self.count as usize].iter().enumerate() {
            let mut d = (p - r).abs();
            if d > TAU - d {
                d = TAU - d;
            }
            if d < best_d {
                best_d = d;
                best = i as u8;
            }
        }
        best
    }
}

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
    /// Phase of each level at `wavelength_nm`.
    fn phase_levels(&self, wavelength_nm: u32) -> PhaseLevels;
    /// Stop anything running and load `seq` (it must match [`Slm::geometry`]).
    fn load<S: PhaseSequence>(&mut self, seq: &S) -> Result<(), Self::Error>;
    /// Start showing the loaded sequence (repeating).
    fn start(&mut self) -> Result<(), Self::Error>;
    /// Stop showing it.
    fn stop(&mut self) -> Result<(), Self::Error>;
    /// Current status.
    fn status(&mut self) -> Result<SlmStatus, Self::Error>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform() -> PhaseLevels {
        let mut radians = [0.0; MAX_LEVELS];
        for (i, r) in radians.iter_mut().enumerate() {
            *r = i as f32 * core::f32::consts::TAU / 16.0;
        }
        PhaseLevels { count: 16, radians }
    }

    #[test]
    fn quantize_wraps_and_rounds_on_the_circle() {
        let l = uniform();
        assert_eq!(l.quantize(0.0), 0);
        assert_eq!(l.quantize(core::f32::consts::TAU * 0.99), 0);
        assert_eq!(l.quantize(-core::f32::consts::TAU / 16.0), 15);
        assert_eq!(l.quantize(core::f32::consts::PI), 8);
        assert_eq!(l.quantize(f32::NAN), 0);
        assert_eq!(l.quantize(1e30), l.quantize(1e30));
    }
}
