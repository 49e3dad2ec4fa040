use super::*;
use crate::optics::{Colour, Optics};

const LAMBDAS: [f64; 3] = [450e-9, 520e-9, 660e-9];

/// A 0.25 mm, 10.8 um spec; band and renormalisation as [`KernelSpec::recommended`] has them.
fn spec(k: u32, design: Design, separable: bool, lambda: f64) -> KernelSpec {
    KernelSpec { k, design, separable, ..KernelSpec::recommended(0.25e-3, lambda, 10.8e-6) }
}

#[test]
fn bad_specs_give_typed_errors() {
    let good = spec(5, Design::BandFit, true, 520e-9);
    for k in [0, 1, 2, 4, 15, 99] {
        assert_eq!(Kernel::design(&KernelSpec { k, ..good }), Err(KernelError::UnsupportedSize(k)));
    }
    assert!(matches!(
        Kernel::design(&KernelSpec { wavelength_m: f64::NAN, ..good }),
        Err(KernelError::BadWavelength(_))
    ));
    assert!(matches!(Kernel::design(&KernelSpec { wavelength_m: 30e-6, ..good }), Err(KernelError::BadWavelength(_))));
    assert!(matches!(Kernel::design(&KernelSpec { pitch_m: 0.0, ..good }), Err(KernelError::BadPitch(_))));
    assert!(matches!(Kernel::design(&KernelSpec { gap_m: -1e-3, ..good }), Err(KernelError::BadGap(_))));
    assert!(matches!(Kernel::design(&KernelSpec { gap_m: f64::INFINITY, ..good }), Err(KernelError::BadGap(_))));
    assert!(matches!(Kernel::design(&KernelSpec { band: 0.0, ..good }), Err(KernelError::BadBand(_))));
    assert!(matches!(Kernel::design(&KernelSpec { band: f64::NAN, ..good }), Err(KernelError::BadBand(_))));
}

#[test]
fn zero_gap_crop_is_the_identity() {
    for sep in [false, true] {
        let k = Kernel::design(&KernelSpec { gap_m: 0.0, design: Design::Crop, ..spec(5, Design::Crop, sep, 520e-9) })
            .unwrap();
        for dy in -2..=2 {
            for dx in -2..=2 {
                let want = if dx == 0 && dy == 0 { 1.0 } else { 0.0 };
                assert!((k.tap(dx, dy) - want).norm() < 1e-12, "{dx} {dy} {}", k.tap(dx, dy));
            }
        }
    }
}

#[test]
fn crop_matches_the_study() {
    // docs/DESIGN.md section 3: trunc K = 5 at 520 nm has max|G| = 1.04 and a DC phase error of
    // -0.036 .. -0.038 rad.
    let r = Kernel::design(&spec(5, Design::Crop, false, 520e-9)).unwrap().report();
    assert!((r.max_gain - 1.04).abs() < 0.005, "{r:?}");
    assert!((-0.039..-0.035).contains(&r.dc_phase_error), "{r:?}");
}

#[test]
fn bounded_designs_keep_max_gain_at_most_one_after_quantisation() {
    for lambda in LAMBDAS {
        for design in [Design::CropBounded, Design::BandFit] {
            for sep in [false, true] {
                for k in SUPPORTED_K {
                    let r = Kernel::design(&spec(k, design, sep, lambda)).unwrap().report();
                    assert!(r.max_gain <= 1.0 + 1e-12, "{lambda} {design:?} {sep} {k}: {r:?}");
                    assert!(r.max_gain_q15 <= 1.0, "{lambda} {design:?} {sep} {k}: {r:?}");
                    assert!(r.energy_kept_band > 0.7 && r.energy_kept_band <= 1.0, "{r:?}");
                }
            }
        }
    }
}

#[test]
fn renormalisation_sets_in_band_energy_to_one() {
    let s = KernelSpec { renormalise: true, ..spec(9, Design::BandFit, true, 660e-9) };
    let r = Kernel::design(&s).unwrap().report();
    assert!((r.energy_kept_band - 1.0).abs() < 1e-3, "{r:?}");
    assert!(r.max_gain < 1.01, "{r:?}");
}

