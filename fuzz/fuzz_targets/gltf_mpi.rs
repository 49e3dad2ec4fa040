//! Arbitrary bytes as a `.gltf` / `.glb` all the way to an MPI: the reader returns a mesh or an error
//! (never a panic, external files refused), and a mesh renders into a valid MPI on a tiny camera.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::render::camera::{Camera, Pose};
use rph_host::render::slab::{SlabMode, Slabs};
use rph_host::render::{RenderError, gltf_in, planes_to_mpi, raster};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let none = |name: &str| -> Result<Vec<u8>, RenderError> { Err(RenderError::input(Path::new(name), "no external files")) };
    if let Ok(m) = gltf_in::from_bytes(data, Path::new("fuzz.glb"), &none) {
        assert!(m.check().is_ok());
        if m.triangles.len() <= 4096 {
            let cam = Camera::simple(m.camera.unwrap_or_default(), 24, 16, 20.0, vec![0.0, 1.0, 2.0]);
            let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Hard);
            let layers = raster::render_mesh(&m, &cam, &slabs, &indicatif::ProgressBar::hidden());
            planes_to_mpi(layers, 24, 16, cam.diopters.clone()).expect("rendered layers form an MPI");
        }
    }
    let _ = Pose::default();
});
