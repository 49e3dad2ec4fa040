//! C-RSD steps on arbitrary kernels, tile geometries and fields, through both arithmetics.
//!
//! Checks: no panic; wrong buffer lengths are typed errors; Q12 output and `StepStats::saturated` equal an
//! i64 recomputation (every saturated store really left the i16 range, every other store did not, scratch
//! stores included); F32 output is finite for finite input and within rounding of an f64 recomputation.
#![no_main]
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use num_complex::{Complex, Complex32, Complex64};
use rph_core::crsd::{CrsdArith, CrsdError, F32, Q12, Q12Sample, tile_lengths};
use rph_core::LengthError;
use rph_core::kernel::{Design, Kernel, KernelSpec, MAX_K};
use rph_fuzz::{flipped_q15, k_of, kernel_file};

#[derive(Arbitrary, Debug)]
enum Source {
    /// A designed kernel; parameters mapped into (and slightly past) the valid ranges.
    Design { k: u8, design: u8, separable: bool, renormalise: bool, band: u8, gap: u16, wavelength: u16, pitch: u8 },
    /// A designed kernel from raw parameters (mostly rejected: the error must be typed).
    Raw { k: u32, design: u8, separable: bool, band: f64, gap: f64, wavelength: f64, pitch: f64 },
    /// A loaded kernel with arbitrary symmetric taps in [-2, 2) (what a file may hold).
    Taps { k: u8, separable: bool, taps: Vec<(i16, i16)> },
}

#[derive(Arbitrary, Debug)]
struct Input {
    source: Source,
    width: u8,
    height: u8,
    field: Vec<(i16, i16)>,
    /// Scale of the F32 field: 2^(exp mod 41 - 20).
    exp: u8,
}

type Key = (u32, u8, bool, bool, u8, u16, u16, u8);

thread_local! {
    static CACHE: std::cell::RefCell<std::collections::HashMap<Key, Option<Kernel>>> = Default::default();
}

fn design_of(code: u8) -> Design {
    Design::ALL[code as usize % 3]
}

fn kernel_of(s: &Source) -> Option<Kernel> {
    match *s {
        Source::Design { k, design, separable, renormalise, band, gap, wavelength, pitch } => {
            let spec = KernelSpec {
                k: k_of(k),
                design: design_of(design),
                separable,
                band: (band as f64 + 1.0) / 250.0,
                renormalise,
                gap_m: gap as f64 / 65535.0 * 0.021,
                wavelength_m: 380e-9 + wavelength as f64 / 65535.0 * 400e-9,
                pitch_m: 2e-6 + pitch as f64 * 0.1e-6,
            };
            // Designs are slow under ASan (2-D K = 13: ~0.1-0.5 s); cache them by spec so that the fuzzer's
            // many mutations of the field and geometry do not redesign. A design is a pure function of its spec.
            let key = (spec.k, design, separable, renormalise, band, gap, wavelength, pitch);
            if let Some(k) = CACHE.with(|c| c.borrow().get(&key).copied()) {
                return k;
            }
            let kern = Kernel::design(&spec).ok();
            CACHE.with(|c| {
                let mut c = c.borrow_mut();
                if c.len() > 4096 {
                    c.clear();
                }
                c.insert(key, kern);
            });
            kern
        }
        Source::Raw { k, design, separable, band, gap, wavelength, pitch } => {
            let spec = KernelSpec {
                k,
                design: design_of(design),
                separable,
                band,
                renormalise: false,
                gap_m: gap,
                wavelength_m: wavelength,
                pitch_m: pitch,
            };
            if spec.validate().is_ok() {
                // Valid raw specs go through the mapped path's design anyway; skip the slow ones here.
                return None;
            }
            assert!(Kernel::design(&spec).is_err());
            None
        }
        Source::Taps { k, separable, ref taps } => {
            let bytes = kernel_file(k_of(k), separable, Design::BandFit, taps);
            Some(Kernel::from_bytes(&bytes).expect("a well-formed kernel file loads"))
        }
    }
}

