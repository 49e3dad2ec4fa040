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

use super::{Isa, Q12Sample, Simd};
use crate::kernel::MAX_K;

/// Whether these taps can take the vector path (every `-ti` representable).
pub(super) fn taps_fit(taps: &[Complex<i16>]) -> bool {
    taps.iter().all(|t| t.im != i16::MIN)
}

/// The tap pairs as i32 words: (tr, -ti) for the real part and (ti, tr) for the imaginary part, low half
/// first (the order of re, im in memory).
fn tap_words(taps: &[Complex<i16>]) -> ([i32; MAX_K], [i32; MAX_K]) {
    let mut re = [0i32; MAX_K];
    let mut im = [0i32; MAX_K];
    for (i, t) in taps.iter().enumerate().take(MAX_K) {
        let pack = |lo: i16, hi: i16| (lo as u16 as u32 | ((hi as u16 as u32) << 16)) as i32;
        re[i] = pack(t.re, -t.im);
        im[i] = pack(t.im, t.re);
    }
    (re, im)
}

/// Scalar output of one sample (the columns past the last full vector), the same arithmetic as the
/// scalar pass with the i32 accumulator.
#[inline(always)]
fn scalar_one(taps: &[Complex<i16>], input: &[Q12Sample], base: usize, step: usize) -> (Q12Sample, u32) {
    let (mut re, mut im) = (0i32, 0i32);
    for (i, t) in taps.iter().enumerate() {
        let v = input[base + i * step];
        let (tr, ti, vr, vi) = (t.re as i32, t.im as i32, v.re as i32, v.im as i32);
        re = re.wrapping_add(tr * vr).wrapping_add(-(ti * vi));
        im = im.wrapping_add(tr * vi).wrapping_add(ti * vr);
    }
    let (r, sr) = super::sat16(re.saturating_add(1 << 14) >> 15);
    let (i, si) = super::sat16(im.saturating_add(1 << 14) >> 15);
    (Complex::new(r, i), sr as u32 + si as u32)
}

/// `out[y][x] = sum_i taps[i] in[y * in_row + x + i * step]` over a `w x h` output, i32 accumulator, into
/// Q4.12 with rounding and saturation; returns the saturated components. The caller has checked the
/// lengths, the L1 bound and [`taps_fit`].
#[allow(clippy::too_many_arguments)]
pub(super) fn pass(
    simd: Simd,
    taps: &[Complex<i16>],
    input: &[Q12Sample],
    in_row: usize,
    step: usize,
    output: &mut [Q12Sample],
    w: usize,
    h: usize,
) -> u32 {
    let k = taps.len();
    assert!((1..=MAX_K).contains(&k) && taps_fit(taps));
    // Every read below is at most this index: the last output's last tap.
    if h == 0 || w == 0 {
        return 0;
    }
    let last = (h - 1) * in_row + (w - 1) + (k - 1) * step;
    assert!(last < input.len() && w * h <= output.len());
    let (tre, tim) = tap_words(taps);
    match simd.isa() {
        // SAFETY: a `Simd` of this level is made only where the CPU has AVX-512F, BW, DQ, VL and VNNI
        // (`Simd::detect`, or the caller's promise to `Simd::assume`); the bounds are asserted above.
        Isa::Avx512Vnni => unsafe { pass_avx512(taps, &tre[..k], &tim[..k], input, in_row, step, output, w, h) },
        // SAFETY: as above, with AVX2.
        Isa::Avx2 => unsafe { pass_avx2(taps, &tre[..k], &tim[..k], input, in_row, step, output, w, h) },
        // SAFETY: SSE2 is part of x86-64; the bounds are asserted above.
        Isa::Base => unsafe { pass_sse2(taps, &tre[..k], &tim[..k], input, in_row, step, output, w, h) },
    }
}

/// Saturated lanes of four i32 values: those that differ from their own low 16 bits sign-extended.
#[inline(always)]
unsafe fn sat_count_128(v: __m128i) -> u32 {
    // SAFETY: the callers checked every index against the slices (see `pass`).
    unsafe {
        let ext = _mm_srai_epi32(_mm_slli_epi32(v, 16), 16);
        let same = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(ext, v))) as u32;
        4 - same.count_ones()
    }
}

#[allow(clippy::too_many_arguments)]
unsafe fn pass_sse2(
    taps: &[Complex<i16>],
    tre: &[i32],
    tim: &[i32],
    input: &[Q12Sample],
    in_row: usize,
    step: usize,
    output: &mut [Q12Sample],
    w: usize,
    h: usize,
) -> u32 {
    // SAFETY: the callers checked every index against the slices (see `pass`).
    unsafe {
        let k = tre.len();
        let mut vre = [_mm_setzero_si128(); MAX_K];
        let mut vim = [_mm_setzero_si128(); MAX_K];
        for i in 0..k {
            vre[i] = _mm_set1_epi32(tre[i]);
            vim[i] = _mm_set1_epi32(tim[i]);
        }
        let round = _mm_set1_epi32(1 << 14);
        let src = input.as_ptr() as *const i32;
        let dst = output.as_mut_ptr() as *mut i32;
        let mut sat = 0u32;
        let full = w / 4 * 4;
        for y in 0..h {
            let row = y * in_row;
            let mut x = 0;
            while x < full {
                let (mut ar, mut ai) = (_mm_setzero_si128(), _mm_setzero_si128());
                let mut p = src.add(row + x);
                for i in 0..k {
                    let v = _mm_loadu_si128(p as *const __m128i);
                    ar = _mm_add_epi32(ar, _mm_madd_epi16(v, vre[i]));
                    ai = _mm_add_epi32(ai, _mm_madd_epi16(v, vim[i]));
                    p = p.add(step);
                }
                let ar = _mm_srai_epi32(_mm_add_epi32(ar, round), 15);
                let ai = _mm_srai_epi32(_mm_add_epi32(ai, round), 15);
                sat += sat_count_128(ar) + sat_count_128(ai);
                let lo = _mm_unpacklo_epi32(ar, ai);
                let hi = _mm_unpackhi_epi32(ar, ai);
                _mm_storeu_si128(dst.add(y * w + x) as *mut __m128i, _mm_packs_epi32(lo, hi));
                x += 4;
            }
            for x in full..w {
                let (v, s) = scalar_one(taps, input, row + x, step);
                output[y * w + x] = v;
                sat += s;
            }
        }
        sat
    }
}

