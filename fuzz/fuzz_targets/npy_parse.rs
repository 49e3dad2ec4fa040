//! Arbitrary bytes as a `.npy` file: must return an array or an error, never panic or over-allocate.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::io::npy;

fuzz_target!(|data: &[u8]| {
    if let Ok(a) = npy::parse(data, "fuzz") {
        // A parsed array re-encodes and parses back to itself (NaN payloads compare by bits via Debug).
        assert_eq!(a.shape.iter().product::<usize>(), a.data.len());
        if let Ok(bytes) = npy::encode(&a) {
            let b = npy::parse(&bytes, "re-encoded").expect("own output parses");
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
        let _ = a.clone().into_field();
        let _ = a.clone().into_plane();
        let _ = a.into_u8_plane();
    }
});
