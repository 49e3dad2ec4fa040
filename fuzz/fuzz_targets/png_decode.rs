//! Arbitrary bytes as a PNG (with small size limits so the fuzzer explores, not allocates).
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::io::image;

fuzz_target!(|data: &[u8]| {
    let limits = image::PngLimits { max_side: 4096, max_pixels: 1 << 20 };
    if let Ok(img) = image::decode_png_with(data, "fuzz", limits) {
        assert!(img.rgba.data().iter().flatten().all(|v| (0.0..=1.0).contains(v)));
        assert!(img.rgba.width() <= 4096 && img.rgba.len() <= 1 << 20);
    }
});
