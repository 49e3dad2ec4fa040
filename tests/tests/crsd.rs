//! C-RSD kernels and steps of rph-core against the host's float64 reference optics.

#[path = "../examples/crsd_util/mod.rs"]
mod util;

use rph_core::crsd::{CrsdArith, Q12};
use rph_core::kernel::{Design, Kernel, KernelSpec};
use rph_host::grid::Plane;
use rph_host::reference::{Propagation, fftfreq, transfer_function};
use rph_host::rng::SplitMix64;
use util::*;

/// The gap and pitch of the shared optics; band and renormalisation as [`KernelSpec::recommended`] has them.
fn spec(k: u32, design: Design, separable: bool, lambda: f64) -> KernelSpec {
    KernelSpec { k, design, separable, ..KernelSpec::recommended(GAP, lambda, PITCH) }
}

/// In-band relative L2 error of the kernel's frequency response against the host's transfer function.
fn response_error(kernel: &Kernel, n: usize) -> f64 {
    let s = kernel.spec();
    let h =
        transfer_function(n, n, &Propagation { pitch: s.pitch_m, wavelength: s.wavelength_m, z: s.gap_m, taper: 0.0 })
            .unwrap();
    let f = fftfreq(n, s.pitch_m);
    let (mut num, mut den) = (0.0, 0.0);
    for y in 0..n {
        for x in 0..n {
            let (ux, uy) = (2.0 * f[x] * s.pitch_m, 2.0 * f[y] * s.pitch_m);
            if ux.abs() <= s.band + 1e-12 && uy.abs() <= s.band + 1e-12 {
                num += (kernel.response(ux, uy) - h[(x, y)]).norm_sqr();
                den += h[(x, y)].norm_sqr();
            }
        }
    }
    (num / den).sqrt()
}

#[test]
fn frequency_response_follows_the_host_transfer_function_in_band() {
    // Tolerances: the measured in-band errors (printed; docs/ACCURACY.md) with margin; they pin the
    // designs' order: band fits beat crops in band, and the error falls with K.
    for lambda in LAMBDAS {
        for sep in [false, true] {
            for (design, k, tol) in [
                (Design::Crop, 5, 0.08),
                (Design::Crop, 9, 0.03),
                (Design::CropBounded, 9, 0.06),
                (Design::BandFit, 5, 0.05),
                (Design::BandFit, 9, 0.02),
                (Design::BandFit, 13, 0.015),
            ] {
                let kern = Kernel::design(&spec(k, design, sep, lambda)).unwrap();
                let e = response_error(&kern, 64);
                println!("{lambda:e} {} K={k} sep={sep}: in-band rel error {e:.4}", design.name());
                assert!(e < tol, "{lambda:e} {design:?} K={k} sep={sep}: {e}");
            }
        }
    }
}

#[test]
fn fixed_point_matches_f64_with_the_same_kernel_over_20_steps_and_21_layers() {
    // Target (docs/DESIGN.md section 4): relative L2 <= 2e-3 on the 21-layer composite front field. The f64
    // reference uses the same Q1.15 taps, so what is measured is the Q4.12 rounding per step (per pass
    // for the separable form), the source quantisation, and saturation.
    let (w, h) = (48, 48);
    for lambda in LAMBDAS {
        for kernel_spec in [spec(9, Design::BandFit, true, lambda), spec(5, Design::BandFit, false, lambda)] {
            let kern = Kernel::design(&kernel_spec).unwrap().quantised();
            let u0 = random_phase(w, h, 11);
            let (fq, sat) = q12_chain(&kern, &u0, 20);
            let u0q = from_samples::<Q12>(&to_samples::<Q12>(&u0), w, h);
            let chain_err = rel_l2(&fq, &kernel_chain(&kern, &u0q, 20));
            // 21-layer occlusion composite, ~50 % coverage per layer, random-phase sources.
            let taps = Q12::prepare(&kern);
            let mut rng = SplitMix64::new(5);
            let mut uq = to_samples::<Q12>(&random_phase(w, h, 100));
            let mut uf = from_samples::<Q12>(&uq, w, h);
            let mut sat_c = 0;
            for l in 1..21u64 {
                sat_c += core_step::<Q12>(&taps, &kern, &mut uq, w, h);
                uf = conv_f64(&kern, &uf);
                let src = random_phase(w, h, 100 + l);
                let alpha = Plane::from_fn(w, h, |_, _| if rng.chance(0.5) { rng.range(0.2, 1.0) } else { 0.0 });
                let mut q = from_samples::<Q12>(&uq, w, h);
                for y in 0..h {
                    for x in 0..w {
                        let a = alpha[(x, y)];
                        q[(x, y)] = q[(x, y)] * (1.0 - a) + src[(x, y)] * a;
                        uf[(x, y)] = uf[(x, y)] * (1.0 - a) + src[(x, y)] * a;
                    }
                }
                uq = to_samples::<Q12>(&q);
            }
            let comp_err = rel_l2(&from_samples::<Q12>(&uq, w, h), &uf);
            println!(
                "{lambda:e} K={} sep={}: 20-step chain {chain_err:.2e} (sat {sat}), 21-layer composite {comp_err:.2e} (sat {sat_c})",
                kern.k(),
                kern.is_separable()
            );
            assert!(comp_err <= 2e-3, "{comp_err}");
            assert!(chain_err <= 2e-3, "{chain_err}");
            assert_eq!(sat + sat_c, 0);
        }
    }
}

#[test]
fn f32_path_matches_f64_with_the_same_kernel() {
    // The f64 reference applies exactly the f32 taps (a kernel loaded from its file holds them); 20
    // chained steps; tolerance 1e-5 relative L2 (f32 rounding ~6e-8 per operation, K^2 terms, 20 steps).
    let (w, h) = (32, 32);
    for sep in [false, true] {
        let kern = Kernel::design(&spec(13, Design::BandFit, sep, 520e-9)).unwrap();
        let mut buf = vec![0u8; kern.encoded_len()];
        kern.write_bytes(&mut buf).unwrap();
        let kern = Kernel::from_bytes(&buf).unwrap();
        let u0 = random_phase(w, h, 3);
        let u0 = from_samples::<rph_core::crsd::F32>(&to_samples::<rph_core::crsd::F32>(&u0), w, h);
        let e = rel_l2(&f32_chain(&kern, &u0, 20), &kernel_chain(&kern, &u0, 20));
        println!("f32 vs f64, K=13 sep={sep}: {e:.2e}");
        assert!(e <= 1e-5, "{e}");
    }
}

#[test]
fn band_fit_beats_crop_against_exact_asm_in_band_over_20_steps() {
    // The study's headline (T2): sep band fit K = 9 is 4-8 % in band over 20 steps; crop K = 9 20-32 %.
    let u0 = random_phase(64, 64, 21);
    let exact = asm_chain(&u0, 520e-9, GAP, 20);
    let fit = Kernel::design(&spec(9, Design::BandFit, true, 520e-9)).unwrap();
    let crop = Kernel::design(&spec(9, Design::Crop, true, 520e-9)).unwrap();
    let e_fit = rel_l2_band(&kernel_chain(&fit, &u0, 20), &exact, 0.8);
    let e_crop = rel_l2_band(&kernel_chain(&crop, &u0, 20), &exact, 0.8);
    println!("in-band 20 steps: band fit {e_fit:.3}, crop {e_crop:.3}");
    assert!(e_fit < 0.1, "{e_fit}");
    assert!(e_crop > 2.0 * e_fit, "{e_crop} vs {e_fit}");
}
