//! Amplitude discard (complex field -> phase) and the SLM's phase levels.
//!
//! Phases live on the circle: the nearest level of a phase is the one at the smallest wrap-around
//! distance, so 2 pi - eps maps to the level at 0, not to the top level. Nothing here produces NaN: a zero
//! or non-finite field sample has phase 0, and a NaN or infinite phase maps to level 0 (both documented
//! choices, deterministic, instead of an arbitrary value).

use std::f64::consts::TAU;

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics};

use super::error::{ReferenceError, check};
use crate::grid::{Field, Grid, Plane};

/// TI's 0.67" PLM table and its (unverified) design wavelength: the core's constants, so that the reference
/// and the engine quantise to the same levels by construction (the nearest-level search stays independent).
pub use rph_core::quantise::{TI_PLM_DESIGN_WAVELENGTH_M as TI_PLM_DESIGN_WAVELENGTH, TI_PLM_FRACTIONS};

/// The largest level count (indices are `u16`).
pub const MAX_LEVELS: usize = 1 << 16;

/// The phase of a field sample in [0, 2 pi), by `atan2`; 0 for a zero sample (either sign of zero) and for
/// any non-finite component, where the phase is undefined.
pub fn phase_of(v: Complex64) -> f64 {
    if !(v.re.is_finite() && v.im.is_finite()) || (v.re == 0.0 && v.im == 0.0) {
        return 0.0;
    }
    let p = v.im.atan2(v.re);
    let p = if p < 0.0 { p + TAU } else { p };
    // -tiny + 2 pi rounds to 2 pi, whose nearest point on the circle is 0.
    if p < TAU { p } else { 0.0 }
}

/// Amplitude discard: the phase of every sample ([`phase_of`]), in [0, 2 pi).
pub fn amplitude_discard(field: &Field) -> Plane {
    field.map(|&v| phase_of(v))
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Uniform { bits: u32 },
    Table,
}

/// The phase levels an SLM can show, and nearest-level quantisation on the circle.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseLevels {
    levels: Vec<f64>,
    kind: Kind,
}

/// Quantised phases: level indices and the phases of those levels.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantised {
    /// Level index per pixel.
    pub indices: Grid<u16>,
    /// The level's phase per pixel (the table value, so it may exceed 2 pi for a table that does).
    pub phases: Plane,
}

impl PhaseLevels {
    /// `2^bits` uniform levels `k 2 pi / 2^bits`, `bits` in 1..=16. A phase exactly halfway between two
    /// levels goes to the upper one (wrapping to level 0 past the top).
    pub fn uniform(bits: u32) -> Result<Self, ReferenceError> {
        if !(1..=16).contains(&bits) {
            return Err(ReferenceError::Parameter { name: "phase bits", value: bits as f64, reason: "in 1..=16" });
        }
        let n = 1usize << bits;
        Ok(PhaseLevels { levels: (0..n).map(|k| k as f64 * TAU / n as f64).collect(), kind: Kind::Uniform { bits } })
    }

    /// An arbitrary table of level phases (radians, finite, 1..=[`MAX_LEVELS`] of them, any order; values
    /// beyond 2 pi act modulo 2 pi). At equal distance the lower index wins.
    pub fn table(levels: Vec<f64>) -> Result<Self, ReferenceError> {
        if levels.is_empty() || levels.len() > MAX_LEVELS {
            return Err(ReferenceError::Parameter {
                name: "phase level count",
                value: levels.len() as f64,
                reason: "between 1 and MAX_LEVELS (65536)",
            });
        }
        for &l in &levels {
            check("phase level (rad)", l, |_| true, "finite")?;
        }
        Ok(PhaseLevels { levels, kind: Kind::Table })
    }

