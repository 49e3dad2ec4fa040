//! Uniform and tabulated phase levels, nearest level on the circle.

use core::f64::consts::TAU;

use heapless::Vec;

use super::QuantiseError;
use crate::optics::{Colour, Optics};

/// The largest level table (the TI PLM has 16; 256 covers any 8-bit LUT).
pub const MAX_TABLE_LEVELS: usize = 256;

/// TI's 0.67" PLM displacement table: the 16 levels as fractions of the maximum displacement.
pub const TI_PLM_FRACTIONS: [f64; 16] = [
    0.0, 0.0126, 0.0259, 0.0495, 0.071, 0.0878, 0.1382, 0.2153, 0.3274, 0.361, 0.4204, 0.5046, 0.5916, 0.673, 0.8254,
    1.0,
];

/// The wavelength at which [`TI_PLM_FRACTIONS`] times 15/16 * 2 pi is the phase, metres.
///
/// **Unverified**: TI's documents we read do not state it; 636.4 nm is the value in Stanford's code. It is a
/// parameter of [`PhaseLevels::ti_plm`]; calibrate per device.
pub const TI_PLM_DESIGN_WAVELENGTH_M: f64 = 636.4e-9;

/// A table level reduced to [0, 2 pi), with the upper decision boundary towards the next level (sorted).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sorted {
    /// Index in the caller's table.
    index: u16,
    /// Midpoint to the next level in sorted order, in [0, 4 pi) (computed in f64, rounded once).
    upper: f32,
}

// No allocator to box the table into: a 3 KiB value is the price of a fixed-capacity table.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Uniform { bits: u32 },
    Table { levels: Vec<f32, MAX_TABLE_LEVELS>, sorted: Vec<Sorted, MAX_TABLE_LEVELS>, start: [u16; BUCKETS] },
}

/// Buckets of [0, 2 pi) for the table search: bucket `j` holds the number of boundaries at or below
/// every phase that falls into it, so the search starts there and steps past the few boundaries inside
/// the bucket instead of bisecting the whole table (a chain of dependent, unpredictable compares).
const BUCKETS: usize = 1024;

/// The bucket of a phase in [0, 2 pi).
#[inline(always)]
fn bucket(p: f32) -> usize {
    // p in [0, 2 pi): the product is in [0, 1024]; i32 is the cheapest conversion (saturating anyway).
    ((p * (BUCKETS as f64 / TAU) as f32) as i32).clamp(0, BUCKETS as i32 - 1) as usize
}

/// `start[j]`: boundaries `<=` the lowest phase that [`bucket`] maps to `j`, taken a hundredth of a
/// bucket below `j`'s edge (the f32 product in [`bucket`] is off by under 1e-4 bucket), so that every
/// boundary counted lies at or below every phase of the bucket.
fn bucket_starts(sorted: &[Sorted]) -> [u16; BUCKETS] {
    let mut start = [0u16; BUCKETS];
    for (j, s) in start.iter_mut().enumerate() {
        let lowest = ((j as f64 - 0.01) * TAU / BUCKETS as f64).max(0.0);
        *s = sorted.partition_point(|b| (b.upper as f64) <= lowest) as u16;
    }
    start
}

/// The phase levels an SLM can show: `2^bits` uniform levels or a table of up to [`MAX_TABLE_LEVELS`].
///
/// Nearest-level decisions use boundaries precomputed in f64 and rounded to f32 once, so with an f32 phase a
/// decision can differ from an exact (f64) one only within ~5e-7 rad of a boundary (half an f32 ulp of the
/// phase plus half an ulp of the boundary, both below 2 pi or 4 pi). At exactly a boundary the upper level
/// wins.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseLevels {
    kind: Kind,
}

fn finite_positive(v: f64) -> Result<f64, QuantiseError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(QuantiseError::NotFinite(v)) }
}

impl PhaseLevels {
    /// `2^bits` uniform levels `k 2 pi / 2^bits`, `bits` in 1..=16.
    pub fn uniform(bits: u32) -> Result<Self, QuantiseError> {
        if !(1..=16).contains(&bits) {
            return Err(QuantiseError::Bits(bits));
        }
        Ok(PhaseLevels { kind: Kind::Uniform { bits } })
    }

