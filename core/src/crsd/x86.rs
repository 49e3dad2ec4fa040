//! The Q4.12 1-D pass on x86-64 with SSE2 `pmaddwd` (baseline on every x86-64 CPU, so no runtime
//! detection), and AVX2 and AVX-512 VNNI twins that the prepared taps' [`Simd`] token selects.
//!
//! A Q4.12 sample is the i16 pair (re, im). `pmaddwd` multiplies eight i16 lanes pairwise and adds
//! neighbours into four i32 lanes, so with the tap broadcast as (tr, -ti) it gives `tr vr - ti vi` (the real
//! part) of four samples, and with (ti, tr) the imaginary part `ti vr + tr vi`: two instructions per tap
//! per four outputs. The result is bit-identical to the scalar [`super::pass_q`] with the i32 accumulator:
//! every product is exact, i32 addition wraps (the same modular sum in any order), and the caller only
//! comes here when the L1 bound keeps the true sum and its rounding constant inside i32 (so the scalar's
//! saturating add never saturates). Taps with `ti = -32768` (whose negation has no i16) stay scalar.
//! With AVX-512 VNNI (`Isa::Avx512Vnni`) `vpdpwssd` fuses the multiply and both adds: sixteen samples per
//! instruction pair per tap.

#![allow(unsafe_code)] // SIMD intrinsics; every block states why it is sound

use core::arch::x86_64::*;

use num_complex::Complex;

use super::{Isa, Pass, Q12Sample, Simd};
use crate::kernel::MAX_K;

/// Whether these taps can take the vector path (every `-ti` representable).
pub(super) fn taps_fit(taps: &[Complex<i16>]) -> bool {
    taps.iter().all(|t| t.im != i16::MIN)
}

/// The `k` tap pairs as i32 words: (tr, -ti) for the real part and (ti, tr) for the imaginary part, low half
/// first (the order of re, im in memory).
struct TapWords {
    re: [i32; MAX_K],
    im: [i32; MAX_K],
    k: usize,
}

impl TapWords {
    fn new(taps: &[Complex<i16>]) -> TapWords {
        let mut t = TapWords { re: [0; MAX_K], im: [0; MAX_K], k: taps.len().min(MAX_K) };
        for (i, c) in taps.iter().enumerate().take(MAX_K) {
            let pack = |lo: i16, hi: i16| (lo as u16 as u32 | ((hi as u16 as u32) << 16)) as i32;
            t.re[i] = pack(c.re, -c.im);
            t.im[i] = pack(c.im, c.re);
        }
        t
    }

    /// Both words of every tap in every lane of `V` (`set1`), for the vector passes of each width.
    #[inline(always)]
    fn broadcast<V: Copy>(&self, zero: V, set1: impl Fn(i32) -> V) -> ([V; MAX_K], [V; MAX_K]) {
        let (mut re, mut im) = ([zero; MAX_K], [zero; MAX_K]);
        for i in 0..self.k {
            re[i] = set1(self.re[i]);
            im[i] = set1(self.im[i]);
        }
        (re, im)
    }
}

