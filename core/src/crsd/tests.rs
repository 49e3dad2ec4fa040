use crate::error::LengthError;
use std::vec;
use std::vec::Vec;

use num_complex::Complex64;

use super::*;
use crate::kernel::{Design, KernelSpec, design::idx};

fn spec(k: u32, design: Design, separable: bool, lambda: f64) -> KernelSpec {
    KernelSpec {
        k,
        design,
        separable,
        band: 0.8,
        renormalise: false,
        gap_m: 0.25e-3,
        wavelength_m: lambda,
        pitch_m: 10.8e-6,
    }
}

/// A symmetric kernel from its distinct taps (2-D), for analytic tests.
fn custom(k: u32, taps: &[(usize, usize, Complex64)]) -> Kernel {
    let mut d = [Complex64::new(0.0, 0.0); crate::kernel::MAX_DISTINCT];
    for &(p, q, v) in taps {
        d[idx(p, q)] = v;
    }
    Kernel::from_parts(KernelSpec { k, ..spec(k, Design::Crop, false, 520e-9) }, d, None)
}

/// Periodic input tile (halo r) of a periodic w x h field.
fn wrap<T: Copy>(f: &[T], w: usize, h: usize, r: usize) -> Vec<T> {
    let (iw, ih) = (w + 2 * r, h + 2 * r);
    let mut out = Vec::with_capacity(iw * ih);
    for y in 0..ih {
        for x in 0..iw {
            out.push(f[((y + h * 4 - r) % h) * w + (x + w * 4 - r) % w]);
        }
    }
    out
}

fn rng(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_add(crate::phase::GAMMA);
    (crate::phase::mix64(*seed) >> 11) as f64 / (1u64 << 53) as f64
}

fn random_phase(n: usize, amp: f64, seed: u64) -> Vec<Complex64> {
    let mut s = seed;
    (0..n).map(|_| Complex64::from_polar(amp * rng(&mut s), core::f64::consts::TAU * rng(&mut s))).collect()
}

#[test]
fn identity_kernel_reproduces_the_input() {
    let id = Kernel::design(&KernelSpec { gap_m: 0.0, ..spec(5, Design::Crop, false, 520e-9) }).unwrap();
    let (w, h) = (7, 5);
    let field = random_phase(w * h, 3.9, 1);
    // Q4.12: the centre tap is 32767 / 32768, exact for |raw| < 2^14 (|value| < 4).
    let q: Vec<Q12Sample> = field.iter().map(|v| Q12::from_c64(*v).0).collect();
    let mut out = vec![Q12Sample::default(); w * h];
    let st = Q12::step(&Q12::prepare(&id), &wrap(&q, w, h, 2), &mut out, w, h).unwrap();
    assert_eq!(st.saturated, 0);
    assert_eq!(out, q);
    let f: Vec<Complex32> = field.iter().map(|v| F32::from_c64(*v).0).collect();
    let mut out = vec![Complex32::default(); w * h];
    F32::step(&F32::prepare(&id), &wrap(&f, w, h, 2), &mut out, w, h).unwrap();
    for (a, b) in out.iter().zip(&f) {
        assert!((a - b).norm() < 1e-6);
    }
}

#[test]
fn shifted_delta_reproduces_the_taps() {
    let kern = Kernel::design(&spec(7, Design::BandFit, false, 660e-9)).unwrap();
    let (w, h, r) = (9, 8, 3usize);
    let (x0, y0) = (4i32, 3i32);
    let mut field = vec![Complex64::new(0.0, 0.0); w * h];
    field[y0 as usize * w + x0 as usize] = Complex64::new(1.0, 0.0);
    let f: Vec<Complex32> = field.iter().map(|v| F32::from_c64(*v).0).collect();
    let q: Vec<Q12Sample> = field.iter().map(|v| Q12::from_c64(*v).0).collect();
    let mut of = vec![Complex32::default(); w * h];
    let mut oq = vec![Q12Sample::default(); w * h];
    F32::step(&F32::prepare(&kern), &wrap(&f, w, h, r), &mut of, w, h).unwrap();
    Q12::step(&Q12::prepare(&kern), &wrap(&q, w, h, r), &mut oq, w, h).unwrap();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let t = kern.tap(x - x0, y - y0);
            let o = of[(y as usize) * w + x as usize];
            assert!((F32::to_c64(o) - t).norm() < 1e-7, "{x} {y}");
            // Q1.15 tap times 1.0 (4096 raw), rounded: round(tap_bits / 8) raw.
            let tb = Complex64::new(q15_bits(t.re) as f64, q15_bits(t.im) as f64);
            let want = Complex::new(libm::floor(tb.re / 8.0 + 0.5) as i16, libm::floor(tb.im / 8.0 + 0.5) as i16);
            assert_eq!(oq[(y as usize) * w + x as usize], want, "{x} {y}");
        }
    }
}

