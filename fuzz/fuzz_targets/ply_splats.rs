//! Arbitrary bytes as a 3DGS `.ply`: a splat set or an error, never a panic or an allocation the bytes
//! cannot back; a parsed set re-encodes and parses back to the same count; it renders on a tiny camera.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::render::camera::{Camera, Pose};
use rph_host::render::ply;
use rph_host::render::slab::{SlabMode, Slabs};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = ply::parse(data, Path::new("fuzz.ply")) {
        assert!(s.len() <= data.len());
        assert!(s.opacity.iter().all(|o| (0.0..=1.0).contains(o)));
        let again = ply::parse(&ply::encode(&s), Path::new("re-encoded.ply")).expect("own output parses");
        assert_eq!(again.len(), s.len());
        if s.len() <= 64 {
            let cam = Camera::simple(Pose::default(), 24, 16, 20.0, vec![0.0, 1.0, 2.0]);
            for mode in [SlabMode::Hard, SlabMode::Linear] {
                let slabs = Slabs::new(cam.diopters.clone(), mode);
                let layers = rph_host::render::splat::render_splats(&s, &cam, &slabs, &indicatif::ProgressBar::hidden());
                assert!(layers.iter().all(|l| l.alpha.iter().all(|a| (0.0..=1.0).contains(a))));
            }
        }
    }
});