#[test]
fn merged_kernel_sums_the_gaps_and_needs_a_bound() {
    let optics = Optics::default();
    let s = spec(11, Design::BandFit, true, 0.0);
    let k = Kernel::merged(&optics, Colour::Green, 2, 6, &s).unwrap();
    let want: f64 = (3..=6).map(|i| optics.layer(i).unwrap().gap_before_m).sum();
    assert!((k.spec().gap_m - want).abs() < 1e-15);
    assert_eq!(k.spec().wavelength_m, optics.wavelength(Colour::Green));
    assert!(k.report().max_gain_q15 <= 1.0);
    let crop = KernelSpec { design: Design::Crop, ..s };
    assert_eq!(Kernel::merged(&optics, Colour::Green, 2, 6, &crop), Err(KernelError::UnboundedMerge));
    assert!(matches!(Kernel::merged(&optics, Colour::Red, 3, 3, &s), Err(KernelError::BadLayerRange { .. })));
    assert!(matches!(Kernel::merged(&optics, Colour::Red, 0, 999, &s), Err(KernelError::BadLayerRange { .. })));
}

#[test]
fn format_round_trips_and_rejects_every_corruption() {
    for sep in [false, true] {
        let k = Kernel::design(&spec(7, Design::BandFit, sep, 450e-9)).unwrap();
        let mut buf = [0u8; format::MAX_LEN];
        let n = k.write_bytes(&mut buf).unwrap();
        assert_eq!(n, k.encoded_len());
        let back = Kernel::from_bytes(&buf[..n]).unwrap();
        assert_eq!(back.spec(), k.spec());
        for dy in -3..=3 {
            for dx in -3..=3 {
                assert!((back.tap(dx, dy) - k.tap(dx, dy)).norm() < 1e-6);
            }
        }
        // Re-serialising the loaded kernel gives the same bytes.
        let mut again = [0u8; format::MAX_LEN];
        assert_eq!(back.write_bytes(&mut again).unwrap(), n);
        assert_eq!(buf[..n], again[..n]);
        for len in 0..n {
            assert!(Kernel::from_bytes(&buf[..len]).is_err());
        }
        let mut longer = [0u8; format::MAX_LEN + 1];
        longer[..n].copy_from_slice(&buf[..n]);
        assert!(matches!(Kernel::from_bytes(&longer[..n + 1]), Err(FormatError::TrailingBytes { .. })));
        for i in 0..n {
            for bit in 0..8 {
                let mut b = buf;
                b[i] ^= 1 << bit;
                assert!(Kernel::from_bytes(&b[..n]).is_err(), "byte {i} bit {bit}");
            }
        }
        assert!(matches!(k.write_bytes(&mut buf[..n - 1]), Err(FormatError::BufferTooSmall { .. })));
    }
}

#[test]
fn loader_checks_content_behind_a_valid_checksum() {
    let k = Kernel::design(&spec(3, Design::Crop, false, 520e-9)).unwrap();
    let mut buf = [0u8; format::MAX_LEN];
    let n = k.write_bytes(&mut buf).unwrap();
    let fix_crc = |b: &mut [u8]| {
        let c = format::crc32(&b[..n - 4]);
        b[n - 4..n].copy_from_slice(&c.to_le_bytes());
    };
    // An asymmetric tap (both f32 and Q1.15 changed consistently).
    let mut b = buf;
    b[format::HEADER_LEN..format::HEADER_LEN + 4].copy_from_slice(&0.25f32.to_le_bytes());
    let q = format::HEADER_LEN + 8 * 9;
    b[q..q + 2].copy_from_slice(&8192i16.to_le_bytes());
    fix_crc(&mut b);
    assert_eq!(Kernel::from_bytes(&b[..n]), Err(FormatError::BadTap(0)));
    // A NaN wavelength.
    let mut b = buf;
    b[20..28].copy_from_slice(&f64::NAN.to_le_bytes());
    fix_crc(&mut b);
    assert!(matches!(Kernel::from_bytes(&b[..n]), Err(FormatError::BadParameter(KernelError::BadWavelength(_)))));
    // A Q1.15 tap that disagrees with its f32 tap.
    let mut b = buf;
    b[q] ^= 1;
    fix_crc(&mut b);
    assert_eq!(Kernel::from_bytes(&b[..n]), Err(FormatError::TapMismatch(0)));
    assert_eq!(format::crc32(b"123456789"), 0xCBF4_3926);
}

proptest::proptest! {
    #[test]
    fn loader_never_panics(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..2100)) {
        let _ = Kernel::from_bytes(&bytes);
    }

    #[test]
    fn loader_never_panics_on_mutated_kernels(i in 0usize..1024, v in proptest::num::u8::ANY, cut in 0usize..1100) {
        let k = Kernel::design(&spec(9, Design::BandFit, false, 520e-9)).unwrap();
        let mut buf = [0u8; format::MAX_LEN];
        let n = k.write_bytes(&mut buf).unwrap();
        buf[i % n] = v;
        let _ = Kernel::from_bytes(&buf[..cut.min(n)]);
    }
}