    /// The TI PLM table at `wavelength`: `TI_PLM_FRACTIONS * 15/16 * 2 pi * design_wavelength / wavelength`
    /// (the mirror displacement is fixed, so the phase scales with 1 / lambda). Pass
    /// [`TI_PLM_DESIGN_WAVELENGTH`] unless the device has been calibrated.
    pub fn ti_plm(wavelength: f64, design_wavelength: f64) -> Result<Self, ReferenceError> {
        check("wavelength (m)", wavelength, |l| l > 0.0, "finite and > 0")?;
        check("PLM design wavelength (m)", design_wavelength, |l| l > 0.0, "finite and > 0")?;
        let top = 15.0 / 16.0 * TAU * design_wavelength / wavelength;
        PhaseLevels::table(TI_PLM_FRACTIONS.iter().map(|f| f * top).collect())
    }

    /// [`PhaseLevels::ti_plm`] at a colour of `optics`, with the default design wavelength.
    pub fn ti_plm_for(optics: &Optics, colour: Colour) -> Result<Self, ReferenceError> {
        PhaseLevels::ti_plm(optics.wavelength(colour), TI_PLM_DESIGN_WAVELENGTH)
    }

    /// The level phases, by index.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// Index of the level nearest to `phase` on the circle; 0 for a NaN or infinite phase.
    pub fn nearest(&self, phase: f64) -> u16 {
        if !phase.is_finite() {
            return 0;
        }
        match self.kind {
            Kind::Uniform { bits } => {
                let n = 1u64 << bits;
                let x = phase.rem_euclid(TAU) * (n as f64 / TAU);
                ((x.round() as u64) % n) as u16
            }
            Kind::Table => {
                let mut best = (f64::INFINITY, 0u16);
                for (i, &l) in self.levels.iter().enumerate() {
                    let d = (phase - l).rem_euclid(TAU);
                    let d = d.min(TAU - d);
                    if d < best.0 {
                        best = (d, i as u16);
                    }
                }
                best.1
            }
        }
    }

