//! The long ASM hop from the last layer back to the SLM, in f32 on microfft, allocation-free.
//!
//! - [`Transfer`]: the band-limited ASM transfer function with the raised-cosine band-edge taper, the same
//!   definition as the host's f64 reference (phase in f64, cancellation-free; docs/DESIGN.md section 3).
//! - [`Fft`] / [`FftSize`]: the 1-D FFT the 2-D passes use (microfft's fixed sizes, or any faster one).
//! - [`FullFrame`]: one power-of-two grid of at least (W + pad) x (H + pad) with a band-edge taper (the window's output needs no more), (W + 2 pad) x (H + 2 pad) with the hard edge.
//! - [`Tiled`]: overlap-save tiles with a halo derived from the spread, the taper and a tolerance.
//!
//! Every buffer is the caller's: the field in, the field out, the FFT work area and one column scratch.

mod error;
mod fft;
mod full;
mod tiled;
mod transfer;

pub use error::LongHopError;
pub use fft::{Fft, Fft2, FftSize, HopWork};
pub use full::FullFrame;
/// The f32 complex sample type of every buffer (re-exported from `num-complex`).
pub use num_complex::Complex32;
pub use tiled::{Tiled, halo_margin_px};
pub use transfer::{Propagation, Transfer, asm_phase, band_limit, edge_weight};

#[cfg(test)]
mod tests;
