//! Arbitrary bytes as a training checkpoint: parsed states or an error, never a panic, and nothing
//! allocated beyond what the bytes hold.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rph_host::train::checkpoint;

fuzz_target!(|data: &[u8]| {
    if let Ok((meta, states)) = checkpoint::parse(data, "fuzz") {
        assert_eq!(states.len(), meta.colours);
        for st in &states {
            assert_eq!(st.params.s.len(), meta.len);
            assert_eq!(st.adam_b.v.len(), meta.len);
        }
    }
});
