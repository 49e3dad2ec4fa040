//! File formats: everything rph reads from or writes to disk.
//!
//! Every reader takes untrusted bytes and returns an error (naming the file) instead of panicking;
//! every writer goes through [`atomic`], so a crash or a full disk never leaves a half-written file.
//!
//! - [`atomic`]: write-then-rename for files and whole directories.
//! - [`npy`]: NumPy `.npy` arrays (fields and planes for exchange with Python).
//! - [`image`]: PNG images, sRGB transfer functions, phase patterns as 8-bit grey PNGs.
//! - [`mpi_dir`]: the MPI directory (`mpi.toml` + one RGBA PNG per layer).
//! - [`holo_dir`]: the hologram directory (`holo.toml` + one phase pattern per colour and frame).
//! - [`lae_file`]: learned linear amplitude encoder files (read and validated whole).
//! - [`read`]: bounded reads: the most bytes each format can hold, checked before allocating.
//! - [`FileError`]: the directory formats' error, naming the file at fault.

pub mod atomic;
mod file_error;
pub mod holo_dir;
pub mod image;
pub mod lae_file;
pub mod mpi_dir;
pub mod npy;
pub mod read;

pub use file_error::FileError;