#[test]
fn steps_are_linear() {
    for sep in [false, true] {
        let kern = Kernel::design(&spec(9, Design::BandFit, sep, 450e-9)).unwrap();
        let t = F32::prepare(&kern);
        let (w, h, r) = (12, 10, 4);
        let a = random_phase(w * h, 1.0, 2);
        let b = random_phase(w * h, 1.0, 3);
        let run = |f: &[Complex64]| {
            let f: Vec<Complex32> = f.iter().map(|v| F32::from_c64(*v).0).collect();
            let mut out = vec![Complex32::default(); w * h];
            let mut scratch = vec![Complex32::default(); w * (h + 8)];
            if sep {
                F32::step_separable(&t, &wrap(&f, w, h, r), &mut scratch, &mut out, w, h).unwrap();
            } else {
                F32::step(&t, &wrap(&f, w, h, r), &mut out, w, h).unwrap();
            }
            out
        };
        let ab: Vec<Complex64> = a.iter().zip(&b).map(|(x, y)| 2.0 * x - 0.5 * y).collect();
        let (oa, ob, oab) = (run(&a), run(&b), run(&ab));
        for i in 0..w * h {
            let want = oa[i] * 2.0 - ob[i] * 0.5;
            assert!((oab[i] - want).norm() < 1e-5);
        }
    }
}

#[test]
fn separable_matches_two_d_with_the_same_taps() {
    let kern = Kernel::design(&spec(9, Design::BandFit, true, 520e-9)).unwrap();
    let (w, h, r) = (10, 9, 4);
    let f: Vec<Complex32> = random_phase(w * h, 2.0, 4).iter().map(|v| F32::from_c64(*v).0).collect();
    let t = F32::prepare(&kern);
    let (mut o1, mut o2) = (vec![Complex32::default(); w * h], vec![Complex32::default(); w * h]);
    let mut scratch = vec![Complex32::default(); w * (h + 8)];
    F32::step(&t, &wrap(&f, w, h, r), &mut o1, w, h).unwrap();
    F32::step_separable(&t, &wrap(&f, w, h, r), &mut scratch, &mut o2, w, h).unwrap();
    for (a, b) in o1.iter().zip(&o2) {
        assert!((a - b).norm() < 1e-5);
    }
}

#[test]
fn saturation_is_counted_on_a_field_of_7_99() {
    // Nine taps of 0.5: DC gain 4.5, L1 = 4.5 > 2, so the i64 accumulator is used.
    let taps: Vec<(usize, usize, Complex64)> =
        [(0, 0), (1, 0), (1, 1)].iter().map(|&(p, q)| (p, q, Complex64::new(0.5, 0.0))).collect();
    let kern = custom(3, &taps);
    let t = Q12::prepare(&kern);
    assert_eq!(t.uses_wide_accumulator(), (true, false));
    let (w, h) = (4, 3);
    let (v, s) = Q12::from_c64(Complex64::new(7.99, -7.99));
    assert!(!s);
    let input = vec![v; (w + 2) * (h + 2)];
    let mut out = vec![Q12Sample::default(); w * h];
    let st = Q12::step(&t, &input, &mut out, w, h).unwrap();
    assert_eq!(st.saturated as usize, 2 * w * h);
    assert!(out.iter().all(|o| *o == Complex::new(i16::MAX, i16::MIN)));
    // A single 0.5 tap does not saturate and takes the i32 path.
    let half = custom(3, &[(0, 0, Complex64::new(0.5, 0.0))]);
    let t = Q12::prepare(&half);
    assert_eq!(t.uses_wide_accumulator(), (false, false));
    let st = Q12::step(&t, &input, &mut out, w, h).unwrap();
    assert_eq!(st.saturated, 0);
    assert_eq!(q12_bits(8.0), (32767, true));
    assert_eq!(q12_bits(f64::NAN), (0, true));
}

