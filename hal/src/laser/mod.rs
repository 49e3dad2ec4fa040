//! Lasers: the [`Laser`] trait (a checked state machine), a PWM driver over embedded-hal 1.0
//! with a typestate front ([`driver`]), and the sequencer that ties colours to SLM frames
//! ([`sequencer`]).
//!
//! Safety rules every implementation keeps (the software sits on top of a hardware interlock and
//! does not replace it): power is 0 before enable; power rises in a bounded ramp; any error ends
//! with power 0 and then enable low; so does drop. Emission needs an explicit `arm` first.

use crate::error::Error;
use crate::slm::Colour;

pub mod driver;
pub mod mock;
pub mod sequencer;

/// Power as a fraction of the channel's maximum, in per mille (0..=1000).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Permille(pub u16);

impl Permille {
    /// Zero.
    pub const ZERO: Permille = Permille(0);
    /// Full power.
    pub const FULL: Permille = Permille(1000);
}

/// Where a channel is in its life cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaserState {
    /// Power 0, enable low.
    Off,
    /// Power 0, enable high: ready to emit.
    Armed,
    /// Power above 0 possible.
    Emitting,
}

/// One laser channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The colour it lights.
    pub colour: Colour,
    /// Wavelength, nm.
    pub wavelength_nm: u32,
}

/// A set of laser channels with a checked Off → Armed → Emitting state machine.
pub trait Laser {
    /// The implementation's error.
    type Error: Error;
    /// The channels, indexed from 0.
    fn channels(&self) -> &[ChannelInfo];
    /// State of channel `ch`.
    fn state(&self, ch: usize) -> LaserState;
    /// Off → Armed: power 0, then enable.
    fn arm(&mut self, ch: usize) -> Result<(), Self::Error>;
    /// Armed or Emitting → Emitting at `power` (ramped). Fails with `InvalidState` when Off.
    fn emit(&mut self, ch: usize, power: Permille) -> Result<(), Self::Error>;
    /// Any → Off: power 0, then disable.
    fn off(&mut self, ch: usize) -> Result<(), Self::Error>;
    /// Every channel off; returns the first error but tries all channels.
    fn all_off(&mut self) -> Result<(), Self::Error> {
        let mut first = Ok(());
        for ch in 0..self.channels().len() {
            if let Err(e) = self.off(ch)
                && first.is_ok()
            {
                first = Err(e);
            }
        }
        first
    }
    /// The channel that lights `colour`.
    fn channel_of(&self, colour: Colour) -> Option<usize> {
        self.channels().iter().position(|c| c.colour == colour)
    }
}
