use core::f32::consts::{FRAC_PI_2, PI, TAU};

use num_complex::Complex32;

use super::*;
use crate::optics::{Colour, Optics};

#[test]
fn phase_of_known_values_and_degenerate_samples() {
    let c = Complex32::new;
    assert_eq!(phase_of(c(1.0, 0.0)), 0.0);
    assert!((phase_of(c(0.0, 1.0)) - FRAC_PI_2).abs() < 1e-6);
    assert!((phase_of(c(-1.0, 0.0)) - PI).abs() < 1e-6);
    assert!((phase_of(c(0.0, -1.0)) - 3.0 * FRAC_PI_2).abs() < 1e-6);
    for z in [c(0.0, 0.0), c(-0.0, -0.0), c(-0.0, 0.0), c(0.0, -0.0)] {
        assert_eq!(phase_of(z), 0.0);
    }
    for bad in [c(f32::NAN, 1.0), c(1.0, f32::INFINITY), c(f32::NEG_INFINITY, f32::NAN)] {
        assert_eq!(phase_of(bad), 0.0);
    }
    assert_eq!(phase_of(c(1.0, -1e-30)), 0.0, "-tiny wraps to 2 pi, i.e. 0");
    // Denormals and extremes stay in range.
    for v in [c(1e-45, -1e-45), c(f32::MAX, -f32::MAX), c(-f32::MIN_POSITIVE, 0.0)] {
        let p = phase_of(v);
        assert!((0.0..TAU).contains(&p), "{p}");
    }
}

#[test]
fn uniform_levels_on_the_circle() {
    let u4 = PhaseLevels::uniform(4).unwrap();
    assert_eq!(u4.len(), 16);
    assert_eq!(u4.nearest(TAU - 1e-4), 0);
    assert_eq!(u4.nearest(-1e-4), 0);
    assert_eq!(u4.nearest(TAU / 16.0 * 3.2), 3);
    assert_eq!(u4.nearest(TAU * 5.0 + TAU / 16.0 * 7.4), 7);
    assert_eq!(u4.nearest(f32::NAN), 0);
    assert_eq!(u4.nearest(f32::NEG_INFINITY), 0);
    assert_eq!(u4.nearest(f32::MAX), u4.nearest(f32::MAX)); // no panic, deterministic
    assert_eq!(u4.level(15), Some(TAU * 15.0 / 16.0));
    assert_eq!(u4.level(16), None);
    let u16 = PhaseLevels::uniform(16).unwrap();
    assert_eq!(u16.nearest(TAU - 1e-5), 0);
    assert_eq!(u16.nearest(TAU / 65536.0 * 1000.4), 1000);
    assert_eq!(PhaseLevels::uniform(0), Err(QuantiseError::Bits(0)));
    assert_eq!(PhaseLevels::uniform(17), Err(QuantiseError::Bits(17)));
}

#[test]
fn table_levels_on_the_circle() {
    let t = PhaseLevels::table(&[0.5, 3.0, 5.5]).unwrap();
    assert_eq!(t.nearest(0.1), 0);
    assert_eq!(t.nearest(6.2), 0, "0.583 rad to level 0 across 2 pi, 0.7 rad to level 2");
    assert_eq!(t.nearest(5.0), 2);
    assert_eq!(t.nearest(1.74), 0);
    assert_eq!(t.nearest(1.76), 1);
    // Levels near the top: the wrapped boundary lies above 2 pi.
    let w = PhaseLevels::table(&[6.0, 2.0]).unwrap();
    assert_eq!(w.nearest(0.05), 0, "0.33 rad from 6.0 across 2 pi");
    assert_eq!(w.nearest(1.0), 1);
    assert_eq!(w.nearest(4.1), 0);
    // Unsorted input, values beyond 2 pi, duplicates mod 2 pi (the lowest index wins).
    let d = PhaseLevels::table(&[TAU as f64 + 1.0, 4.0, 1.0]).unwrap();
    assert_eq!(d.nearest(1.1), 0);
    assert_eq!(d.nearest(3.9), 1);
    let one = PhaseLevels::table(&[2.0]).unwrap();
    for p in [0.0, 2.0, 5.0, 6.2] {
        assert_eq!(one.nearest(p), 0);
    }
    assert_eq!(PhaseLevels::table(&[]), Err(QuantiseError::LevelCount(0)));
    assert_eq!(PhaseLevels::table(&[0.0; 257]), Err(QuantiseError::LevelCount(257)));
    assert!(matches!(PhaseLevels::table(&[f64::NAN]), Err(QuantiseError::NotFinite(_))));
}

