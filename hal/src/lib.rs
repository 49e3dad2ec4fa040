//! # rph-hal: hardware behind small traits
//!
//! * [`board`]: named board profiles (the PLM frame and its controllers, as data) and the placement
//!   of a hologram inside the PLM's frame.
//! * [`slm`]: the [`Slm`] trait (geometry, phase levels per wavelength, load a sequence of phase
//!   frames with colour, exposure and dark time, start, stop, status).
//! * [`laser`]: the [`Laser`] trait (a checked Off → Armed → Emitting state machine), a PWM laser
//!   driver over embedded-hal 1.0 with a typestate API, and a sequencer that turns frames × colours
//!   into the DLPC900 pattern LUT.
//! * [`dlpc900`]: the TI DLPC900 protocol (packets, on-the-fly commands, the 48-byte image header,
//!   enhanced run-length coding, 24-plane packing, the TI PLM phase encoding) and a driver.
//! * [`transport`]: the report pipe the driver talks to; an emulated DLPC900 (feature `std`) and
//!   rusb (feature `usb`).
//!
//! Everything except the emulator, the recorder and USB is `no_std` and allocation-free: encoders
//! write to caller buffers or closures. Nothing here has been tried on real hardware; see
//! `docs/HAL.md` for what is checked against published bytes and what is not.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

pub mod board;
pub mod dlpc900;
pub mod error;
#[cfg(feature = "std")]
pub mod frames;
pub mod laser;
#[cfg(feature = "std")]
pub mod mock;
pub mod slm;
pub mod transport;

pub use error::{Error, ErrorKind};
pub use laser::Laser;
pub use slm::{Colour, FrameTiming, Geometry, PhaseLevels, PhaseSequence, Slm, SlmStatus};
pub use transport::Transport;