#[test]
fn accumulator_choice_follows_the_l1_bound() {
    // Prints which designed kernels need the wide accumulator (2-D, separable) and checks the choice
    // against the bound computed here in f64.
    for k in crate::kernel::SUPPORTED_K {
        for d in Design::ALL {
            for sep in [false, true] {
                let kern = Kernel::design(&spec(k, d, sep, 660e-9)).unwrap();
                let t = Q12::prepare(&kern);
                let r = (k - 1) as i32 / 2;
                let l1 = |v: Complex64| (q15_bits(v.re) as f64).abs() + (q15_bits(v.im) as f64).abs();
                let l2: f64 =
                    (-r..=r).flat_map(|y| (-r..=r).map(move |x| (x, y))).map(|(x, y)| l1(kern.tap(x, y))).sum();
                assert_eq!(t.uses_wide_accumulator().0, l2 * 32768.0 + 16384.0 > i32::MAX as f64);
                if sep {
                    let l: f64 = (-r..=r).map(|x| l1(kern.tap_1d(x).unwrap())).sum();
                    assert_eq!(t.uses_wide_accumulator().1, l * 32768.0 + 16384.0 > i32::MAX as f64);
                }
                std::println!("K={k} {} sep={sep}: wide={:?}", d.name(), t.uses_wide_accumulator());
            }
        }
    }
}

#[test]
fn bad_buffers_are_refused() {
    let kern = Kernel::design(&spec(5, Design::BandFit, false, 520e-9)).unwrap();
    let t = Q12::prepare(&kern);
    let input = vec![Q12Sample::default(); 8 * 8];
    let mut out = vec![Q12Sample::default(); 16];
    assert!(Q12::step(&t, &input, &mut out, 4, 4).is_ok());
    assert!(matches!(
        Q12::step(&t, &input[1..], &mut out, 4, 4),
        Err(CrsdError::Length(LengthError { what: "input tile", .. }))
    ));
    assert!(matches!(
        Q12::step(&t, &input, &mut out[1..], 4, 4),
        Err(CrsdError::Length(LengthError { what: "output tile", .. }))
    ));
    let mut s = vec![Q12Sample::default(); 32];
    assert_eq!(Q12::step_separable(&t, &input, &mut s, &mut out, 4, 4), Err(CrsdError::NotSeparable));
    let sk = Kernel::design(&spec(5, Design::BandFit, true, 520e-9)).unwrap();
    let ts = Q12::prepare(&sk);
    assert!(matches!(
        Q12::step_separable(&ts, &input, &mut s[..31], &mut out, 4, 4),
        Err(CrsdError::Length(LengthError { what: "scratch", .. }))
    ));
    assert!(Q12::step_separable(&ts, &input, &mut s, &mut out, 4, 4).is_ok());
    assert_eq!(tile_lengths(5, usize::MAX, 1), Err(CrsdError::TooLarge));
}

/// The same step with floor rounding (what `fixed`'s multiply does), for the bias test.
fn step_floor(t: &TapsQ15, input: &[Q12Sample], out: &mut [Q12Sample], w: usize, h: usize) {
    let k = t.k();
    let iw = w + k - 1;
    for y in 0..h {
        for x in 0..w {
            let (mut re, mut im) = (0i64, 0i64);
            for j in 0..k {
                for i in 0..k {
                    let tp = t.tap_bits(i, j).unwrap_or_default();
                    let v = input[(y + j) * iw + x + i];
                    re += tp.re as i64 * v.re as i64 - tp.im as i64 * v.im as i64;
                    im += tp.re as i64 * v.im as i64 + tp.im as i64 * v.re as i64;
                }
            }
            out[y * w + x] = Complex::new((re >> 15) as i16, (im >> 15) as i16);
        }
    }
}