#[test]
fn table_matches_brute_force_argmin() {
    // Pseudo-random tables, dense phase sweep, away from boundaries (where f32 rounding may tip a tie).
    let mut s = 0x1234_5678_u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for n in [1usize, 2, 5, 16, 40] {
        let mut levels = [0.0f64; 40];
        for l in levels.iter_mut().take(n) {
            *l = next() * 12.0 - 3.0;
        }
        let t = PhaseLevels::table(&levels[..n]).unwrap();
        let dist = |p: f64, l: f64| {
            let d = (p - l).rem_euclid(core::f64::consts::TAU);
            d.min(core::f64::consts::TAU - d)
        };
        for k in 0..20_000 {
            let p = k as f64 * core::f64::consts::TAU / 20_000.0;
            let p32 = p as f32 as f64;
            let mut ds = [0.0f64; 40];
            for (d, &l) in ds.iter_mut().zip(&levels[..n]) {
                *d = dist(p32, l);
            }
            let best = ds[..n].iter().copied().fold(f64::INFINITY, f64::min);
            let second = ds[..n].iter().copied().filter(|&d| d > best).fold(f64::INFINITY, f64::min);
            if second - best < 4e-6 {
                continue; // within 2e-6 rad of a boundary
            }
            let i = t.nearest(p32 as f32) as usize;
            assert_eq!(ds[i], best, "n {n} phase {p}");
        }
    }
}

#[test]
fn ti_plm_table_scales_per_colour() {
    let optics = Optics::default();
    let top = |c| {
        let t = PhaseLevels::ti_plm_for(&optics, c).unwrap();
        t.level(15).unwrap() as f64
    };
    let at_design = 15.0 / 16.0 * core::f64::consts::TAU;
    assert!((top(Colour::Red) - at_design * 636.4 / 660.0).abs() < 1e-5);
    assert!((top(Colour::Green) - at_design * 636.4 / 520.0).abs() < 1e-5);
    assert!((top(Colour::Blue) - at_design * 636.4 / 450.0).abs() < 1e-5);
    // Blue's top level (8.33 rad) wraps to 2.05 rad.
    let blue = PhaseLevels::ti_plm_for(&optics, Colour::Blue).unwrap();
    assert_eq!(blue.nearest((top(Colour::Blue) - core::f64::consts::TAU) as f32), 15);
    assert_eq!(blue.len(), 16);
    assert!(PhaseLevels::ti_plm(520e-9, 0.0).is_err());
    assert!(PhaseLevels::ti_plm(f64::NAN, 636.4e-9).is_err());
}

#[test]
fn quantise_buffers() {
    let t = PhaseLevels::uniform(2).unwrap();
    let mut out = [9u16; 4];
    quantise_phases(&t, &[0.1, 1.5, f32::NAN, 6.0], &mut out).unwrap();
    assert_eq!(out, [0, 1, 0, 0]);
    let field =
        [Complex32::new(0.0, 0.0), Complex32::new(0.0, 2.0), Complex32::new(-1.0, 0.1), Complex32::new(f32::NAN, 0.0)];
    quantise_field(&t, &field, &mut out).unwrap();
    assert_eq!(out, [0, 1, 2, 0]);
    assert_eq!(quantise_field(&t, &field, &mut out[..3]), Err(QuantiseError::BufferLength { got: 3, expected: 4 }));
    assert!(quantise_phases(&t, &[0.0], &mut []).is_err());
}

#[test]
fn fuzz_regression_levels_beyond_f32_are_refused() {
    // Found by the quantiser fuzz target: finite f64 levels beyond the f32 range were stored as +-inf.
    assert!(PhaseLevels::table(&[0.0, -1.4e134]).is_err());
    assert!(PhaseLevels::ti_plm(8.9e-232, 131072.0).is_err());
    assert!(PhaseLevels::table(&[0.0, 1.0e6]).is_ok());
}