/// `out[y][x] = sum_i taps[i] in[y * in_row + x + i * step]` over the `w x h` output of `g`, i32 accumulator,
/// into Q4.12 with rounding and saturation; returns the saturated components. The caller has checked the
/// lengths, the L1 bound and [`taps_fit`]. The vector pass of `simd` covers the columns up to the last full
/// vector; the rest of each row is the scalar [`super::pass_q`] over that narrow strip (the same arithmetic).
pub(super) fn pass(simd: Simd, taps: &[Complex<i16>], input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> u32 {
    let k = taps.len();
    assert!((1..=MAX_K).contains(&k) && taps_fit(taps));
    let Pass { in_row, step, w, h } = g;
    if h == 0 || w == 0 {
        return 0;
    }
    // Every read below is at most this index: the last output's last tap.
    let last = (h - 1) * in_row + (w - 1) + (k - 1) * step;
    assert!(last < input.len() && w * h <= output.len());
    let tw = TapWords::new(taps);
    let (mut sat, full) = match simd.isa() {
        // SAFETY: a `Simd` of this level is made only where the CPU has AVX-512F, BW, DQ, VL and VNNI
        // (`Simd::detect`, or the caller's promise to `Simd::assume`); the bounds are asserted above.
        Isa::Avx512Vnni => unsafe { pass_avx512(&tw, input, g, output) },
        // SAFETY: as above, with AVX2.
        Isa::Avx2 => unsafe { pass_avx2(&tw, input, g, output) },
        // SAFETY: SSE2 is part of x86-64; the bounds are asserted above.
        Isa::Base => unsafe { pass_sse2(&tw, input, g, output) },
    };
    if full < w {
        let tail = Pass { w: w - full, h: 1, ..g };
        for y in 0..h {
            let o = y * w + full;
            sat += super::pass_q::<i32>(taps, &input[y * in_row + full..], tail, &mut output[o..o + tail.w]);
        }
    }
    sat
}

/// Saturated lanes of four i32 values: those that differ from their own low 16 bits sign-extended.
#[inline(always)]
unsafe fn sat_count_128(v: __m128i) -> u32 {
    // SAFETY: register operations only.
    unsafe {
        let ext = _mm_srai_epi32(_mm_slli_epi32(v, 16), 16);
        let same = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(ext, v))) as u32;
        4 - same.count_ones()
    }
}

/// [`sat_count_128`] for eight lanes.
#[target_feature(enable = "avx2")]
#[inline]
fn sat_count_256(v: __m256i) -> u32 {
    let ext = _mm256_srai_epi32(_mm256_slli_epi32(v, 16), 16);
    let same = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(ext, v))) as u32;
    8 - same.count_ones()
}

