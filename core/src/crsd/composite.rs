//! Occlusion compositing of a whole row: the scalar loop every arithmetic has, and the Q4.12 row that
//! works in wide lanes instead of one branchy pixel at a time.
//!
//! The scalar loop ([`composite_row_scalar`]) clamps each alpha, skips the transparent pixels, hashes the
//! pixel's phase index ([`RandomPhase::index_in`]), looks its phasor up and calls [`CrsdArith::blend`].
//! The Q4.12 row ([`composite_row_q12`]) does the same arithmetic as [`super::Q12::blend_q12`] in blocks of
//! [`BLOCK`] pixels, each stage a loop without branches that the compiler vectorises (x86-64: AVX-512 or
//! AVX2 where the taps' [`super::Simd`] token selects them, else SSE2): the hashes and
//! the phasor gather, then the blend. It gives the same bits and the same saturation count, because:
//! - a transparent pixel (clamped alpha 0) blended anyway is unchanged and unsaturated: `a30 = 0`, the
//!   emission is `finite * 0 = +-0`, so the sum is `u 2^30 + 2^29`, and `>> 30` gives `u` back;
//! - the i64 sum `u (2^30 - a30) + e + 2^29` is evaluated in f64, where it is exact: with the emission
//!   first clamped to `+-2^50` (NaN to 0, as `as i64` does), every term is an integer below 2^51 in
//!   magnitude, and a clamped emission saturates the sample exactly as the unclamped one does (the
//!   sample is then at least `2^20 - 2^15 - 1 > 32767` steps away from 0);
//! - `trunc` of the f32 emission is exact through i32 for `|x| < 2^23`, and every f32 at or above 2^23
//!   is already an integer; the floor of `sum / 2^30` (exact: a power of two, below 2^21) is the i32
//!   truncation minus one where that truncation lies above the quotient, which is the arithmetic shift.
//!
//! Blocks whose pixels are all transparent are skipped whole (the scalar loop skips each such pixel).

use num_complex::{Complex, Complex32};

use super::{CrsdArith, Q12Sample};
use crate::phase::{PhasorTable, RandomPhase, table_entry};

/// Pixels per block of the Q4.12 row: a multiple of every vector width, small enough that a partly
/// covered row still skips most of its transparent stretches.
pub const BLOCK: usize = 32;

/// One row of a layer's source, as [`crate::pipeline::SourceRow`] fills it: per pixel the emission
/// amplitude, the alpha, and the LAE scale and bias (`None`: scale 1, bias 0).
#[derive(Clone, Copy, Debug)]
pub struct RowSource<'a> {
    /// Emission amplitude per pixel.
    pub amplitude: &'a [f32],
    /// Alpha per pixel (clamped to [0, 1] here; non-finite counts as 0).
    pub alpha: &'a [f32],
    /// LAE scale and bias per pixel.
    pub lae: Option<(&'a [f32], &'a [f32])>,
}

impl<'a> RowSource<'a> {
    /// Pixels every slice holds (the row is cut to the shortest, so nothing indexes past a slice).
    fn len(&self) -> usize {
        let n = self.amplitude.len().min(self.alpha.len());
        match self.lae {
            Some((s, b)) => n.min(s.len()).min(b.len()),
            None => n,
        }
    }

    /// Pixels `from..to` of the row (clamped to its length): a tile-periodic phase composites a row one
    /// period at a time, each piece's phase counter starting at 0.
    pub fn cut(&self, from: usize, to: usize) -> RowSource<'a> {
        let to = to.min(self.len());
        let from = from.min(to);
        RowSource {
            amplitude: &self.amplitude[from..to],
            alpha: &self.alpha[from..to],
            lae: self.lae.map(|(s, b)| (&s[from..to], &b[from..to])),
        }
    }
}

/// The clamp of the compositing: alpha in [0, 1], non-finite alpha is 0 (transparent).
#[inline(always)]
pub(super) fn clamp_alpha(a: f32) -> f32 {
    if a.is_finite() { a.clamp(0.0, 1.0) } else { 0.0 }
}