#[test]
fn round_to_nearest_has_no_bias_over_long_chains_and_floor_does() {
    // A centre tap of 1 - 2^-10: each step rounds every component once. Floor loses 0.5 LSB per step
    // on average, which settles at -0.5 / 2^-10 = -512 LSB; nearest stays unbiased.
    let c = 1.0 - 1.0 / 1024.0;
    let kern = custom(3, &[(0, 0, Complex64::new(c, 0.0))]);
    let t = Q12::prepare(&kern);
    let (w, h) = (16, 16);
    let start: Vec<Complex64> = random_phase(w * h, 3.0, 9);
    let mut near: Vec<Q12Sample> = start.iter().map(|v| Q12::from_c64(*v).0).collect();
    let mut floor = near.clone();
    let mut exact: Vec<Complex64> = near.iter().map(|v| Q12::to_c64(*v)).collect();
    let mut out = vec![Q12Sample::default(); w * h];
    for _ in 0..300 {
        Q12::step(&t, &wrap(&near, w, h, 1), &mut out, w, h).unwrap();
        near.copy_from_slice(&out);
        step_floor(&t, &wrap(&floor, w, h, 1), &mut out, w, h);
        floor.copy_from_slice(&out);
        exact.iter_mut().for_each(|v| *v *= c);
    }
    let mean_err = |f: &[Q12Sample]| {
        f.iter().zip(&exact).map(|(a, b)| (Q12::to_c64(*a) - b).re + (Q12::to_c64(*a) - b).im).sum::<f64>()
            / (2.0 * f.len() as f64)
            * 4096.0
    };
    let (en, ef) = (mean_err(&near), mean_err(&floor));
    assert!(en.abs() < 2.0, "nearest bias {en} LSB");
    assert!(ef < -100.0, "floor bias {ef} LSB");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 12, ..Default::default() })]
    #[test]
    fn bounded_kernels_never_increase_energy_over_1000_steps(
        ki in 0usize..6, bounded_fit in proptest::bool::ANY, sep in proptest::bool::ANY,
        li in 0usize..3, seed in 0u64..1000,
    ) {
        let k = crate::kernel::SUPPORTED_K[ki];
        let design = if bounded_fit { Design::BandFit } else { Design::CropBounded };
        let lambda = [450e-9, 520e-9, 660e-9][li];
        let kern = Kernel::design(&spec(k, design, sep, lambda)).unwrap().quantised();
        let t = F32::prepare(&kern);
        let (w, h, r) = (16, 16, (k as usize - 1) / 2);
        let mut f: Vec<Complex32> = random_phase(w * h, 1.0, seed).iter().map(|v| F32::from_c64(*v).0).collect();
        let mut out = vec![Complex32::default(); w * h];
        let mut scratch = vec![Complex32::default(); w * (h + k as usize - 1)];
        let energy = |f: &[Complex32]| f.iter().map(|v| v.norm_sqr() as f64).sum::<f64>();
        let mut e = energy(&f);
        for _ in 0..1000 {
            if sep {
                F32::step_separable(&t, &wrap(&f, w, h, r), &mut scratch, &mut out, w, h).unwrap();
            } else {
                F32::step(&t, &wrap(&f, w, h, r), &mut out, w, h).unwrap();
            }
            f.copy_from_slice(&out);
            let e2 = energy(&f);
            proptest::prop_assert!(e2 <= e * (1.0 + 1e-5), "{} -> {}", e, e2);
            e = e2;
        }
    }
}

/// Random Q1.15 taps whose L1 sum stays under `l1` (real units), with extreme components mixed in.
#[cfg(rph_x86_simd)]
fn random_taps(k: usize, l1: f64, seed: &mut u64) -> Vec<Complex<i16>> {
    let raw: Vec<(f64, f64)> = (0..k).map(|_| (rng(seed) * 2.0 - 1.0, rng(seed) * 2.0 - 1.0)).collect();
    let sum: f64 = raw.iter().map(|(a, b)| a.abs() + b.abs()).sum();
    let s = l1 / sum * 32768.0;
    let q = |v: f64| (v * s).clamp(-32767.0, 32767.0) as i16;
    raw.iter().map(|(a, b)| Complex::new(q(*a), q(*b))).collect()
}

#[cfg(rph_x86_simd)]
#[test]
#[allow(unsafe_code)]
fn simd_pass_is_bit_identical_to_the_scalar_pass() {
    // Random fields over the full i16 range (so that saturation happens), random taps up to the L1 bound
    // of the i32 path (L1 just under 2), every width 1..=35 and 64, 77, 130 (vector bodies of 4, 8, 16
    // and 4 x 16, scalar tails), row and column strides, SSE2 and (where the CPU has them) AVX2 and AVX-512 VNNI.
    let mut seed = 7u64;
    let mut saturated = 0u32;
    let best = Simd::detect().isa();
    let (avx2, avx512) = (best >= Isa::Avx2, best >= Isa::Avx512Vnni);
    for simd in Simd::available() {
        let (use_avx2, use_avx512) = (simd.isa() == Isa::Avx2, simd.isa() == Isa::Avx512Vnni);
        for k in [1usize, 3, 5, 9, 13] {
            for w in (1..=35usize).chain([64, 77, 130]) {
                let h = 3;
                let taps = random_taps(k, 1.999, &mut seed);
                assert!(!super::bound_is_wide(taps.iter()) && x86::taps_fit(&taps));
                for (in_row, step) in [(w + k - 1, 1), (w, w)] {
                    let n = (h - 1) * in_row + w + (k - 1) * step;
                    let big = rng(&mut seed) < 0.5;
                    let input: Vec<Q12Sample> = (0..n)
                        .map(|_| {
                            let c = |v: f64| {
                                if big { (v * 65535.0 - 32768.0) as i16 } else { (v * 8000.0 - 4000.0) as i16 }
                            };
                            Complex::new(c(rng(&mut seed)), c(rng(&mut seed)))
                        })
                        .collect();
                    let mut a = vec![Q12Sample::default(); w * h];
                    let mut b = vec![Q12Sample::default(); w * h];
                    let g = Pass { in_row, step, w, h };
                    let sa = x86::pass(simd, &taps, &input, g, &mut a);
                    let sb = pass_scalar_i32(&taps, &input, g, &mut b);
                    assert_eq!(a, b, "k {k} w {w} step {step} avx2 {use_avx2} avx512 {use_avx512}");
                    assert_eq!(sa, sb);
                    saturated += sa;
                }
            }
        }
    }
    std::println!("SIMD passes checked: SSE2, AVX2 {avx2}, AVX-512 VNNI {avx512}");
    assert!(saturated > 0, "the test must exercise saturation");
}

