//! Float64 reference optics: the yardstick every fast path is measured against.
//!
//! Straightforward, full-frame and in f64, so that the core's fixed-point, tiled, compact-kernel
//! pipeline can be checked against it (docs/DESIGN.md sections 2, 3 and 6). Conventions: SI units, exact FFT
//! frequencies ([`fft::fftfreq`]), numpy's FFT normalisation, layer 0 nearest the SLM.
//!
//! - [`fft`]: 2-D FFT on rustfft, `fftfreq`, smooth FFT sizes.
//! - [`padding`]: linear-convolution padding (diffraction spread) and the padded grid.
//! - [`transfer`]: the band-limited ASM transfer function (Matsushima limit, band-edge taper).
//! - [`asm`]: propagation with cached transfer functions ([`AsmPropagator`]).
//! - [`phases`], [`lae`], [`mod@composite`]: the exact layered compositing of an MPI to the SLM plane.
//! - [`layered`]: the layer loop every f64 model shares, and the core's C-RSD step in f64.
//! - [`quantise`]: amplitude discard and SLM phase levels (uniform, TI PLM table).
//! - [`viewer`]: what a viewer sees: focal stacks and pupil views.
//! - [`target_stack`]: the target focal stack (occlusion-aware incoherent defocus of the MPI).
#![warn(missing_docs)]

pub mod asm;
pub mod composite;
pub mod error;
pub mod fft;
pub mod lae;
pub mod layered;
pub mod padding;
pub mod phases;
pub mod quantise;
pub mod target_stack;
pub mod transfer;
pub mod viewer;

#[cfg(test)]
mod test_util;

pub use asm::{AsmOptions, AsmPropagator, SpectralAperture};
pub use composite::{composite, composite_colours};
pub use error::ReferenceError;
pub use fft::{Fft2, fftfreq, smooth_size};
pub use lae::Lae;
pub use padding::{Padding, spread_px};
pub use phases::{CorePhases, PhaseSource};
pub use quantise::{PhaseLevels, Quantised, amplitude_discard};
pub use transfer::{Propagation, transfer_function};
pub use viewer::{Pupil, PupilViews, focal_stack, pupil_views};