/// The scalar row: `out[x] = C::blend(out[x], a, amp, lae, phasor(index_in(key, x, y)))` for every pixel
/// with clamped alpha above 0, over the first `min(out.len(), row's length)` pixels; returns the
/// saturated samples.
pub fn composite_row_scalar<C: CrsdArith + ?Sized>(
    out: &mut [C::Sample],
    row: RowSource<'_>,
    key: u64,
    y: u32,
    table: &PhasorTable,
) -> u32 {
    let n = out.len().min(row.len());
    let mut sat = 0u32;
    for (x, v) in out.iter_mut().enumerate().take(n) {
        let a = clamp_alpha(row.alpha[x]);
        if a == 0.0 {
            continue;
        }
        let lae = row.lae.map(|(s, b)| (s[x], b[x]));
        let p = table.phasor(RandomPhase::index_in(key, x as u32, y));
        let (b, s) = C::blend(*v, a, row.amplitude[x], lae, p);
        *v = b;
        sat += s as u32;
    }
    sat
}

/// The Q4.12 row, bit-identical to [`composite_row_scalar`]`::<Q12>` (module docs): the fastest body the
/// switches allow on x86-64; the scalar loop elsewhere (the Cortex-M4F has no f64 unit).
pub fn composite_row_q12(
    out: &mut [Q12Sample],
    row: RowSource<'_>,
    key: u64,
    y: u32,
    table: &PhasorTable,
    simd: super::Simd,
) -> u32 {
    #[cfg(rph_x86_simd)]
    {
        use super::Isa;
        match simd.isa() {
            // SAFETY: a `Simd` of this level is made only where the CPU has AVX-512F, BW, DQ, VL and VNNI.
            #[allow(unsafe_code)]
            Isa::Avx512Vnni => unsafe { row_avx512(out, row, key, y, table) },
            // SAFETY: a `Simd` of this level is made only where the CPU has AVX2.
            #[allow(unsafe_code)]
            Isa::Avx2 => unsafe { row_avx2(out, row, key, y, table) },
            Isa::Base => row_blocks(out, row, key, y, table),
        }
    }
    #[cfg(not(rph_x86_simd))]
    {
        let _ = simd;
        composite_row_scalar::<super::Q12>(out, row, key, y, table)
    }
}

/// The block body compiled for AVX-512 (8 x u64 hashes with `vpmullq`, 16 x f32, 8 x f64 lanes).
#[cfg(rph_x86_simd)]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl")]
fn row_avx512(out: &mut [Q12Sample], row: RowSource<'_>, key: u64, y: u32, table: &PhasorTable) -> u32 {
    row_blocks(out, row, key, y, table)
}

/// The block body compiled for AVX2.
#[cfg(rph_x86_simd)]
#[target_feature(enable = "avx2")]
fn row_avx2(out: &mut [Q12Sample], row: RowSource<'_>, key: u64, y: u32, table: &PhasorTable) -> u32 {
    row_blocks(out, row, key, y, table)
}

/// The row in blocks of [`BLOCK`] pixels (the last one shorter), with or without LAE.
#[inline(always)]
#[cfg_attr(not(rph_x86_simd), allow(dead_code))]
pub(super) fn row_blocks(out: &mut [Q12Sample], row: RowSource<'_>, key: u64, y: u32, table: &PhasorTable) -> u32 {
    let n = out.len().min(row.len());
    let mut sat = 0u32;
    let mut x0 = 0usize;
    while x0 < n {
        let m = BLOCK.min(n - x0);
        let o = &mut out[x0..x0 + m];
        let alpha = &row.alpha[x0..x0 + m];
        let amp = &row.amplitude[x0..x0 + m];
        sat += match row.lae {
            Some((s, b)) => block::<true>(o, alpha, amp, &s[x0..x0 + m], &b[x0..x0 + m], key, x0 as u32, y, table),
            None => block::<false>(o, alpha, amp, amp, amp, key, x0 as u32, y, table),
        };
        x0 += m;
    }
    sat
}

/// `2^30`, the alpha scale of [`super::Q12::blend_q12`].
const ONE30: f32 = 1_073_741_824.0;
/// `2^42`: Q4.12 steps times `2^30`.
const E42: f32 = 4_398_046_511_104.0;
/// Emissions are clamped to this (module docs).
const E_CLAMP: f32 = 1_125_899_906_842_624.0; // 2^50
/// Every f32 of at least this magnitude is an integer.
const F32_INT: f32 = 8_388_608.0; // 2^23