#[test]
fn integer_blend_is_within_one_step_of_the_f64_blend() {
    // Q12::blend (integer) against the trait's f64 default (one rounding of the exact f64 value) on random
    // samples, alphas, amplitudes, LAE scale/bias and table phasors: at most one Q4.12 step apart per
    // component (the bound derived in `blend_q12`), and rarely different at all.
    struct Exact;
    q12_variant!(Exact, step_separable: Q12::step_separable);
    let table = crate::phase::PhasorTable::new();
    let mut seed = 11u64;
    let (mut differ, mut n, mut sat_agree) = (0usize, 0usize, 0usize);
    let mut worst = 0.0f64;
    for i in 0..200_000 {
        let u = Complex::new((rng(&mut seed) * 65535.0 - 32768.0) as i16, (rng(&mut seed) * 65535.0 - 32768.0) as i16);
        let u = if i % 2 == 0 { Complex::new(u.re / 8, u.im / 8) } else { u };
        let a = if i % 5 == 0 { 1.0 } else { rng(&mut seed) as f32 };
        if a == 0.0 {
            continue;
        }
        let amp = (rng(&mut seed) * if i % 3 == 0 { 9.0 } else { 1.0 }) as f32;
        let lae = if i % 4 == 0 { Some((rng(&mut seed) as f32 * 2.0, rng(&mut seed) as f32 - 0.5)) } else { None };
        let p = table.phasor((rng(&mut seed) * 65536.0) as u16);
        let (q, qs) = Q12::blend(u, a, amp, lae, p);
        let (x, xs) = Exact::blend(u, a, amp, lae, p);
        let d = ((q.re as i32 - x.re as i32).abs()).max((q.im as i32 - x.im as i32).abs());
        assert!(d <= 1, "u {u:?} a {a} amp {amp} lae {lae:?}: {q:?} vs {x:?}");
        // Against the exact value (raw units, unsaturated samples): one rounding, so within 1/2 step plus
        // the f32 emission's 2^-7 of a step.
        if !xs {
            let (ea, es) = lae.map_or((amp as f64, 0.0), |(s, b)| (s as f64 * amp as f64 + b as f64, 0.0));
            let e = Complex64::new(p.re as f64, p.im as f64) * (ea + es);
            let exact = Q12::to_c64(u) * (1.0 - a as f64) + e * a as f64;
            let off = ((q.re as f64 - exact.re * 4096.0).abs()).max((q.im as f64 - exact.im * 4096.0).abs());
            worst = worst.max(off);
        }
        differ += (d > 0) as usize;
        sat_agree += (qs == xs) as usize;
        n += 1;
    }
    std::println!(
        "integer blend: {differ} of {n} samples one step off the f64 blend; saturation flags agree on {sat_agree}; \
         worst |q - exact| = {worst:.5} steps"
    );
    assert!(worst <= 0.5 + 1.0 / 128.0, "{worst}");
    // Flips need the exact value within 2^-7 of a step of a tie: expected well under 1 %.
    assert!(differ * 100 < n, "{differ} of {n}");
    assert!(sat_agree * 1000 >= n * 999);
    // Saturation is counted: a full-scale field plus a full emission.
    let (v, s) = Q12::blend(Complex::new(i16::MAX, i16::MIN), 0.5, 8.0, None, Complex32::new(1.0, -1.0));
    assert!(s && v == Complex::new(i16::MAX, i16::MIN));
    // Non-finite LAE output emits nothing.
    assert_eq!(
        Q12::blend(Complex::new(100, -100), 1.0, 1.0, Some((f32::INFINITY, 0.0)), Complex32::new(1.0, 0.0)).0,
        Complex::new(0, 0)
    );
}

