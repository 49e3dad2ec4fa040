//! Phase levels and the amplitude discard on arbitrary phases, fields and level tables.
//!
//! Checks: no panic; every index is a valid level (`level(index)` is `Some`, never NaN); `phase_of` is in
//! [0, 2 pi) and never NaN; for moderate phases the chosen level is the nearest on the circle (within f32
//! rounding of the decision boundary); `quantise_field` = `nearest(phase_of(.))`; length errors are typed.
#![no_main]
use arbitrary::Arbitrary;
use core::f64::consts::TAU;
use libfuzzer_sys::fuzz_target;
use num_complex::Complex32;
use rph_core::quantise::{PhaseLevels, QuantiseError, TI_PLM_FRACTIONS, phase_of, quantise_field, quantise_phases};

#[derive(Arbitrary, Debug)]
enum Levels {
    Uniform(u8),
    /// Table entries in [-4 pi, 4 pi) from i16.
    Table(Vec<i16>),
    Raw(Vec<f64>),
    TiPlm(f64, f64),
    TiPlmMapped(u8),
}

#[derive(Arbitrary, Debug)]
struct Input {
    levels: Levels,
    phases: Vec<f32>,
    field: Vec<(f32, f32)>,
}

/// The TI PLM table in f64, as `PhaseLevels::ti_plm` computes it (a finite wavelength ratio can push its
/// values past f32: the same `level()` = inf as a raw table).
fn plm(wavelength: f64, design: f64) -> Vec<f64> {
    let top = 15.0 / 16.0 * TAU * design / wavelength;
    TI_PLM_FRACTIONS.iter().map(|f| f * top).collect()
}

/// Distance on the circle between two angles (f64).
fn circ(a: f64, b: f64) -> f64 {
    // Reduce each first (exact fmod): a level of 1e44 has a well-defined residue, `a - b` would not.
    let d = (a.rem_euclid(TAU) - b.rem_euclid(TAU)).rem_euclid(TAU);
    d.min(TAU - d)
}

fuzz_target!(|inp: Input| {
    let levels = match &inp.levels {
        Levels::Uniform(b) => PhaseLevels::uniform(*b as u32 % 20),
        Levels::Table(v) => {
            let t: Vec<f64> = v.iter().map(|&x| x as f64 / 32768.0 * 2.0 * TAU).collect();
            PhaseLevels::table(&t)
        }
        Levels::Raw(v) => PhaseLevels::table(v),
        Levels::TiPlm(a, b) => PhaseLevels::ti_plm(*a, *b),
        Levels::TiPlmMapped(s) => PhaseLevels::ti_plm(400e-9 + *s as f64 * 1e-9, 636.4e-9),
    };
    let levels = match levels {
        Ok(l) => l,
        Err(e) => {
            let _ = format!("{e}");
            return;
        }
    };
    let n = levels.len();
    assert!(n >= 1 && !levels.is_empty());
    assert!(levels.level(u16::try_from(n).unwrap_or(u16::MAX)).is_none() || n > u16::MAX as usize);
    // The level phases as f64 (what the decision used before rounding): for tables, the caller's values.
    let table: Option<Vec<f64>> = match &inp.levels {
        Levels::Table(v) => Some(v.iter().map(|&x| x as f64 / 32768.0 * 2.0 * TAU).collect()),
        // `level()` returns the f32 of the caller's value: +-inf for a finite table value beyond f32
        // (regressions/quantiser/level_beyond_f32_range); the decision uses the f64 value.
        Levels::Raw(v) => Some(v.clone()),
        Levels::TiPlm(w, d) => Some(plm(*w, *d)),
        Levels::TiPlmMapped(x) => Some(plm(400e-9 + *x as f64 * 1e-9, 636.4e-9)),
        Levels::Uniform(_) => None,
    };
    let check = |p: f32, idx: u16| {
        let lv = levels.level(idx);
        assert!(lv.is_some(), "index {idx} of {n} levels");
        assert!(!lv.unwrap().is_nan());
        if p.is_finite() && p.abs() <= 64.0 {
            let best =
                |f: &dyn Fn(u16) -> f64| (0..n as u16).map(|i| circ(p as f64, f(i))).fold(f64::INFINITY, f64::min);
            let lvl = |i: u16| match &table {
                Some(t) => t[i as usize],
                None => levels.level(i).unwrap() as f64,
            };
            let got = circ(p as f64, lvl(idx));
            let b = best(&lvl);
            // fmodf reduces with f32 2 pi (1.7e-7 off); boundaries are f32.
            assert!(got <= b + 2e-5 * (1.0 + p.abs() as f64 / 6.0), "phase {p}: level {idx} at {got}, best {b}");
        }
    };
    let mut idx = vec![0u16; inp.phases.len()];
    quantise_phases(&levels, &inp.phases, &mut idx).unwrap();
    for (&p, &i) in inp.phases.iter().zip(&idx) {
        assert_eq!(i, levels.nearest(p));
        check(p, i);
    }
    if !inp.phases.is_empty() {
        assert!(matches!(
            quantise_phases(&levels, &inp.phases, &mut idx[1..]),
            Err(QuantiseError::BufferLength { .. })
        ));
    }
    let field: Vec<Complex32> = inp.field.iter().map(|&(a, b)| Complex32::new(a, b)).collect();
    let mut out = vec![0u16; field.len()];
    quantise_field(&levels, &field, &mut out).unwrap();
    for (&v, &i) in field.iter().zip(&out) {
        let p = phase_of(v);
        assert!(!p.is_nan() && (0.0..core::f32::consts::TAU).contains(&p), "phase_of({v}) = {p}");
        assert_eq!(i, levels.nearest(p));
        check(p, i);
    }
});