/// `trunc(x)` as `as i64` would give it, with NaN as 0 and the magnitude clamped to 2^50, in f64 (exact).
#[inline(always)]
fn trunc_emission(x: f32) -> f64 {
    let x = if x.is_nan() { 0.0 } else { x.clamp(-E_CLAMP, E_CLAMP) };
    if x < F32_INT && x > -F32_INT {
        #[allow(unsafe_code)]
        // SAFETY: |x| < 2^23, so its truncation is representable in i32.
        let t = unsafe { x.to_int_unchecked::<i32>() };
        t as f64
    } else {
        x as f64
    }
}

/// One component: `floor(sum / 2^30)` saturated to i16, from the exact f64 sum; `true` if saturated.
#[inline(always)]
fn finish(sum: f64) -> (i16, bool) {
    let q = sum * (1.0 / 1_073_741_824.0);
    #[allow(unsafe_code)]
    // SAFETY: |sum| <= 2^45 + 2^50 + 2^29, so |q| < 2^21: representable in i32.
    let t = unsafe { q.to_int_unchecked::<i32>() };
    let f = t - ((t as f64) > q) as i32;
    (f.clamp(i16::MIN as i32, i16::MAX as i32) as i16, !(i16::MIN as i32..=i16::MAX as i32).contains(&f))
}

/// One block of at most [`BLOCK`] pixels starting at column `x0` (`LAE`: `s`, `b` are the LAE slices;
/// else they are ignored). Every slice has the block's length.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block<const LAE: bool>(
    out: &mut [Q12Sample],
    alpha: &[f32],
    amp: &[f32],
    s: &[f32],
    b: &[f32],
    key: u64,
    x0: u32,
    y: u32,
    table: &PhasorTable,
) -> u32 {
    let m = out.len();
    let (alpha, amp, s, b) = (&alpha[..m], &amp[..m], &s[..m], &b[..m]);
    let mut a = [0f32; BLOCK];
    let mut any = false;
    for (d, &v) in a.iter_mut().zip(alpha) {
        *d = clamp_alpha(v);
        any |= *d != 0.0;
    }
    if !any {
        return 0;
    }
    // The phasors: hashes, table entries, gathers.
    let entries = table.entries();
    let (mut pr, mut pi) = ([0f32; BLOCK], [0f32; BLOCK]);
    for (i, (r, im)) in pr.iter_mut().zip(pi.iter_mut()).enumerate().take(m) {
        let p: Complex32 = entries[table_entry(RandomPhase::index_in(key, x0 + i as u32, y))];
        *r = p.re;
        *im = p.im;
    }
    // The blend, [`super::Q12::blend_q12`]'s operations in the same order.
    let mut sat = 0u32;
    for i in 0..m {
        let a = a[i];
        let mut e = amp[i];
        if LAE {
            e = s[i] * e + b[i];
        }
        if !e.is_finite() {
            e = 0.0;
        }
        #[allow(unsafe_code)]
        // SAFETY: a is in [0, 1], so a 2^30 is in [0, 2^30]: representable in i32.
        let a30 = unsafe { (a * ONE30).to_int_unchecked::<i32>() };
        let keep = ((1i32 << 30) - a30) as f64;
        let k = e * a * E42;
        let (er, ei) = (trunc_emission(k * pr[i]), trunc_emission(k * pi[i]));
        let u = out[i];
        let (re, sr) = finish(u.re as f64 * keep + er + 536_870_912.0);
        let (im, si) = finish(u.im as f64 * keep + ei + 536_870_912.0);
        out[i] = Complex::new(re, im);
        sat += (sr | si) as u32;
    }
    sat
}

/// The scalar blend the row must equal, for the tests: `Q12::blend_q12`.
#[cfg(test)]
pub(super) fn scalar_q12(out: &mut [Q12Sample], row: RowSource<'_>, key: u64, y: u32, table: &PhasorTable) -> u32 {
    composite_row_scalar::<super::Q12>(out, row, key, y, table)
}