/// The strip-mined separable step against the two whole-tile passes it replaces (scalar, same
/// accumulator), bit for bit, saturation counts included: heights around the strip size, K = 3, 9, 13,
/// full-range fields (so that the scratch and the output saturate), the i32 and the i64 accumulator,
/// and f32.
#[test]
fn strip_mined_step_is_bit_identical_to_whole_tile_passes() {
    let mut seed = 11u64;
    let mut saturated = 0u32;
    for k in [3usize, 9, 13] {
        let kern = Kernel::design(&spec(k as u32, Design::BandFit, true, 520e-9)).unwrap();
        let narrow = Q12::prepare(&kern);
        // The same kernel scaled up past the i32 bound: the i64 accumulator.
        let mut wide = narrow;
        for t in wide.taps1.iter_mut().take(k) {
            *t = Complex::new(t.re.saturating_mul(3), t.im.saturating_mul(3));
        }
        wide.wide1 = super::bound_is_wide(wide.taps1.iter().take(k));
        let ft = F32::prepare(&kern);
        for h in [1usize, 2, STRIP - 1, STRIP, STRIP + 1, 2 * STRIP + 5, 100] {
            let w = 37;
            let (iw, ih) = (w + k - 1, h + k - 1);
            let (rows, columns) = (Pass { in_row: iw, step: 1, w, h: ih }, Pass { in_row: w, step: w, w, h });
            let input: Vec<Q12Sample> = (0..iw * ih)
                .map(|_| {
                    Complex::new(
                        (rng(&mut seed) * 65535.0 - 32768.0) as i16,
                        (rng(&mut seed) * 65535.0 - 32768.0) as i16,
                    )
                })
                .collect();
            for t in [&narrow, &wide] {
                let taps = &t.taps1[..k];
                let mut scratch = vec![Q12Sample::default(); w * ih];
                let mut out = vec![Q12Sample::default(); w * h];
                let st = Q12::step_separable(t, &input, &mut scratch, &mut out, w, h).unwrap();
                let (mut s2, mut o2) = (vec![Q12Sample::default(); w * ih], vec![Q12Sample::default(); w * h]);
                let want = if t.wide1 {
                    pass_q::<i64>(taps, &input, rows, &mut s2) + pass_q::<i64>(taps, &s2, columns, &mut o2)
                } else {
                    pass_q::<i32>(taps, &input, rows, &mut s2) + pass_q::<i32>(taps, &s2, columns, &mut o2)
                };
                assert_eq!(out, o2, "k {k} h {h} wide {}", t.wide1);
                assert_eq!(st.saturated, want, "k {k} h {h} wide {}", t.wide1);
                saturated += want;
            }
            let fin: Vec<Complex32> = input.iter().map(|v| Complex32::new(v.re as f32, v.im as f32)).collect();
            let mut scratch = vec![Complex32::default(); w * ih];
            let mut out = vec![Complex32::default(); w * h];
            F32::step_separable(&ft, &fin, &mut scratch, &mut out, w, h).unwrap();
            let (mut s2, mut o2) = (vec![Complex32::default(); w * ih], vec![Complex32::default(); w * h]);
            pass_f(&ft.taps1[..k], &fin, rows, &mut s2);
            pass_f(&ft.taps1[..k], &s2, columns, &mut o2);
            assert_eq!(out, o2, "f32 k {k} h {h}");
        }
        assert!(wide.wide1 && !narrow.wide1, "k {k}: both accumulators must be exercised");
    }
    assert!(saturated > 0, "the test must exercise saturation");
}

/// A value for the compositing test: mostly ordinary, sometimes one of the cases the clamps and
/// conversions must get right (NaN, infinities, negatives, above one, subnormals, huge, exact 0 and 1).
fn nasty(seed: &mut u64, ordinary: f64) -> f32 {
    const SPECIAL: [f32; 14] = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -0.0,
        0.0,
        1.0,
        -0.5,
        1.5,
        1e-40,
        1e-20,
        3.0e38,
        -3.0e38,
        1.0e9,
        8.0,
    ];
    if rng(seed) < 0.15 {
        SPECIAL[(rng(seed) * SPECIAL.len() as f64) as usize % SPECIAL.len()]
    } else {
        (rng(seed) * ordinary) as f32
    }
}

