//! Amplitude discard and the SLM's phase levels.
//!
//! [`phase_of`] takes the phase of an f32 complex sample by `atan2` (zero or non-finite samples get phase
//! 0: deterministic, never NaN). [`PhaseLevels`] is either `2^n` uniform levels or a table (the TI PLM's 16
//! levels, [`PhaseLevels::ti_plm`]); [`PhaseLevels::nearest`] picks the nearest level on the circle and
//! returns its index, which is what the SLM is sent.

mod discard;
mod error;
mod levels;

pub use discard::{phase_of, quantise_field, quantise_phases};
pub use error::QuantiseError;
pub use levels::{MAX_TABLE_LEVELS, PhaseLevels, TI_PLM_DESIGN_WAVELENGTH_M, TI_PLM_FRACTIONS};
/// The f32 complex sample type (re-exported from `num-complex`).
pub use num_complex::Complex32;

#[cfg(test)]
mod tests;
