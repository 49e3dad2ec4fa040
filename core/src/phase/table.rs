//! Unit phasors of phase indices, by table lookup.
//!
//! Resolution: the table has [`PHASOR_ENTRIES`] = 1024 entries, selected by the top 10 bits of the 16-bit
//! index rounded to nearest ([`table_entry`]), so the phasor's phase is a multiple of 2 pi / 1024 =
//! 6.1e-3 rad. Against the 16-bit index that is at most 3.1e-3 rad off (1.8e-3 rad RMS). That is enough:
//! 4-bit SLM levels are 0.39 rad apart (the error is 1/127 of a step) and 8-bit levels 0.025 rad (1/8 of a
//! step), and an RMS phase error far below 0.01 rad is invisible (docs/DESIGN.md section 4). The error is also not
//! an error of the hologram: the pipeline's random phase *is* the table phase, and LAEs must be trained
//! against [`index_to_radians`]`(`[`table_entry`]`(i) << 6)`, the phase this table really applies.

use core::f64::consts::TAU;

use num_complex::Complex32;

/// Bits of the index the table uses.
pub const PHASOR_BITS: u32 = 10;
/// Table entries, 2^[`PHASOR_BITS`].
pub const PHASOR_ENTRIES: usize = 1 << PHASOR_BITS;

/// The table entry of a 16-bit phase index: its top [`PHASOR_BITS`] bits, rounded to nearest (wrapping
/// past the last entry to entry 0).
#[inline]
pub const fn table_entry(index: u16) -> usize {
    let shift = 16 - PHASOR_BITS;
    (((index as u32 + (1 << (shift - 1))) >> shift) as usize) & (PHASOR_ENTRIES - 1)
}

/// The phase of a 16-bit index, radians in [0, 2 pi).
#[inline]
pub fn index_to_radians(index: u16) -> f32 {
    (index as f64 * (TAU / 65536.0)) as f32
}

/// Unit phasors `exp(i 2 pi k / 1024)` in f32 and in Q1.15 (i16, value / 32768; +1 saturates to 32767).
/// 12 KiB; build once with [`PhasorTable::new`] (1024 f64 `sin`/`cos` calls) and share.
#[derive(Clone, Debug, PartialEq)]
pub struct PhasorTable {
    f32: [Complex32; PHASOR_ENTRIES],
    q15: [[i16; 2]; PHASOR_ENTRIES],
}

impl Default for PhasorTable {
    fn default() -> Self {
        PhasorTable::new()
    }
}

fn to_q15(v: f64) -> i16 {
    let q = libm::round(v * 32768.0);
    q.clamp(-32768.0, 32767.0) as i16
}

impl PhasorTable {
    /// Builds the table in f64 and rounds each entry once.
    pub fn new() -> Self {
        let mut f32 = [Complex32::new(0.0, 0.0); PHASOR_ENTRIES];
        let mut q15 = [[0i16; 2]; PHASOR_ENTRIES];
        for k in 0..PHASOR_ENTRIES {
            let (s, c) = libm::sincos(k as f64 * (TAU / PHASOR_ENTRIES as f64));
            f32[k] = Complex32::new(c as f32, s as f32);
            q15[k] = [to_q15(c), to_q15(s)];
        }
        PhasorTable { f32, q15 }
    }

    /// The f32 unit phasor of a 16-bit phase index.
    #[inline]
    pub fn phasor(&self, index: u16) -> Complex32 {
        self.f32[table_entry(index)]
    }

    /// The Q1.15 unit phasor `[re, im]` of a 16-bit phase index (|error| <= 2^-16 per component).
    #[inline]
    pub fn phasor_q15(&self, index: u16) -> [i16; 2] {
        self.q15[table_entry(index)]
    }

    /// The f32 entries.
    pub fn entries(&self) -> &[Complex32; PHASOR_ENTRIES] {
        &self.f32
    }
}