#[test]
#[allow(unsafe_code)]
fn composite_row_is_bit_identical_to_the_scalar_blend() {
    // The Q4.12 row (blocks in wide lanes) against the scalar loop over `Q12::blend_q12`, on random rows:
    // field samples over the full i16 range, alphas and amplitudes with NaN / infinities / negatives /
    // values above 1 / subnormals / huge values, LAE present and absent, transparent stretches longer than
    // a block, widths around the block size, and every vector body the CPU has. Equal bits and equal
    // saturation counts are required; the test also checks that saturation and skipped blocks happen.
    use super::composite::{BLOCK, RowSource, scalar_q12};
    let table = crate::phase::PhasorTable::new();
    let mut seed = 23u64;
    let (mut saturated, mut pixels, mut skipped_blocks) = (0u64, 0u64, 0u64);
    // Every instruction set this CPU has, each a value the taps carry: nothing global is switched.
    for simd in Simd::available() {
        let (use_avx2, use_avx512) = (simd.isa() == Isa::Avx2, simd.isa() == Isa::Avx512Vnni);
        for w in (1..=70usize).chain([95, 96, 97, 200, 1280]) {
            for trial in 0..6 {
                let big = trial % 2 == 0;
                let u: Vec<Q12Sample> = (0..w)
                    .map(|_| {
                        let c =
                            |v: f64| if big { (v * 65535.0 - 32768.0) as i16 } else { (v * 8000.0 - 4000.0) as i16 };
                        Complex::new(c(rng(&mut seed)), c(rng(&mut seed)))
                    })
                    .collect();
                // Alphas: a transparent stretch of 0..2 blocks, then a mix.
                let gap = (rng(&mut seed) * 2.5 * BLOCK as f64) as usize;
                let alpha: Vec<f32> = (0..w)
                    .map(|x| {
                        if x < gap {
                            if x % 7 == 0 { -1.0 } else { 0.0 }
                        } else if rng(&mut seed) < 0.2 {
                            1.0
                        } else {
                            nasty(&mut seed, 1.2) - 0.1
                        }
                    })
                    .collect();
                let amp: Vec<f32> = (0..w).map(|_| nasty(&mut seed, if big { 12.0 } else { 1.5 })).collect();
                let s: Vec<f32> = (0..w).map(|_| nasty(&mut seed, 2.0)).collect();
                let b: Vec<f32> = (0..w).map(|_| nasty(&mut seed, 1.0) - 0.5).collect();
                let key = (rng(&mut seed) * u64::MAX as f64) as u64;
                let y = (rng(&mut seed) * 5000.0) as u32;
                for lae in [None, Some((&s[..], &b[..]))] {
                    let row = RowSource { amplitude: &amp, alpha: &alpha, lae };
                    let (mut fast, mut slow) = (u.clone(), u.clone());
                    let sf = super::composite_row_q12(&mut fast, row, key, y, &table, simd);
                    let ss = scalar_q12(&mut slow, row, key, y, &table);
                    for x in 0..w {
                        assert_eq!(
                            fast[x],
                            slow[x],
                            "w {w} x {x} u {:?} alpha {} amp {} lae {:?} avx2 {use_avx2} avx512 {use_avx512}",
                            u[x],
                            alpha[x],
                            amp[x],
                            lae.map(|(s, b)| (s[x], b[x]))
                        );
                    }
                    assert_eq!(sf, ss, "saturation count, w {w}");
                    // The trait method is the row.
                    let mut via = u.clone();
                    assert_eq!(Q12::composite_row(&mut via, row, key, y, &table, simd), ss);
                    assert_eq!(via, slow);
                    saturated += ss as u64;
                    pixels += w as u64;
                    skipped_blocks += (gap / BLOCK) as u64;
                }
            }
        }
    }
    std::println!("composite rows: {pixels} pixels, {saturated} saturated, {skipped_blocks} transparent blocks");
    assert!(saturated > 100, "the test must exercise saturation");
    assert!(skipped_blocks > 100, "the test must exercise transparent blocks");
}

#[test]
fn composite_row_handles_short_slices_and_f32() {
    // Slices shorter than the field row: only the pixels every slice holds are composited (no panic), for
    // the Q4.12 row and the f32 default alike; the f32 default equals its own per-pixel blend.
    use super::composite::RowSource;
    let table = crate::phase::PhasorTable::new();
    let alpha = [1.0f32, 0.5, 0.0, 1.0];
    let amp = [1.0f32, 2.0, 3.0];
    let row = RowSource { amplitude: &amp, alpha: &alpha, lae: None };
    let mut q = vec![Complex::new(100i16, -100i16); 5];
    Q12::composite_row(&mut q, row, 9, 3, &table, Simd::BASE);
    assert_eq!(q[3], Complex::new(100, -100));
    assert_eq!(q[4], Complex::new(100, -100));
    assert_eq!(q[2], Complex::new(100, -100));
    let p0 = table.phasor(crate::phase::RandomPhase::index_in(9, 0, 3));
    assert_eq!(q[0], Q12::blend(Complex::new(100, -100), 1.0, 1.0, None, p0).0);
    let mut f = vec![Complex32::new(0.25, -0.25); 5];
    F32::composite_row(&mut f, row, 9, 3, &table, Simd::BASE);
    let p1 = table.phasor(crate::phase::RandomPhase::index_in(9, 1, 3));
    assert_eq!(f[1], F32::blend(Complex32::new(0.25, -0.25), 0.5, 2.0, None, p1).0);
    assert_eq!(f[2], Complex32::new(0.25, -0.25));
    assert_eq!(f[3], Complex32::new(0.25, -0.25));
}