/// Rounds a Q1.15 x Q4.12 sum to nearest and clamps it to i16; `true` if it had to clamp.
fn finish64(acc: i64) -> (i16, bool) {
    let v = (acc + (1 << 14)) >> 15;
    let c = v.clamp(i16::MIN as i64, i16::MAX as i64);
    (c as i16, c != v)
}

/// One output component pair from (tap, sample) pairs, in i64; `sat` counts saturated components.
fn mac64(pairs: impl Iterator<Item = ((i16, i16), Q12Sample)>, sat: &mut u32) -> Q12Sample {
    let (mut re, mut im) = (0i64, 0i64);
    for ((tr, ti), v) in pairs {
        let (tr, ti, vr, vi) = (tr as i64, ti as i64, v.re as i64, v.im as i64);
        re += tr * vr - ti * vi;
        im += tr * vi + ti * vr;
    }
    let (r, a) = finish64(re);
    let (i, b) = finish64(im);
    *sat += a as u32 + b as u32;
    Complex::new(r, i)
}

fn c32(t: (i16, i16)) -> Complex64 {
    Complex64::new(t.0 as f64, t.1 as f64)
}

fuzz_target!(|inp: Input| {
    let Some(kernel) = kernel_of(&inp.source) else { return };
    let k = kernel.k();
    let (w, h) = (inp.width as usize % 24 + 1, inp.height as usize % 24 + 1);
    let (iw, ih) = (w + k - 1, h + k - 1);
    let (n_in, n_scr, n_out) = tile_lengths(k, w, h).unwrap();
    assert_eq!((n_in, n_scr, n_out), (iw * ih, w * ih, w * h));
    let pick = |i: usize| inp.field.get(i % inp.field.len().max(1)).copied().unwrap_or((0, 0));
    let input: Vec<Q12Sample> = (0..n_in)
        .map(|i| {
            let (a, b) = pick(i);
            Complex::new(a, b)
        })
        .collect();

    // ---- Q12 ----
    let taps = Q12::prepare(&kernel);
    let (t2, t1) = flipped_q15(&kernel);
    for j in 0..k {
        for i in 0..k {
            let b = taps.tap_bits(i, j).unwrap();
            assert_eq!((b.re, b.im), t2[j][i], "prepared tap ({i}, {j})");
        }
    }
    assert_eq!(taps.tap_bits(k, 0), None);
    let mut out = vec![Complex::new(0i16, 0i16); n_out];
    // 2-D step (every kernel has 2-D taps).
    let stats = Q12::step(&taps, &input, &mut out, w, h).unwrap();
    let mut sat = 0;
    for y in 0..h {
        for x in 0..w {
            let pairs =
                (0..k).flat_map(|j| (0..k).map(move |i| (j, i))).map(|(j, i)| (t2[j][i], input[(y + j) * iw + x + i]));
            let want = mac64(pairs, &mut sat);
            assert_eq!(out[y * w + x], want, "2-D output ({x}, {y})");
        }
    }
    assert_eq!(stats.saturated, sat, "2-D saturation count");
    // Typed length errors.
    assert!(matches!(Q12::step(&taps, &input[1..], &mut out, w, h), Err(CrsdError::Length(LengthError { what: "input tile", .. }))));
    assert!(matches!(Q12::step(&taps, &input, &mut out[1..], w, h), Err(CrsdError::Length(LengthError { what: "output tile", .. }))));
    assert_eq!(Q12::step(&taps, &input, &mut out, usize::MAX, 2), Err(CrsdError::TooLarge));

    let mut scratch = vec![Complex::new(0i16, 0i16); n_scr];
    if kernel.is_separable() {
        let stats = Q12::step_separable(&taps, &input, &mut scratch, &mut out, w, h).unwrap();
        let mut sat = 0;
        let mut s64 = vec![Complex::new(0i16, 0i16); n_scr];
        for y in 0..ih {
            for x in 0..w {
                s64[y * w + x] = mac64((0..k).map(|i| (t1[i], input[y * iw + x + i])), &mut sat);
            }
        }
        assert_eq!(scratch, s64, "row pass");
        for y in 0..h {
            for x in 0..w {
                let want = mac64((0..k).map(|i| (t1[i], s64[(y + i) * w + x])), &mut sat);
                assert_eq!(out[y * w + x], want, "separable output ({x}, {y})");
            }
        }
        assert_eq!(stats.saturated, sat, "separable saturation count");
        assert!(matches!(
            Q12::step_separable(&taps, &input, &mut scratch[1..], &mut out, w, h),
            Err(CrsdError::Length(LengthError { what: "scratch", .. }))
        ));
    } else {
        assert_eq!(Q12::step_separable(&taps, &input, &mut scratch, &mut out, w, h), Err(CrsdError::NotSeparable));
    }

    // ---- F32 ----
    let scale = libm::ldexp(1.0, (inp.exp % 41) as i32 - 20) / 4096.0;
    let fin: Vec<Complex32> =
        input.iter().map(|v| Complex32::new((v.re as f64 * scale) as f32, (v.im as f64 * scale) as f32)).collect();
    let ft = F32::prepare(&kernel);
    let r = (k / 2) as i32;
    let tf2 = |i: usize, j: usize| {
        let v = kernel.tap(r - i as i32, r - j as i32);
        Complex64::new(v.re as f32 as f64, v.im as f32 as f64)
    };
    let c64 = |v: Complex32| Complex64::new(v.re as f64, v.im as f64);
    let mut fout = vec![Complex32::new(0.0, 0.0); n_out];
    F32::step(&ft, &fin, &mut fout, w, h).unwrap();
    for y in 0..h {
        for x in 0..w {
            let (mut acc, mut mag) = (Complex64::new(0.0, 0.0), 0.0);
            for j in 0..k {
                for i in 0..k {
                    let (t, v) = (tf2(i, j), c64(fin[(y + j) * iw + x + i]));
                    acc += t * v;
                    mag += t.norm() * v.norm();
                }
            }
            let got = fout[y * w + x];
            assert!(got.re.is_finite() && got.im.is_finite(), "F32 2-D output not finite");
            let err = (c64(got) - acc).norm();
            assert!(err <= 1e-5 * mag + 1e-30, "F32 2-D ({x}, {y}): {got} vs {acc} (mag {mag})");
        }
    }
    let _ = c32;
    if kernel.is_separable() {
        let mut fscr = vec![Complex32::new(0.0, 0.0); n_scr];
        F32::step_separable(&ft, &fin, &mut fscr, &mut fout, w, h).unwrap();
        let g = |i: usize| {
            let v = kernel.tap_1d(r - i as i32).unwrap();
            Complex64::new(v.re as f32 as f64, v.im as f32 as f64)
        };
        let gsum: f64 = (0..k).map(|i| g(i).norm()).sum();
        let vmax = fin.iter().map(|v| c64(*v).norm()).fold(0.0, f64::max);
        for y in 0..h {
            for x in 0..w {
                let mut acc = Complex64::new(0.0, 0.0);
                for j in 0..k {
                    for i in 0..k {
                        acc += g(j) * g(i) * c64(fin[(y + j) * iw + x + i]);
                    }
                }
                let got = fout[y * w + x];
                assert!(got.re.is_finite() && got.im.is_finite(), "F32 separable output not finite");
                let err = (c64(got) - acc).norm();
                assert!(err <= 1e-5 * gsum * gsum * vmax + 1e-30, "F32 separable ({x}, {y}): {got} vs {acc}");
            }
        }
    }
    let _ = MAX_K;
});
