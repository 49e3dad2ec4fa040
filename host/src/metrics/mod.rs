//! Image and field metrics: PSNR, SSIM, speckle contrast, relative L2, wrapped phase error.
//!
//! Every function states the domain of its inputs: *amplitude* (|U|), *linear intensity* (|U|^2, what a
//! camera or the eye integrates) or *sRGB* (gamma-encoded display values; see [`domain`]). The same
//! numbers in different domains give different scores, so a reported metric always names its domain
//! (docs/DESIGN.md section 6).
//!
//! - [`basic`]: MSE, closed-form least-squares scale, means per colour.
//! - [`psnr`](mod@psnr): PSNR after the least-squares scale or the paper's mean-ratio scale.
//! - [`ssim`](mod@ssim): SSIM as scikit-image computes it (Gaussian window, explicit data range).
//! - [`speckle`]: speckle contrast std/mean over flat regions of the target.
//! - [`field`]: relative L2 of complex fields and planes.
//! - [`phase`]: RMS wrapped phase difference, with optional offset removal and amplitude weighting.
//! - [`periodicity`]: the error's power at a period's harmonics (does a tile repeat in the image?).
//! - [`domain`]: linear intensity to amplitude or sRGB, so metrics can be taken in each domain.
//!
//! All functions return [`MetricError`] instead of panicking: shapes must match, images must be non-empty
//! and samples finite.

pub mod basic;
pub mod domain;
mod error;
pub mod field;
pub mod periodicity;
pub mod phase;
pub mod psnr;
pub mod speckle;
pub mod ssim;

pub use basic::{least_squares_scale, mean, mean_per_colour, mse};
pub use domain::{Domain, to_domain};
pub use error::MetricError;
pub use field::{relative_l2, relative_l2_plane};
pub use phase::{PhaseError, PhaseErrorOptions, PhaseWeighting, field_phase_error, phase_map_error, wrap_phase};
pub use psnr::{DEFAULT_PEAK, Psnr, psnr, psnr_least_squares, psnr_mean_ratio};
pub use speckle::{FlatRegion, SpeckleContrast, flat_mask, speckle_contrast, speckle_contrast_masked};
pub use ssim::{SsimParams, ssim, ssim_colour};
