extern crate std;
use std::vec;
use std::vec::Vec;

use core::f64::consts::TAU;

use num_complex::Complex32;

use super::*;
use crate::optics::{Colour, Optics, OpticsParams};

fn optics(width: u32, height: u32) -> Optics {
    OpticsParams { width, height, ..OpticsParams::default() }.validate().unwrap()
}

fn random_phase_field(n: usize, seed: u64) -> Vec<Complex32> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let p = (s >> 40) as f64 / (1u64 << 24) as f64 * TAU;
            Complex32::new(libm::cos(p) as f32, libm::sin(p) as f32)
        })
        .collect()
}

fn rel_l2(a: &[Complex32], b: &[Complex32]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x - *y).norm_sqr() as f64).sum();
    let den: f64 = b.iter().map(|y| y.norm_sqr() as f64).sum();
    libm::sqrt(num / den)
}

#[test]
fn fft_sizes_and_round_trip_against_a_naive_dft() {
    assert_eq!(FftSize::new(1024), Ok(FftSize::N1024));
    assert_eq!(FftSize::new(1000), Err(LongHopError::UnsupportedFftSize(1000)));
    assert_eq!(FftSize::at_least(1000), Ok(FftSize::N1024));
    assert_eq!(FftSize::at_least(5000), Err(LongHopError::UnsupportedFftSize(5000)));
    for size in FftSize::ALL {
        let n = size.points();
        let x = random_phase_field(n, n as u64);
        let mut y = x.clone();
        size.forward(&mut y).unwrap();
        if n <= 256 {
            for k in [0, 1, n / 3, n - 1] {
                let mut acc = (0.0f64, 0.0f64);
                for (j, v) in x.iter().enumerate() {
                    let (s, c) = libm::sincos(-TAU * (j * k % n) as f64 / n as f64);
                    acc.0 += v.re as f64 * c - v.im as f64 * s;
                    acc.1 += v.re as f64 * s + v.im as f64 * c;
                }
                assert!(
                    (y[k].re as f64 - acc.0).abs() < 1e-4 * n as f64
                        && (y[k].im as f64 - acc.1).abs() < 1e-4 * n as f64
                );
            }
        }
        size.inverse(&mut y).unwrap();
        assert!(rel_l2(&y, &x) < 1e-6, "{n}");
        assert!(size.forward(&mut y[1..]).is_err());
    }
}

#[test]
fn transfer_function_matches_the_naive_formula_and_is_odd_in_z() {
    let (p, l, z) = (10.8e-6, 520e-9, 1e-3);
    let h = Transfer::new(8, 6, Propagation { pitch: p, wavelength: l, z, taper: 0.0 }).unwrap();
    let hm = Transfer::new(8, 6, Propagation { pitch: p, wavelength: l, z: -z, taper: 0.0 }).unwrap();
    for y in 0..6 {
        for x in 0..8 {
            let fx = if x < 4 { x as f64 } else { x as f64 - 8.0 } / (8.0 * p);
            let fy = if y < 3 { y as f64 } else { y as f64 - 6.0 } / (6.0 * p);
            let naive = TAU * z / l * libm::sqrt(1.0 - (l * fx) * (l * fx) - (l * fy) * (l * fy));
            let v = h.value(x, y);
            assert!((v.re as f64 - libm::cos(naive)).abs() < 1e-6 && (v.im as f64 - libm::sin(naive)).abs() < 1e-6);
            assert!((v * hm.value(x, y) - 1.0).norm() < 1e-6);
        }
    }
    assert_eq!(h.value(8, 0), Complex32::new(0.0, 0.0));
    assert!(Transfer::new(8, 8, Propagation { pitch: p, wavelength: l, z: f64::NAN, taper: 0.0 }).is_err());
    assert!(Transfer::new(8, 8, Propagation { pitch: p, wavelength: l, z, taper: 1.5 }).is_err());
    // The taper zeroes the Nyquist bin and keeps DC.
    let t = Transfer::new(16, 16, Propagation { pitch: p, wavelength: l, z, taper: 0.1 }).unwrap();
    assert_eq!(t.value(8, 0), Complex32::new(0.0, 0.0));
    assert!((t.value(0, 0).norm() - 1.0).abs() < 1e-6);
    let mut table = vec![Complex32::new(0.0, 0.0); 256];
    t.fill(&mut table).unwrap();
    assert_eq!(table[17], t.value(1, 1));
    assert!(t.fill(&mut table[1..]).is_err());
}