/// The `pmaddwd` pass of one vector width over the full vectors of each row; returns the saturated
/// components and the columns covered (the caller does the rest). SSE2 and AVX2 run the same loop on
/// `__m128i` (four samples) and `__m256i` (eight): only the intrinsics' names differ, which a generic over
/// the vector type cannot express. `unpack` and `packs` work per 128-bit lane, so with AVX2 the interleaved
/// order comes out lane by lane, which is the memory order: lane 0 holds samples 0..4, lane 1 samples 4..8.
macro_rules! madd_pass {
    (
        $(#[$attr:meta])* $name:ident, $lanes:literal, $v:ty, $zero:ident, $set1:ident, $load:ident, $store:ident,
        $add:ident, $madd:ident, $srai:ident, $unpacklo:ident, $unpackhi:ident, $packs:ident, $sat_count:ident
    ) => {
        $(#[$attr])*
        unsafe fn $name(tw: &TapWords, input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> (u32, usize) {
            // SAFETY: the callers checked every index against the slices (see `pass`).
            unsafe {
                let Pass { in_row, step, w, h } = g;
                let (vre, vim) = tw.broadcast($zero(), |t| $set1(t));
                let round = $set1(1 << 14);
                let src = input.as_ptr() as *const i32;
                let dst = output.as_mut_ptr() as *mut i32;
                let mut sat = 0u32;
                let full = w / $lanes * $lanes;
                for y in 0..h {
                    let row = y * in_row;
                    let mut x = 0;
                    while x < full {
                        let (mut ar, mut ai) = ($zero(), $zero());
                        let mut p = src.add(row + x);
                        for i in 0..tw.k {
                            let v = $load(p as *const $v);
                            ar = $add(ar, $madd(v, vre[i]));
                            ai = $add(ai, $madd(v, vim[i]));
                            p = p.add(step);
                        }
                        let ar = $srai($add(ar, round), 15);
                        let ai = $srai($add(ai, round), 15);
                        sat += $sat_count(ar) + $sat_count(ai);
                        let lo = $unpacklo(ar, ai);
                        let hi = $unpackhi(ar, ai);
                        $store(dst.add(y * w + x) as *mut $v, $packs(lo, hi));
                        x += $lanes;
                    }
                }
                (sat, full)
            }
        }
    };
}

madd_pass!(
    pass_sse2,
    4,
    __m128i,
    _mm_setzero_si128,
    _mm_set1_epi32,
    _mm_loadu_si128,
    _mm_storeu_si128,
    _mm_add_epi32,
    _mm_madd_epi16,
    _mm_srai_epi32,
    _mm_unpacklo_epi32,
    _mm_unpackhi_epi32,
    _mm_packs_epi32,
    sat_count_128
);
madd_pass!(
    #[target_feature(enable = "avx2")]
    pass_avx2,
    8,
    __m256i,
    _mm256_setzero_si256,
    _mm256_set1_epi32,
    _mm256_loadu_si256,
    _mm256_storeu_si256,
    _mm256_add_epi32,
    _mm256_madd_epi16,
    _mm256_srai_epi32,
    _mm256_unpacklo_epi32,
    _mm256_unpackhi_epi32,
    _mm256_packs_epi32,
    sat_count_256
);

/// The AVX-512 pass over the full vectors of each row (returns as [`madd_pass`]'s): the accumulators start
/// at the rounding constant (the same modular sum as adding it last), one `vpdpwssd` per tap and component.
/// Four blocks of sixteen outputs run side by side: each accumulator is a chain of K dependent `vpdpwssd`
/// (latency ~5 cycles), so eight independent chains keep the multiplier busy where two would leave it waiting.
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
unsafe fn pass_avx512(tw: &TapWords, input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> (u32, usize) {
    // SAFETY: the callers checked every index against the slices (see `pass`).
    unsafe {
        let Pass { in_row, step, w, h } = g;
        let (vre, vim) = tw.broadcast(_mm512_setzero_si512(), |t| _mm512_set1_epi32(t));
        let (vre, vim) = (&vre[..tw.k], &vim[..tw.k]);
        let src = input.as_ptr() as *const i32;
        let dst = output.as_mut_ptr() as *mut i32;
        let mut sat = 0u32;
        let (wide, full) = (w / 64 * 64, w / 16 * 16);
        for y in 0..h {
            let (row, mut x) = (y * in_row, 0);
            while x < wide {
                sat += block_avx512::<4>(vre, vim, src.add(row + x), step, dst.add(y * w + x));
                x += 64;
            }
            while x < full {
                sat += block_avx512::<1>(vre, vim, src.add(row + x), step, dst.add(y * w + x));
                x += 16;
            }
        }
        (sat, full)
    }
}
/// `N` blocks of sixteen outputs from `src` (tap `i` at `src + i step`, block `b` at `src + 16 b`) into
/// `dst`; returns the saturated components.
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
#[inline]
unsafe fn block_avx512<const N: usize>(
    vre: &[__m512i],
    vim: &[__m512i],
    src: *const i32,
    step: usize,
    dst: *mut i32,
) -> u32 {
    // SAFETY: `pass_avx512` only passes blocks inside the bounds `pass` asserted.
    unsafe {
        let round = _mm512_set1_epi32(1 << 14);
        let (mut ar, mut ai) = ([round; N], [round; N]);
        let mut p = src;
        for (tr, ti) in vre.iter().zip(vim) {
            for b in 0..N {
                let v = _mm512_loadu_si512(p.add(16 * b) as *const __m512i);
                ar[b] = _mm512_dpwssd_epi32(ar[b], v, *tr);
                ai[b] = _mm512_dpwssd_epi32(ai[b], v, *ti);
            }
            p = p.add(step);
        }
        let mut sat = 0u32;
        for b in 0..N {
            let r = _mm512_srai_epi32(ar[b], 15);
            let i = _mm512_srai_epi32(ai[b], 15);
            let ext_r = _mm512_srai_epi32(_mm512_slli_epi32(r, 16), 16);
            let ext_i = _mm512_srai_epi32(_mm512_slli_epi32(i, 16), 16);
            sat += (_mm512_cmpneq_epi32_mask(ext_r, r) as u32).count_ones()
                + (_mm512_cmpneq_epi32_mask(ext_i, i) as u32).count_ones();
            // Per 128-bit lane, as in the AVX2 pass: lane j holds samples 4j..4j + 4 in memory order.
            let lo = _mm512_unpacklo_epi32(r, i);
            let hi = _mm512_unpackhi_epi32(r, i);
            _mm512_storeu_si512(dst.add(16 * b) as *mut __m512i, _mm512_packs_epi32(lo, hi));
        }
        sat
    }
}
