//! Training linear amplitude encoders (LAE) on the host (docs/DESIGN.md section 7).
//!
//! [`model`] is a differentiable f64 copy of the core pipeline for one colour (the core's gap kernels,
//! counter-based phasors, compositing order, full-frame long hop grid and transfer table, amplitude
//! discard) followed by the focal-stack viewer; its reverse pass is written by hand ([`crate::reference::layered`], [`fft`],
//! [`model`], [`loss`]) and checked against central finite differences (`tests`). [`step`] evaluates the
//! loss and gradient of a sample with the frames in parallel, [`adam`] updates, [`data`] makes samples,
//! [`trainer`] runs the loop with validation, [`checkpoint`] saves and resumes it, [`export`] writes the
//! core's LAE format and `.npy`, [`init`] starts a run from an LAE file, [`transfer`] carries a tile LAE trained in a window to the full frame.

pub mod adam;
pub mod checkpoint;
pub mod data;
mod error;
pub mod export;
pub mod fft;
pub mod gain;
pub mod init;
pub mod loss;
pub mod maps;
pub mod model;
pub mod periodic;
pub mod regions;
pub mod schedule;
pub mod step;
pub mod trainer;
pub mod transfer;

pub use error::TrainError;

#[cfg(test)]
pub(crate) mod testing;
#[cfg(test)]
mod tests;