#[test]
fn zero_distance_without_taper_is_the_identity() {
    let o = optics(40, 24);
    let hop = FullFrame::with_distance(&o, Colour::Green, 0.0, 0.0).unwrap();
    assert_eq!((hop.pad(), hop.grid()), (0, (64, 32)));
    let x = random_phase_field(40 * 24, 3);
    let mut out = vec![Complex32::new(0.0, 0.0); x.len()];
    let mut work = vec![Complex32::new(0.0, 0.0); hop.work_len()];
    let mut col = vec![Complex32::new(0.0, 0.0); hop.column_len()];
    hop.run(&hop.microfft().unwrap(), &x, &mut out, HopWork::new(&mut work, &mut col)).unwrap();
    assert!(rel_l2(&out, &x) < 1e-6);
    assert!(hop.run(&hop.microfft().unwrap(), &x[1..], &mut out, HopWork::new(&mut work, &mut col)).is_err());
    assert!(hop.run(&hop.microfft().unwrap(), &x, &mut out, HopWork::new(&mut work[1..], &mut col)).is_err());
    assert!(hop.run(&hop.microfft().unwrap(), &x, &mut out, HopWork::new(&mut work, &mut col[1..])).is_err());
}

#[test]
fn tiled_matches_full_frame_within_the_tolerance() {
    // 96 x 64 at 5 mm: spread 15 px (red), halo 15 + 24 = 39 px, 128 tiles -> 50 px blocks, 2 x 2 tiles.
    let o = optics(96, 64);
    let z = -5e-3;
    let x = random_phase_field(96 * 64, 11);
    for colour in Colour::ALL {
        let full = FullFrame::with_distance(&o, colour, z, 0.1).unwrap();
        let mut want = vec![Complex32::new(0.0, 0.0); x.len()];
        let mut work = vec![Complex32::new(0.0, 0.0); full.work_len()];
        let mut col = vec![Complex32::new(0.0, 0.0); full.column_len()];
        full.run(&full.microfft().unwrap(), &x, &mut want, HopWork::new(&mut work, &mut col)).unwrap();

        let tiled = Tiled::with_distance(&o, colour, z, 0.1, 1e-3, FftSize::N128).unwrap();
        assert_eq!(tiled.halo(), libm::ceil(o.spread_px(colour, z)) as usize + 24);
        let mut got = vec![Complex32::new(0.0, 0.0); x.len()];
        let mut buf = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        let mut col = vec![Complex32::new(0.0, 0.0); tiled.tile()];
        let mut table = vec![Complex32::new(0.0, 0.0); tiled.tile_len()];
        tiled.transfer().fill(&mut table).unwrap();
        tiled.run(&x, &mut got, HopWork::new(&mut buf, &mut col).with_table(Some(&table))).unwrap();
        let e = rel_l2(&got, &want);
        assert!(e < 1e-3, "{colour:?}: {e}");
        // On-the-fly H gives the same bits as the table.
        let mut again = vec![Complex32::new(0.0, 0.0); x.len()];
        tiled.run(&x, &mut again, HopWork::new(&mut buf, &mut col)).unwrap();
        assert_eq!(again, got);
    }
}

#[test]
fn halo_rule_and_refusals() {
    assert_eq!(halo_margin_px(0.1, 1e-3), Ok(24));
    assert_eq!(halo_margin_px(0.1, 1e-4), Ok(64));
    assert_eq!(halo_margin_px(0.05, 1e-3), Ok(48));
    assert_eq!(halo_margin_px(0.0, 1e-3), Err(LongHopError::NoPracticalHalo));
    assert_eq!(halo_margin_px(0.1, 1e-5), Err(LongHopError::Tolerance(1e-5)));
    assert!(halo_margin_px(f64::NAN, 1e-3).is_err());
    let o = Optics::default();
    // The paper's display at 100 mm, 10 % taper, 1e-3: 217/247/308 px halos, at least the measured
    // 208/238/298 (docs/DESIGN.md section 3).
    let halos: Vec<usize> = [Colour::Blue, Colour::Green, Colour::Red]
        .iter()
        .map(|&c| Tiled::new(&o, c, 0.1, 1e-3, FftSize::N1024).unwrap().halo())
        .collect();
    assert_eq!(halos, [217, 247, 308]);
    let red = Tiled::new(&o, Colour::Red, 0.1, 1e-3, FftSize::N1024).unwrap();
    assert_eq!((red.block(), red.tiles()), (408, (4, 2)));
    assert!(matches!(Tiled::new(&o, Colour::Red, 0.1, 1e-3, FftSize::N512), Err(LongHopError::TileTooSmall { .. })));
    assert!(Tiled::new(&o, Colour::Red, 0.0, 1e-3, FftSize::N1024).is_err());
    // Full frame at 1280 x 800, 100 mm: 2048 x 2048 for every colour.
    // Padding: the spread plus the 1e-4 taper margin (64 px at 10 %).
    for c in Colour::ALL {
        let hop = FullFrame::new(&o, c, 0.1).unwrap();
        assert_eq!((hop.pad(), hop.grid()), (o.long_hop_padding_px(c) as usize + 64, (2048, 2048)));
    }
    assert!(FullFrame::with_distance(&o, Colour::Red, f64::INFINITY, 0.1).is_err());
}

