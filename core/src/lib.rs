//! # rph-core: the Instant Random Phase Holography engine
//!
//! `#![no_std]` and allocation-free, so that the same code runs as firmware on a display controller and
//! inside the host tools. Everything that depends on the optical set-up reads one validated
//! [`optics::Optics`] value: no stage keeps its own copy of a pitch, a wavelength or a distance.
//!
//! Conventions (shared with the other crates, see `DESIGN.md`):
//! - SI units inside (metres, radians); millimetres, micrometres and nanometres only at user interfaces.
//! - Layer 0 is the diopter-minimum (0 D, optical infinity) layer, nearest the SLM and farthest from the
//!   viewer; light travels from the SLM through layer 0, 1, ... to the last layer.
//! - Colour channels are indexed red = 0, green = 1, blue = 2 ([`optics::Colour`]).
#![cfg_attr(not(test), no_std)]
// No unsafe code except two inner loops that allow it, each with SAFETY notes: `crsd::x86` (SSE2/AVX2
// intrinsics, x86-64 hosts) and `crsd::arm_dsp` (inline assembly, bare-metal ARM). `deny`, not `forbid`, so
// that those two modules can allow it.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod crc;
pub mod crsd;
pub mod kernel;
pub mod lae;
pub mod longhop;
pub mod optics;
pub mod phase;
pub mod pipeline;
pub mod quantise;