#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn pass_avx2(
    taps: &[Complex<i16>],
    tre: &[i32],
    tim: &[i32],
    input: &[Q12Sample],
    in_row: usize,
    step: usize,
    output: &mut [Q12Sample],
    w: usize,
    h: usize,
) -> u32 {
    // SAFETY: the callers checked every index against the slices (see `pass`).
    unsafe {
        let k = tre.len();
        let mut vre = [_mm256_setzero_si256(); MAX_K];
        let mut vim = [_mm256_setzero_si256(); MAX_K];
        for i in 0..k {
            vre[i] = _mm256_set1_epi32(tre[i]);
            vim[i] = _mm256_set1_epi32(tim[i]);
        }
        let round = _mm256_set1_epi32(1 << 14);
        let src = input.as_ptr() as *const i32;
        let dst = output.as_mut_ptr() as *mut i32;
        let mut sat = 0u32;
        let full = w / 8 * 8;
        for y in 0..h {
            let row = y * in_row;
            let mut x = 0;
            while x < full {
                let (mut ar, mut ai) = (_mm256_setzero_si256(), _mm256_setzero_si256());
                let mut p = src.add(row + x);
                for i in 0..k {
                    let v = _mm256_loadu_si256(p as *const __m256i);
                    ar = _mm256_add_epi32(ar, _mm256_madd_epi16(v, vre[i]));
                    ai = _mm256_add_epi32(ai, _mm256_madd_epi16(v, vim[i]));
                    p = p.add(step);
                }
                let ar = _mm256_srai_epi32(_mm256_add_epi32(ar, round), 15);
                let ai = _mm256_srai_epi32(_mm256_add_epi32(ai, round), 15);
                let ext_r = _mm256_srai_epi32(_mm256_slli_epi32(ar, 16), 16);
                let ext_i = _mm256_srai_epi32(_mm256_slli_epi32(ai, 16), 16);
                let same_r = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(ext_r, ar))) as u32;
                let same_i = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(ext_i, ai))) as u32;
                sat += 16 - same_r.count_ones() - same_i.count_ones();
                // unpack/packs work per 128-bit lane, so the interleaved order comes out lane by lane, which is
                // the memory order: lane 0 holds samples 0..4, lane 1 samples 4..8.
                let lo = _mm256_unpacklo_epi32(ar, ai);
                let hi = _mm256_unpackhi_epi32(ar, ai);
                _mm256_storeu_si256(dst.add(y * w + x) as *mut __m256i, _mm256_packs_epi32(lo, hi));
                x += 8;
            }
            for x in full..w {
                let (v, s) = scalar_one(taps, input, row + x, step);
                output[y * w + x] = v;
                sat += s;
            }
        }
        sat
    }
}

/// The AVX-512 pass: the accumulators start at the rounding constant (the same modular sum as adding it
/// last), one `vpdpwssd` per tap and component. Four blocks of sixteen outputs run side by side: each
/// accumulator is a chain of K dependent `vpdpwssd` (latency ~5 cycles), so eight independent chains keep
/// the multiplier busy where two would leave it waiting.
#[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
#[allow(clippy::too_many_arguments)]
unsafe fn pass_avx512(
    taps: &[Complex<i16>],
    tre: &[i32],
    tim: &[i32],
    input: &[Q12Sample],
    in_row: usize,
    step: usize,
    output: &mut [Q12Sample],
    w: usize,
    h: usize,
) -> u32 {
    // SAFETY: the callers checked every index against the slices (see `pass`).
    unsafe {
        let k = tre.len();
        let mut vre = [_mm512_setzero_si512(); MAX_K];
        let mut vim = [_mm512_setzero_si512(); MAX_K];
        for i in 0..k {
            vre[i] = _mm512_set1_epi32(tre[i]);
            vim[i] = _mm512_set1_epi32(tim[i]);
        }
        let (vre, vim) = (&vre[..k], &vim[..k]);
        let src = input.as_ptr() as *const i32;
        let dst = output.as_mut_ptr() as *mut i32;
        let mut sat = 0u32;
        let (wide, full) = (w / 64 * 64, w / 16 * 16);
        for y in 0..h {
            let row = y * in_row;
            let mut x = 0;
            while x < wide {
                sat += block_avx512::<4>(vre, vim, src.add(row + x), step, dst.add(y * w + x));
                x += 64;
            }
            while x < full {
                sat += block_avx512::<1>(vre, vim, src.add(row + x), step, dst.add(y * w + x));
                x += 16;
            }
            for x in full..w {
                let (v, s) = scalar_one(taps, input, row + x, step);
                output[y * w + x] = v;
                sat += s;
            }
        }
        sat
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