#[test]
fn transfer_table_is_value_everywhere_on_even_and_odd_grids() {
    // The table mirrors one quadrant; it must equal the per-bin evaluation bit for bit.
    for (w, h, taper) in [(8, 6, 0.0), (9, 7, 0.2), (16, 5, 0.1), (1, 1, 0.0), (2, 3, 0.0)] {
        let t = Transfer::new(w, h, Propagation { pitch: 10.8e-6, wavelength: 450e-9, z: -2e-3, taper }).unwrap();
        let mut table = vec![Complex32::new(9.0, 9.0); w * h];
        t.fill(&mut table).unwrap();
        for y in 0..h {
            for x in 0..w {
                assert_eq!(table[y * w + x], t.value(x, y), "{w}x{h} ({x}, {y})");
            }
        }
    }
}

#[test]
fn full_frame_on_a_five_smooth_grid_matches_the_power_of_two_grid() {
    // The same hop on the minimal grid rounded up to 5-smooth sides (here through the default one-column
    // trait path on a naive DFT) and on microfft's power-of-two grid: both are the padded linear
    // convolution; they differ by the grid's frequency sampling and its Matsushima band limit (which
    // depends on the grid side), measured 1.6e-5 here on grids of W + 2 pad, and by the taper's tail
    // beyond `pad`, which the minimal grid of W + pad wraps back into the window: the margin bounds that
    // tail by 1e-4 ([`halo_margin_px`]), once along x and once along y, so the bound is 2e-4 + 0.5e-4
    // (measured 1.8e-4), a quarter of the long hop's 1e-3 budget against f64 (tests/tests/longhop.rs
    // checks each grid against the f64 reference itself).
    struct Dft(usize);
    impl Fft for Dft {
        fn len(&self) -> usize {
            self.0
        }
        fn forward(&self, d: &mut [Complex32]) -> Result<(), LongHopError> {
            dft(d, -1.0);
            Ok(())
        }
        fn inverse(&self, d: &mut [Complex32]) -> Result<(), LongHopError> {
            dft(d, 1.0);
            let n = d.len() as f32;
            d.iter_mut().for_each(|v| *v /= n);
            Ok(())
        }
    }
    fn dft(d: &mut [Complex32], sign: f64) {
        let n = d.len();
        let x: Vec<Complex32> = d.to_vec();
        for (k, out) in d.iter_mut().enumerate() {
            let mut acc = (0.0f64, 0.0f64);
            for (j, v) in x.iter().enumerate() {
                let (s, c) = libm::sincos(sign * TAU * (j * k % n) as f64 / n as f64);
                acc.0 += v.re as f64 * c - v.im as f64 * s;
                acc.1 += v.re as f64 * s + v.im as f64 * c;
            }
            *out = Complex32::new(acc.0 as f32, acc.1 as f32);
        }
    }
    let o = optics(40, 24);
    let z = -2e-3;
    let (mw, mh) = FullFrame::min_grid(&o, Colour::Blue, z, 0.1).unwrap();
    let smooth = |mut n: usize| loop {
        let mut m = n;
        for p in [2, 3, 5] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        if m == 1 {
            return n;
        }
        n += 1;
    };
    let (gw, gh) = (smooth(mw), smooth(mh));
    let pow2 = FullFrame::with_distance(&o, Colour::Blue, z, 0.1).unwrap();
    assert!(gw * gh < pow2.work_len(), "{gw}x{gh} vs {:?}", pow2.grid());
    let mixed = FullFrame::with_grid(&o, Colour::Blue, z, 0.1, (gw, gh)).unwrap();
    assert!(FullFrame::with_grid(&o, Colour::Blue, z, 0.1, (mw - 1, gh)).is_err());
    assert!(mixed.microfft().is_err() || gw.is_power_of_two());
    let x = random_phase_field(40 * 24, 3);
    type Hop<'a> = &'a dyn Fn(&mut [Complex32], &mut [Complex32], &mut [Complex32]);
    let run = |plan: &FullFrame, fx: Hop<'_>| {
        let mut out = vec![Complex32::new(0.0, 0.0); x.len()];
        let mut work = vec![Complex32::new(0.0, 0.0); plan.work_len()];
        fx(&mut out, &mut work, &mut vec![Complex32::new(0.0, 0.0); plan.column_len()]);
        out
    };
    let a =
        run(&pow2, &|out, work, col| pow2.run(&pow2.microfft().unwrap(), &x, out, HopWork::new(work, col)).unwrap());
    let b = run(&mixed, &|out, work, col| {
        mixed.run(&Fft2 { x: Dft(gw), y: Dft(gh) }, &x, out, HopWork::new(work, col)).unwrap()
    });
    let e = rel_l2(&b, &a);
    assert!(e < 2.5e-4, "{e}");
}
