//! `Kernel::from_bytes` on arbitrary bytes (optionally with the CRC fixed up, so the fuzzer gets past the
//! checksum to the field and tap checks). An accepted kernel re-encodes to the same bytes and can be
//! prepared for both arithmetics and run on a small tile.
#![no_main]
use libfuzzer_sys::fuzz_target;
use num_complex::{Complex, Complex32};
use rph_core::crsd::{CrsdArith, F32, Q12, tile_lengths};
use rph_core::kernel::Kernel;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let mut bytes = rest.to_vec();
    if mode & 1 == 1 {
        rph_fuzz::fix_crc(&mut bytes);
    }
    let Ok(kernel) = Kernel::from_bytes(&bytes) else { return };
    let mut again = vec![0u8; kernel.encoded_len()];
    assert_eq!(kernel.write_bytes(&mut again), Ok(bytes.len()));
    assert_eq!(again, bytes, "re-encoding differs");
    assert_eq!(Kernel::from_bytes(&again), Ok(kernel));
    let k = kernel.k();
    let (w, h) = (4, 3);
    let (ni, ns, no) = tile_lengths(k, w, h).unwrap();
    let q = Q12::prepare(&kernel);
    let input = vec![Complex::new(32767i16, -32768i16); ni];
    let mut out = vec![Complex::new(0i16, 0); no];
    let mut scr = vec![Complex::new(0i16, 0); ns];
    Q12::step(&q, &input, &mut out, w, h).unwrap();
    let f = F32::prepare(&kernel);
    let fin = vec![Complex32::new(8.0, -8.0); ni];
    let mut fout = vec![Complex32::new(0.0, 0.0); no];
    let mut fscr = vec![Complex32::new(0.0, 0.0); ns];
    F32::step(&f, &fin, &mut fout, w, h).unwrap();
    assert!(fout.iter().all(|v| v.re.is_finite() && v.im.is_finite()));
    if kernel.is_separable() {
        Q12::step_separable(&q, &input, &mut scr, &mut out, w, h).unwrap();
        F32::step_separable(&f, &fin, &mut fscr, &mut fout, w, h).unwrap();
        assert!(fout.iter().all(|v| v.re.is_finite() && v.im.is_finite()));
    }
});
