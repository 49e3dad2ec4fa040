//! The engine's per-colour, per-frame pipeline (docs/DESIGN.md section 3), streaming in overlapped bands
//! (docs/DESIGN.md section 5):
//!
//! ```text
//! U = 0
//! for l in 0..N:                                   # from the SLM side towards the viewer
//!     U = P_l(U)                                   # C-RSD step with the gap's kernel; skipped while U is 0
//!     E = (s A + b) phasor(phi_l)                  # LAE (optional) and the counter-based random phase
//!     U = U (1 - alpha_l) + E alpha_l              # occlusion compositing
//! front = U                                        # -> the long hop (crate::longhop) and the quantiser
//! ```
//!
//! **Bands.** The frame is cut into bands of B output rows. A band's front rows depend on
//! `(N - 1)(K - 1) / 2` rows of halo on each side, so layer `l` of band `[y0, y1)` is computed over rows
//! `[y0 - (N - 1 - l) r, y1 + (N - 1 - l) r)` clipped to the frame (`r = (K - 1) / 2`): the halo shrinks
//! by `r` rows per layer and is recomputed by the neighbouring band (B = H: no recomputation). Outside
//! the frame the field is zero (rows and columns), the same boundary as a full-frame convolution, so every
//! band size gives bit-identical front rows. MPI rows come in one at a time through [`MpiSource`]; front
//! rows come out into the caller's slice.
//!
//! **Working set** ([`Geometry::lens`], checked by [`run_band`]; a buffer one element short is
//! [`PipelineError::Buffer`]), with `R = min(B + (N - 1)(K - 1), H)` rows of the widest band field:
//!
//! ```text
//! field samples = (W + K - 1)(R + K - 1)          padded band field
//!               + W R                             step output
//!               + W (R + K - 1)   (separable)     row-pass scratch
//! f32 reals     = 2 W  (4 W with an LAE)          one source row: amplitude, alpha (scale, bias)
//! bytes         = S * samples + 4 * reals         S = 4 (Q4.12, Complex<i16>) or 8 (f32)
//! ```
//!
//! plus what the caller keeps anyway: the `N - 1` prepared tap sets, the 12 KiB [`PhasorTable`] and the
//! front rows. Example: W = 1280, N = 21, K = 9, separable, Q4.12: B = 800 (= H) needs 12,406,016 bytes, B = 32
//! (R = 192) 3,047,680 bytes but recomputes `(N B + (K - 1) N (N - 1) / 2) / (N B)` = 3.5x the pixel-layers;
//! `docs/ENGINE.md` has the table. (Row pipelining, which would not recompute, is not implemented.)
//!
//! **Skipping** ([`Layers::skip`]): a band tracks the rows where its field can be non-zero; a step only
//! propagates those rows widened by `r` (nothing before the first non-empty layer), and compositing only
//! touches the rows [`MpiSource::occupied_rows`] reports (transparent layers and rows only propagate).
//! Skipped work is exact (zero in, zero out), so the output is bit-identical with skipping on and off;
//! [`PipelineStats`] counts pixel-layers done and skipped.
//!
//! **Merged steps** ([`Layers::merged`], opt-in): across a run of transparent layers a single step with a
//! kernel designed for the sum of the gaps ([`MergedStep`], [`crate::kernel::Kernel::merged`]) replaces
//! one step per gap. A band's halo rows still suffice: the step into layer `to` reads `r` rows around
//! `target(to)`, inside `target(from)`. This is not exact (the merged kernel is not the product of the gap
//! kernels); the difference is bounded by the kernels' responses (tests) and measured in
//! docs/ACCURACY.md. With no merged steps, skipping stays bit-identical to no skipping.
//!
//! [`PhasorTable`]: crate::phase::PhasorTable

mod error;
mod geometry;
mod run;
mod source;

pub use error::PipelineError;
pub use geometry::{Geometry, GeometryParams, WorkLens};
pub use run::{Frame, Layers, MergedStep, PipelineStats, run, run_band, working_set_bytes};
pub use source::{MpiSource, SourceRow};

#[cfg(test)]
mod tests;
