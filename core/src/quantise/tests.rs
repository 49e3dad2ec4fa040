use crate::error::LengthError;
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
    assert_eq!(
        quantise_field(&t, &field, &mut out[..3]),
        Err(QuantiseError::BufferLength(LengthError::exact("output", 4, 3)))
    );
    assert!(quantise_phases(&t, &[0.0], &mut []).is_err());
}

#[test]
fn fuzz_regression_levels_beyond_f32_are_refused() {
    // Found by the quantiser fuzz target: finite f64 levels beyond the f32 range were stored as +-inf.
    assert!(PhaseLevels::table(&[0.0, -1.4e134]).is_err());
    assert!(PhaseLevels::ti_plm(8.9e-232, 131072.0).is_err());
    assert!(PhaseLevels::table(&[0.0, 1.0e6]).is_ok());
}

/// Deterministic xorshift uniform in [0, 1).
fn uniform_source(mut s: u64) -> impl FnMut() -> f64 {
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Circular distance between two angles, f64.
fn circ(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(core::f64::consts::TAU);
    d.min(core::f64::consts::TAU - d)
}

/// 4 M samples: uniform angles with log-uniform magnitudes over 1e-30..1e30, and the awkward places
/// (the axes, the diagonals, one ulp off them, denormals).
fn awkward_and_random_samples(n: usize) -> impl Iterator<Item = Complex32> {
    let mut u = uniform_source(0x9e37_79b9_7f4a_7c15);
    let special = [
        (1.0f32, 0.0f32),
        (0.0, 1.0),
        (-1.0, 0.0),
        (0.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, f32::from_bits(1.0f32.to_bits() - 1)),
        (f32::from_bits(1.0f32.to_bits() - 1), 1.0),
        (-1.0, -f32::from_bits(1.0f32.to_bits() + 1)),
        (1e-45, 1e-45),
        (-1e-45, 3e-45),
        (f32::MAX, f32::MAX),
        (-f32::MAX, 1.0),
        (1.0, -1e-30),
        (-1.0, -1e-30),
    ];
    let specials: std::vec::Vec<Complex32> = special.iter().map(|&(r, i)| Complex32::new(r, i)).collect();
    specials.into_iter().chain((0..n).map(move |_| {
        let a = u() * core::f64::consts::TAU;
        let m = 10f64.powf(u() * 60.0 - 30.0);
        Complex32::new((m * a.cos()) as f32, (m * a.sin()) as f32)
    }))
}

#[test]
fn fast_phase_is_within_its_bound_of_f64_atan2() {
    let mut worst = 0.0f64;
    for v in awkward_and_random_samples(4_000_000) {
        let p = phase_fast(v);
        assert!((0.0..TAU).contains(&p), "{v} -> {p}");
        if v.re == 0.0 && v.im == 0.0 {
            assert_eq!(p, 0.0);
            continue;
        }
        let exact = (v.im as f64).atan2(v.re as f64);
        worst = worst.max(circ(p as f64, exact));
    }
    std::println!("phase_fast: worst error {worst:.3e} rad (bound {FAST_PHASE_MAX_ERROR:.1e})");
    assert!(worst < FAST_PHASE_MAX_ERROR as f64, "{worst}");
    // The degenerate samples get phase 0, as phase_of.
    let c = Complex32::new;
    for z in [c(0.0, 0.0), c(-0.0, -0.0), c(f32::NAN, 1.0), c(1.0, f32::INFINITY), c(f32::NEG_INFINITY, f32::NAN)] {
        assert_eq!(phase_fast(z), 0.0);
        assert_eq!(phase_of(z), 0.0);
    }
    assert_eq!(phase_fast(c(1.0, -1e-30)), 0.0, "-tiny wraps to 2 pi, i.e. 0");
}

#[test]
fn nearest_reduced_equals_nearest_on_the_circle() {
    let optics = Optics::default();
    let sets = [
        PhaseLevels::ti_plm_for(&optics, Colour::Blue).unwrap(),
        PhaseLevels::table(&[6.0, 2.0, 0.1]).unwrap(),
        PhaseLevels::uniform(4).unwrap(),
        PhaseLevels::uniform(16).unwrap(),
    ];
    for l in &sets {
        for k in 0..200_000u32 {
            let p = k as f32 * (TAU / 200_000.0);
            assert_eq!(l.nearest_reduced(p), l.nearest(p), "{p}");
        }
        for p in [-1.0, TAU, 7.0, f32::NAN, f32::INFINITY, -0.0] {
            assert_eq!(l.nearest_reduced(p), l.nearest(p), "{p}");
        }
    }
}

/// The fast quantiser (polynomial phase, [`PhaseLevels::nearest_reduced`]) against the f64 one (f64 atan2
/// of the sample, brute-force nearest f64 level): the same level except where the f64 phase lies within
/// the fast phase's error plus a boundary's f32 rounding of a decision boundary; those are counted.
#[test]
fn fast_quantiser_picks_the_f64_level_except_next_to_a_boundary() {
    let optics = Optics::default();
    let tau = core::f64::consts::TAU;
    let mut cases: std::vec::Vec<(&str, PhaseLevels, std::vec::Vec<f64>)> = std::vec::Vec::new();
    for c in Colour::ALL {
        let top = 15.0 / 16.0 * tau * TI_PLM_DESIGN_WAVELENGTH_M / optics.wavelength(c);
        let levels: std::vec::Vec<f64> = TI_PLM_FRACTIONS.iter().map(|f| f * top).collect();
        cases.push((c.name(), PhaseLevels::ti_plm_for(&optics, c).unwrap(), levels));
    }
    for bits in [4u32, 8] {
        let n = 1usize << bits;
        cases.push((
            "uniform",
            PhaseLevels::uniform(bits).unwrap(),
            (0..n).map(|k| k as f64 * tau / n as f64).collect(),
        ));
    }
    // A decision may flip where the two nearest distances differ by at most twice the phase error
    // plus the boundary's rounding to f32 (half an ulp below 4 pi, 2.4e-7) and the f32 phase's own.
    let margin = 2.0 * (FAST_PHASE_MAX_ERROR as f64 + 4.8e-7);
    for (name, fast, levels) in &cases {
        let (mut differ, mut total) = (0u64, 0u64);
        let mut out = [0u16; 1];
        for v in awkward_and_random_samples(1_000_000) {
            if !(v.re.is_finite() && v.im.is_finite()) || (v.re == 0.0 && v.im == 0.0) {
                continue;
            }
            total += 1;
            let p = (v.im as f64).atan2(v.re as f64).rem_euclid(tau);
            let d: std::vec::Vec<f64> = levels.iter().map(|&l| circ(p, l)).collect();
            let best = d.iter().copied().fold(f64::INFINITY, f64::min);
            let exact = d.iter().position(|&x| x == best).unwrap();
            quantise_field_fast(fast, &[v], &mut out).unwrap();
            let got = out[0] as usize;
            if got != exact {
                differ += 1;
                assert!(d[got] - best <= margin, "{name}: {v} level {got} vs {exact}, {} rad apart", d[got] - best);
            }
        }
        std::println!(
            "{name}: {differ} of {total} samples at another level than f64 (all within {margin:.1e} rad of a tie)"
        );
        assert!(differ * 10_000 < total, "{name}: {differ} of {total}");
    }
    assert!(quantise_field_fast(&cases[0].1, &[Complex32::new(1.0, 0.0)], &mut []).is_err());
    let mut ph = [9.0f32; 2];
    phases_fast(&[Complex32::new(0.0, 2.0), Complex32::new(-1.0, 0.0)], &mut ph).unwrap();
    assert!((ph[0] - FRAC_PI_2).abs() < 1e-6 && (ph[1] - PI).abs() < 1e-6);
    assert!(phases_fast(&[Complex32::new(0.0, 2.0)], &mut ph).is_err());
}

/// The bucketed table search against a plain bisection of the sorted boundaries (reimplemented here from
/// the levels' definition): the same index on a dense sweep of f32 phases, for random tables including
/// clustered levels (many boundaries in one bucket) and levels next to 0 and 2 pi.
#[test]
fn bucketed_search_equals_a_full_bisection() {
    let tau = core::f64::consts::TAU;
    let mut u = uniform_source(77);
    for n in [1usize, 2, 3, 16, 40, 254] {
        for cluster in [false, true] {
            let levels: std::vec::Vec<f64> = (0..n)
                .map(|_| if cluster { 1.0 + u() * 0.01 } else { u() * 3.0 * tau - tau })
                .chain(if n > 2 { std::vec![1e-9, tau - 1e-9] } else { std::vec![] })
                .collect();
            let t = PhaseLevels::table(&levels).unwrap();
            // The reference: reduced levels sorted, duplicates dropped (lowest index), midpoint boundaries.
            let mut red: std::vec::Vec<(f64, u16)> = levels
                .iter()
                .enumerate()
                .map(|(i, &l)| {
                    let r = l % tau;
                    let r = if r < 0.0 { r + tau } else { r };
                    (if r < tau { r } else { 0.0 }, i as u16)
                })
                .collect();
            red.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            red.dedup_by(|b, a| a.0 == b.0);
            let m = red.len();
            let upper: std::vec::Vec<f32> = (0..m)
                .map(|k| (0.5 * (red[k].0 + if k + 1 < m { red[k + 1].0 } else { red[0].0 + tau })) as f32)
                .collect();
            for step in 0..300_000u32 {
                let p = step as f32 * (TAU / 300_000.0);
                let k = upper.partition_point(|&b| b <= p);
                let want = if k == 0 && upper[m - 1] >= TAU && p < upper[m - 1] - TAU {
                    red[m - 1].1
                } else if k < m {
                    red[k].1
                } else {
                    red[0].1
                };
                assert_eq!(t.nearest_reduced(p), want, "n {n} cluster {cluster} p {p}");
            }
        }
    }
}
