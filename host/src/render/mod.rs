//! `rph render`: triangle meshes (glTF, OBJ), 3D Gaussian splats (PLY) and RGB-D images into the
//! diopter-space MPI that `rph holo` reads.
//!
//! Every input kind goes through the one camera model ([`camera`]: the viewer's eye as the optics
//! configuration defines it) and the one slab assignment ([`slab`]). docs/RENDER.md has the formulas.
//!
//! - [`mesh`]: the triangle scene the mesh readers produce; [`raster`]: the slab-by-slab rasteriser.
//! - [`gltf_in`]: `.gltf` / `.glb`; [`obj`]: `.obj` + `.mtl`.
//! - [`ply`]: the 3DGS PLY reader; [`splat`]: EWA splatting, tile by tile, front to back per layer.
//! - [`rgbd`]: a colour image and a depth map (no hidden content).
//! - [`sample`]: the project's sample scene (glTF and the same surfaces as splats).
//! - [`composite`]: the centre view of an MPI (front-to-back over), PSNR.

// Small fixed-size vector loops read best indexed.
#![allow(clippy::needless_range_loop)]

pub mod camera;
pub mod composite;
pub mod gltf_in;
pub mod mesh;
pub mod obj;
pub mod ply;
pub mod raster;
pub mod rgbd;
pub mod sample;
pub mod slab;
pub mod splat;

use std::path::Path;

use crate::grid::Grid;
use crate::mpi::{Mpi, MpiError, MpiLayer};
use raster::LayerPlanes;

/// Why an input could not be rendered. Names the file and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The input's bytes are not what its kind requires.
    #[error("{file}: {what}")]
    Input {
        /// The file at fault.
        file: String,
        /// What is wrong, and what was expected.
        what: String,
    },
    /// The camera cannot be built.
    #[error(transparent)]
    Camera(#[from] camera::CameraError),
    /// The rendered layers do not form an MPI (a bug if it happens).
    #[error("rendered layers: {0}")]
    Mpi(#[from] MpiError),
}

impl RenderError {
    /// An input error for `file`.
    pub fn input(file: &Path, what: impl Into<String>) -> RenderError {
        RenderError::Input { file: file.display().to_string(), what: what.into() }
    }
}

/// Largest input file read into memory (4 GiB): a bound for every reader before it allocates.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Reads a whole input file, refusing one over [`MAX_INPUT_BYTES`] before reading it.
pub fn read_input(path: &Path) -> Result<Vec<u8>, RenderError> {
    let meta = std::fs::metadata(path).map_err(|e| RenderError::input(path, format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(RenderError::input(path, "not a file"));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(RenderError::input(path, format!("{} bytes: expected at most {MAX_INPUT_BYTES}", meta.len())));
    }
    std::fs::read(path).map_err(|e| RenderError::input(path, format!("cannot read: {e}")))
}

/// The kinds of input, from the file name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// `.gltf` or `.glb`.
    Gltf,
    /// `.obj` (with its `.mtl`).
    Obj,
    /// `.ply` Gaussian splats.
    Splats,
    /// `.png` colour image (needs a depth map).
    Rgbd,
}

impl InputKind {
    /// The kind of `path`, from its extension (case-insensitive).
    pub fn of(path: &Path) -> Option<InputKind> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "gltf" | "glb" => Some(InputKind::Gltf),
            "obj" => Some(InputKind::Obj),
            "ply" => Some(InputKind::Splats),
            "png" => Some(InputKind::Rgbd),
            _ => None,
        }
    }
}

/// Wraps rendered layers (straight linear colour, alpha) as an MPI at `diopters`.
pub fn planes_to_mpi(
    layers: Vec<LayerPlanes>,
    width: usize,
    height: usize,
    diopters: Vec<f64>,
) -> Result<Mpi, RenderError> {
    let grid = |v: Vec<f32>| Grid::from_vec(width, height, v).expect("planes have the camera's size");
    let layers = layers
        .into_iter()
        .map(|l| {
            let [r, g, b] = l.colour;
            MpiLayer { colour: [grid(r), grid(g), grid(b)], alpha: grid(l.alpha) }
        })
        .collect();
    Ok(Mpi::new(diopters, layers)?)
}

#[cfg(test)]
mod parallax_tests;
#[cfg(test)]
mod tests;
