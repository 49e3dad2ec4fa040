//! Arbitrary bytes as `holo.json`: a checked manifest or an error, never a panic; a checked manifest's
//! file list covers every (colour, frame) with plain file names.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::io::holo_dir;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = holo_dir::parse_manifest(text, "fuzz") {
            assert_eq!(c.files.len(), c.colours.len() * c.manifest.frames);
            assert!(c.files.iter().all(|f| !f.contains('/') && !f.contains('\\') && f != ".."));
        }
    }
});