    /// A table of level phases (radians, finite, any order; values beyond [0, 2 pi) act modulo 2 pi). Of
    /// levels equal modulo 2 pi the lowest index is the one chosen.
    pub fn table(levels: &[f64]) -> Result<Self, QuantiseError> {
        const MAX_LEVEL_RADIANS: f64 = 1.0e6;
        if levels.is_empty() || levels.len() > MAX_TABLE_LEVELS {
            return Err(QuantiseError::LevelCount(levels.len()));
        }
        let mut stored: Vec<f32, MAX_TABLE_LEVELS> = Vec::new();
        let mut reduced: Vec<(f64, u16), MAX_TABLE_LEVELS> = Vec::new();
        for (i, &l) in levels.iter().enumerate() {
            // Bounded so that every level is a finite f32 (found by fuzzing: -1.4e134 became -inf in f32).
            if !l.is_finite() || l.abs() > MAX_LEVEL_RADIANS {
                return Err(QuantiseError::NotFinite(l));
            }
            let r = l % TAU;
            let r = if r < 0.0 { r + TAU } else { r };
            let r = if r < TAU { r } else { 0.0 };
            // Capacity is MAX_TABLE_LEVELS and the length was checked: these pushes cannot fail.
            let _ = stored.push(l as f32);
            let _ = reduced.push((r, i as u16));
        }
        reduced.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // Drop levels equal (mod 2 pi) to an earlier one in sorted order: the lower index always wins.
        let mut unique: Vec<(f64, u16), MAX_TABLE_LEVELS> = Vec::new();
        for &(r, i) in reduced.iter() {
            if unique.last().is_none_or(|&(prev, _)| prev != r) {
                let _ = unique.push((r, i));
            }
        }
        let reduced = unique;
        let n = reduced.len();
        let mut sorted: Vec<Sorted, MAX_TABLE_LEVELS> = Vec::new();
        for k in 0..n {
            let (here, index) = reduced[k];
            let next = if k + 1 < n { reduced[k + 1].0 } else { reduced[0].0 + TAU };
            let _ = sorted.push(Sorted { index, upper: (0.5 * (here + next)) as f32 });
        }
        let start = bucket_starts(&sorted);
        Ok(PhaseLevels { kind: Kind::Table { levels: stored, sorted, start } })
    }

    /// The TI PLM table at `wavelength_m`: `TI_PLM_FRACTIONS * 15/16 * 2 pi * design / wavelength` (the
    /// mirror displacement is fixed, so the phase scales with 1 / lambda). Pass
    /// [`TI_PLM_DESIGN_WAVELENGTH_M`] unless the device has been calibrated.
    pub fn ti_plm(wavelength_m: f64, design_wavelength_m: f64) -> Result<Self, QuantiseError> {
        let top = 15.0 / 16.0 * TAU * finite_positive(design_wavelength_m)? / finite_positive(wavelength_m)?;
        let mut levels = [0.0f64; 16];
        for (l, f) in levels.iter_mut().zip(TI_PLM_FRACTIONS) {
            *l = f * top;
        }
        PhaseLevels::table(&levels)
    }

    /// [`PhaseLevels::ti_plm`] at a colour of `optics`, with the default design wavelength.
    pub fn ti_plm_for(optics: &Optics, colour: Colour) -> Result<Self, QuantiseError> {
        PhaseLevels::ti_plm(optics.wavelength(colour), TI_PLM_DESIGN_WAVELENGTH_M)
    }

    /// Number of levels.
    pub fn len(&self) -> usize {
        match &self.kind {
            Kind::Uniform { bits } => 1 << bits,
            Kind::Table { levels, .. } => levels.len(),
        }
    }

    /// Always false: a level set has at least one level.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The phase of level `index` (radians as given; a table value may exceed 2 pi), `None` past the end.
    pub fn level(&self, index: u16) -> Option<f32> {
        match &self.kind {
            Kind::Uniform { bits } => {
                ((index as usize) < (1 << bits)).then(|| (index as f64 * TAU / (1u32 << bits) as f64) as f32)
            }
            Kind::Table { levels, .. } => levels.get(index as usize).copied(),
        }
    }

    /// Index of the level nearest to `phase` (radians, any range) on the circle; 0 for NaN or infinity.
    pub fn nearest(&self, phase: f32) -> u16 {
        if !phase.is_finite() {
            return 0;
        }
        let tau = TAU as f32;
        let mut p = libm::fmodf(phase, tau);
        if p < 0.0 {
            p += tau;
        }
        if p >= tau {
            p = 0.0;
        }
        self.nearest_in_circle(p)
    }

    /// [`PhaseLevels::nearest`] for a phase already in [0, 2 pi) (what [`super::phase_of`] and
    /// [`super::phase_fast`] return): the same index, without the `fmod`; other values take the general
    /// path.
    #[inline]
    pub fn nearest_reduced(&self, phase: f32) -> u16 {
        if (0.0..TAU as f32).contains(&phase) { self.nearest_in_circle(phase) } else { self.nearest(phase) }
    }

    /// The nearest level of `p` in [0, 2 pi).
    #[inline]
    fn nearest_in_circle(&self, p: f32) -> u16 {
        let tau = TAU as f32;
        match &self.kind {
            Kind::Uniform { bits } => {
                let n = 1u32 << bits;
                let x = libm::roundf(p * (n as f32 / tau));
                ((x as u32) % n) as u16
            }
            Kind::Table { sorted, start, .. } => {
                // Boundaries ascend; the level owning p is the first whose upper boundary lies above p.
                // Below the last level's boundary wrapped past 2 pi, p belongs to the last level; above
                // every boundary (all below 2 pi), to the first level across 2 pi. The bucket's start
                // counts boundaries known to be <= p; the scan steps past the rest (the same index as a
                // bisection of the whole table).
                let mut k = start[bucket(p)] as usize;
                while sorted.get(k).is_some_and(|s| s.upper <= p) {
                    k += 1;
                }
                let (first, last) = match (sorted.first(), sorted.last()) {
                    (Some(f), Some(l)) => (f, l),
                    _ => return 0,
                };
                if k == 0 && last.upper >= tau && p < last.upper - tau {
                    last.index
                } else {
                    sorted.get(k).map_or(first.index, |s| s.index)
                }
            }
        }
    }
}
