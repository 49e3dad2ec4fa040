//! # rph-host: the host side of rph
//!
//! Everything that needs `std`: MPI files and generated scenes, the float64 reference optics every fast
//! path is measured against, the simulation of what a viewer sees, image metrics, and the `rph` CLI.
//! The optical set-up always comes from one validated [`rph_core::optics::Optics`]; [`config`] reads it
//! from TOML.

pub mod baseline;
pub mod bench;
pub mod budget;
pub mod builtin;
pub mod cli;
pub mod config;
pub mod display;
pub mod engine;
pub mod failed;
pub mod fft;
pub mod grid;
pub mod holo;
pub mod io;
pub mod metrics;
pub mod mpi;
pub mod reference;
pub mod render;
pub mod rng;
pub mod scene;
pub mod sim;
pub mod srgb;
pub mod stream;
pub mod test_support;
pub mod train;
pub mod unknown;
