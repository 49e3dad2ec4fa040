//! Arbitrary bytes as `mpi.toml`: a validated manifest or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::io::mpi_dir;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(m) = mpi_dir::parse_manifest(text, "fuzz") {
            // What we write for a valid manifest reads back the same.
            let back = mpi_dir::parse_manifest(&m.to_toml(), "re-encoded").expect("own output parses");
            assert_eq!(back, m);
        }
    }
});