/// The separable step written into its own tile against the step into a buffer plus the copy it
/// replaces, bit for bit, saturation counts included: K = 3, 5, 9, 13, heights around the strip size,
/// widths with and without vector tails, full-range fields (the scratch and the output saturate), both
/// accumulators, every SIMD pass the CPU has, and f32; the tile outside the written window must be
/// untouched. Even K has no in-place step (`None`).
#[test]
#[allow(unsafe_code)]
fn in_place_step_equals_the_step_and_the_copy() {
    let mut seed = 31u64;
    let mut saturated = 0u32;
    // Every instruction set this CPU has, each a value the taps carry: nothing global is switched.
    for simd in Simd::available() {
        let (use_avx2, use_avx512) = (simd.isa() == Isa::Avx2, simd.isa() == Isa::Avx512Vnni);
        for k in [3usize, 5, 9, 13] {
            let kern = Kernel::design(&spec(k as u32, Design::BandFit, true, 520e-9)).unwrap();
            let narrow = Q12::prepare(&kern).with_simd(simd);
            let mut wide = narrow;
            for t in wide.taps1.iter_mut().take(k) {
                *t = Complex::new(t.re.saturating_mul(3), t.im.saturating_mul(3));
            }
            wide.wide1 = super::bound_is_wide(wide.taps1.iter().take(k));
            let ft = F32::prepare(&kern);
            let r = k / 2;
            for (w, h) in
                [(37usize, 1usize), (37, STRIP - 1), (64, STRIP), (77, STRIP + 1), (16, 2 * STRIP + 5), (130, 3)]
            {
                let (iw, ih) = (w + k - 1, h + k - 1);
                let tile: Vec<Q12Sample> = (0..iw * ih)
                    .map(|_| {
                        let c = |v: f64| (v * 65535.0 - 32768.0) as i16;
                        Complex::new(c(rng(&mut seed)), c(rng(&mut seed)))
                    })
                    .collect();
                for t in [&narrow, &wide] {
                    let mut scratch = vec![Q12Sample::default(); w * ih];
                    let mut out = vec![Q12Sample::default(); w * h];
                    let want = Q12::step_separable(t, &tile, &mut scratch, &mut out, w, h).unwrap();
                    let mut expect = tile.clone();
                    for y in 0..h {
                        expect[(y + r) * iw + r..(y + r) * iw + r + w].copy_from_slice(&out[y * w..(y + 1) * w]);
                    }
                    let mut got = tile.clone();
                    let mut scratch = vec![Q12Sample::default(); w * ih];
                    let st = Q12::step_separable_in_place(t, &mut got, &mut scratch, w, h).unwrap().unwrap();
                    assert_eq!(got, expect, "k {k} w {w} h {h} wide {} avx2 {use_avx2} avx512 {use_avx512}", t.wide1);
                    assert_eq!(st, want, "k {k} w {w} h {h}");
                    saturated += st.saturated;
                }
                let tf: Vec<Complex32> = tile.iter().map(|v| Complex32::new(v.re as f32, v.im as f32)).collect();
                let mut scratch = vec![Complex32::default(); w * ih];
                let mut out = vec![Complex32::default(); w * h];
                F32::step_separable(&ft, &tf, &mut scratch, &mut out, w, h).unwrap();
                let mut expect = tf.clone();
                for y in 0..h {
                    expect[(y + r) * iw + r..(y + r) * iw + r + w].copy_from_slice(&out[y * w..(y + 1) * w]);
                }
                let mut got = tf.clone();
                F32::step_separable_in_place(&ft, &mut got, &mut scratch, w, h).unwrap().unwrap();
                assert_eq!(got, expect, "f32 k {k} w {w} h {h}");
            }
        }
    }
    assert!(saturated > 0, "the test must exercise saturation");
    // Bad buffers are refused, not indexed past.
    let kern = Kernel::design(&spec(9, Design::BandFit, true, 520e-9)).unwrap();
    let t = Q12::prepare(&kern);
    let mut tile = vec![Q12Sample::default(); 10];
    let mut scratch = vec![Q12Sample::default(); 1000];
    assert!(matches!(
        Q12::step_separable_in_place(&t, &mut tile, &mut scratch, 4, 4),
        Some(Err(CrsdError::Length(LengthError { what: "input tile", .. })))
    ));
    let mut even = t;
    even.k = 4;
    assert!(Q12::step_separable_in_place(&even, &mut tile, &mut scratch, 4, 4).is_none());
}
