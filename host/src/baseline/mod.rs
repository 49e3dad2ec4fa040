//! Iterative baselines that `rph bench` puts next to the one-step engine, so run time against quality
//! reads as one-step against iterative: Gerchberg-Saxton for one plane ([`gs`]) and Adam on the SLM phase
//! against a focal-stack loss ([`adam`], with its hand-derived gradient in [`loss`]).
//!
//! Everything is float64 through the reference ASM ([`crate::reference::asm`]), one colour at a time; the
//! SLM is phase-only (unit amplitude), as for the engine.

pub mod adam;
mod error;
pub mod gs;
pub mod loss;
#[cfg(test)]
mod testing;

pub use adam::{AdamParams, adam};
pub use error::BaselineError;
pub use gs::gerchberg_saxton;
pub use loss::FocalLoss;
