//! Arbitrary bytes as an `.obj` (its MTL an arbitrary tail of the same bytes): a mesh or an error, never
//! a panic; a mesh that loads passes its own invariant check and rasterises on a tiny camera.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::render::camera::{Camera, Pose};
use rph_host::render::slab::{SlabMode, Slabs};
use rph_host::render::{RenderError, obj, raster};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let split = data.first().map_or(0, |&b| b as usize).min(data.len());
    let (mtl, text) = data.split_at(split);
    let mtl = mtl.to_vec();
    let resolve = move |name: &str| -> Result<Vec<u8>, RenderError> {
        if name.ends_with(".mtl") { Ok(mtl.clone()) } else { Err(RenderError::input(Path::new(name), "not in the fuzz input")) }
    };
    if let Ok(m) = obj::from_bytes(text, Path::new("fuzz.obj"), &resolve) {
        assert!(m.check().is_ok());
        if m.triangles.len() <= 256 {
            let cam = Camera::simple(Pose::default(), 24, 16, 20.0, vec![0.0, 1.0, 2.0]);
            let slabs = Slabs::new(cam.diopters.clone(), SlabMode::Linear);
            let layers = raster::render_mesh(&m, &cam, &slabs, &indicatif::ProgressBar::hidden());
            assert!(layers.iter().all(|l| l.alpha.iter().all(|a| (0.0..=1.0).contains(a))));
        }
    }
});