    /// Quantises every pixel to its nearest level.
    pub fn quantise(&self, phase: &Plane) -> Quantised {
        let indices = phase.map(|&p| self.nearest(p));
        let phases = indices.map(|&i| self.levels[i as usize]);
        Quantised { indices, phases }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn phase_of_known_values_and_degenerate_samples() {
        let c = Complex64::new;
        assert_eq!(phase_of(c(1.0, 0.0)), 0.0);
        assert!((phase_of(c(0.0, 1.0)) - FRAC_PI_2).abs() < 1e-15);
        assert!((phase_of(c(-1.0, 0.0)) - PI).abs() < 1e-15);
        assert!((phase_of(c(0.0, -1.0)) - 3.0 * FRAC_PI_2).abs() < 1e-15);
        // atan2(-0, -0) = -pi: the zero guard makes every zero give 0.
        for z in [c(0.0, 0.0), c(-0.0, -0.0), c(-0.0, 0.0), c(0.0, -0.0)] {
            assert_eq!(phase_of(z), 0.0);
        }
        assert_eq!(phase_of(c(f64::NAN, 1.0)), 0.0);
        assert_eq!(phase_of(c(1.0, f64::INFINITY)), 0.0);
        assert_eq!(phase_of(c(1.0, -1e-300)), 0.0, "-tiny wraps to 2 pi, i.e. 0");
        let f = Field::from_vec(2, 1, vec![c(0.0, 0.0), c(0.0, 2.0)]).unwrap();
        assert_eq!(amplitude_discard(&f).data()[0], 0.0);
    }

    #[test]
    fn nearest_level_is_on_the_circle() {
        let u4 = PhaseLevels::uniform(4).unwrap();
        assert_eq!(u4.levels().len(), 16);
        assert_eq!(u4.nearest(TAU - 1e-9), 0);
        assert_eq!(u4.nearest(-1e-9), 0);
        assert_eq!(u4.nearest(TAU / 16.0 * 3.2), 3);
        assert_eq!(u4.nearest(TAU * 5.0 + TAU / 16.0 * 7.4), 7);
        assert_eq!(u4.nearest(f64::NAN), 0);
        assert_eq!(u4.nearest(f64::NEG_INFINITY), 0);
        let t = PhaseLevels::table(vec![0.5, 3.0, 5.5]).unwrap();
        assert_eq!(t.nearest(0.1), 0);
        assert_eq!(t.nearest(6.2), 0, "0.583 rad to level 0 across 2 pi, 0.7 rad to level 2");
        assert_eq!(t.nearest(5.0), 2);
        assert_eq!(t.nearest(TAU - 1e-12), 0);
        assert!(PhaseLevels::uniform(0).is_err() && PhaseLevels::uniform(17).is_err());
        assert!(PhaseLevels::table(vec![]).is_err() && PhaseLevels::table(vec![f64::NAN]).is_err());
    }

    #[test]
    fn ti_plm_table_scales_per_colour() {
        let optics = Optics::default();
        let top = |c| *PhaseLevels::ti_plm_for(&optics, c).unwrap().levels().last().unwrap();
        let at_design = 15.0 / 16.0 * TAU;
        assert!((top(Colour::Red) - at_design * 636.4 / 660.0).abs() < 1e-12);
        assert!((top(Colour::Green) - at_design * 636.4 / 520.0).abs() < 1e-12);
        assert!((top(Colour::Blue) - at_design * 636.4 / 450.0).abs() < 1e-12);
        // ARH's published 520 nm table tops out at 6.2207 rad; this one gives 7.21 rad at 636.4 nm design:
        // the two sources disagree on the design wavelength (see TI_PLM_DESIGN_WAVELENGTH).
        let green = PhaseLevels::ti_plm(520e-9, TI_PLM_DESIGN_WAVELENGTH).unwrap();
        assert!((green.levels()[8] - 0.3274 * at_design * 636.4 / 520.0).abs() < 1e-12);
        // Blue's top level (8.33 rad) wraps: a phase of 8.33 - 2 pi = 2.05 rad is nearest to it.
        let blue = PhaseLevels::ti_plm_for(&optics, Colour::Blue).unwrap();
        assert_eq!(blue.nearest(top(Colour::Blue) - TAU), 15);
        assert!(PhaseLevels::ti_plm(520e-9, 0.0).is_err());
    }

    #[test]
    fn quantise_a_plane() {
        let t = PhaseLevels::uniform(2).unwrap();
        let p = Plane::from_vec(4, 1, vec![0.1, 1.5, f64::NAN, 6.0]).unwrap();
        let q = t.quantise(&p);
        assert_eq!(q.indices.data(), &[0, 1, 0, 0]);
        assert_eq!(q.phases.data(), &[0.0, FRAC_PI_2, 0.0, 0.0]);
    }

    proptest! {
        #[test]
        fn table_nearest_is_the_brute_force_argmin(phase in proptest::num::f64::ANY, seed in 0u64..1000) {
            let mut rng = crate::rng::SplitMix64::new(seed);
            let levels: Vec<f64> = (0..7).map(|_| (rng.next_u64() >> 11) as f64 * 1e-15).collect();
            let t = PhaseLevels::table(levels.clone()).unwrap();
            let i = t.nearest(phase) as usize;
            prop_assert!(i < 7);
            if phase.is_finite() {
                let d = |l: f64| { let d = (phase - l).rem_euclid(TAU); d.min(TAU - d) };
                let best = levels.iter().map(|&l| d(l)).fold(f64::INFINITY, f64::min);
                prop_assert_eq!(d(levels[i]), best);
            } else {
                prop_assert_eq!(i, 0);
            }
            let u = PhaseLevels::uniform(8).unwrap();
            prop_assert!(u.quantise(&Plane::new(1, 1, phase)).phases.data()[0].is_finite());
        }

        #[test]
        fn discard_never_gives_nan(re in proptest::num::f64::ANY, im in proptest::num::f64::ANY) {
            let p = phase_of(Complex64::new(re, im));
            prop_assert!((0.0..TAU).contains(&p));
        }
    }
}
