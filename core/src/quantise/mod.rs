//! Amplitude discard and the SLM's phase levels.
//!
//! [`phase_of`] takes the phase of an f32 complex sample by `atan2` (zero or non-finite samples get phase
//! 0: deterministic, never NaN). [`PhaseLevels`] is either `2^n` uniform levels or a table (the TI PLM's 16
//! levels, [`PhaseLevels::ti_plm`]); [`PhaseLevels::nearest`] picks the nearest level on the circle and
//! returns its index, which is what the SLM is sent. [`phase_fast`] replaces `atan2` by a polynomial whose
//! error is bounded ([`FAST_PHASE_MAX_ERROR`]); the host engine quantises with it and
//! [`PhaseLevels::nearest_reduced`].

mod discard;
mod error;
mod fast;
mod levels;

pub use discard::{phase_of, quantise_field, quantise_phases};
pub use error::QuantiseError;
pub use fast::{FAST_PHASE_MAX_ERROR, phase_fast, phases_fast, quantise_field_fast};
pub use levels::{MAX_TABLE_LEVELS, PhaseLevels, TI_PLM_DESIGN_WAVELENGTH_M, TI_PLM_FRACTIONS};
/// The f32 complex sample type (re-exported from `num-complex`).
pub use num_complex::Complex32;

#[cfg(test)]
mod tests;
