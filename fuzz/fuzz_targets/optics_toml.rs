//! Arbitrary bytes as the optics configuration: validated optics or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(o) = rph_host::config::optics_from_str(text, "fuzz") {
            // Derived figures of a validated set-up must be computable.
            for l in o.layers() {
                assert!(l.diopter.is_finite() && l.distance_m.is_finite());
            }
            for c in rph_core::optics::Colour::ALL {
                let _ = o.long_hop_padding_px(c);
            }
        }
    }
});
