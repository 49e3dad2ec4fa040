//! C-RSD: one propagation step as a K x K complex convolution of a tile, in fixed point or f32.
//!
//! A step reads an input tile of `(w + K - 1) x (h + K - 1)` samples (a halo of `r = (K - 1) / 2` on every
//! side, row-major, no padding between rows) and writes a `w x h` output tile:
//! `out(x, y) = sum_{dx, dy in -r..=r} tap(dx, dy) in(x + r - dx, y + r - dy)` (a true convolution; the
//! designed kernels are symmetric, so it is also a correlation). The separable step runs the 1-D kernel
//! along rows into a caller-provided `w x (h + K - 1)` scratch buffer, then along columns, strip by strip
//! ([`STRIP`] output rows: the scratch rows a strip needs stay in cache between the two passes).
//!
//! [`CrsdArith`] makes the pipeline generic over the arithmetic:
//! - [`Q12`]: the field is `Complex<i16>` in Q4.12 (re and im interleaved, `#[repr(C)]` order re, im;
//!   |re|, |im| < 8), the taps Q1.15, products i32, accumulated in i32 where that cannot overflow for any
//!   input (else in i64; see [`TapsQ15::uses_wide_accumulator`]), rounded to nearest (add 2^14, arithmetic
//!   shift right by 15) and stored with saturation; [`StepStats::saturated`] counts the saturated
//!   components (intermediate scratch stores included).
//! - [`F32`]: the same interface on `Complex<f32>` samples and taps, f32 accumulation.
//!
//! Accumulator bound (Q4.12 field, Q1.15 taps): a real output component is
//! `sum_t (tr_t xr_t - ti_t xi_t)` (or `tr xi + ti xr`) on raw integers with |x| <= 2^15, so
//! `|acc| <= 2^15 sum_t (|tr_t| + |ti_t|)`; with the rounding constant the i32 accumulator is safe iff
//! `2^15 L + 2^14 <= 2^31 - 1`, `L = sum_t (|tr_t| + |ti_t|)` in raw Q1.15 units, i.e. `L < 2` in real units
//! (2-D: over the K^2 taps; separable: per pass over the K taps). [`F32`] and the bound are checked in the
//! tests; designed kernels at 0.25 mm are below it for separable passes and for 2-D up to moderate K.
//! The generic and x86 passes take no shortcut on the symmetry: folding `x[k] + x[-k]` needs 17 bits, more
//! than the i16 lanes of `pmaddwd`. The Cortex-M4 DSP step (`arm_dsp.rs`) does fold, where it can prove the
//! 16-bit pre-add cannot wrap (every input component in [-8192, 8191]); otherwise it runs the generic step.
//!
//! On x86-64 the i32-accumulator separable passes run as `pmaddwd` (`x86.rs`: SSE2, or AVX2 and
//! AVX-512 VNNI where the prepared taps' [`Simd`] token says the CPU has them), bit-identical to the scalar passes here. On bare-metal ARM, `Q12Dsp` (= `Q12` with the DSP
//! separable step, `arm_dsp.rs`) is bit-identical too; every other target runs the scalar passes.
//!
//! The pipeline's two other per-pixel jobs live here too, because they are arithmetic-specific:
//! compositing a source row over a field row ([`CrsdArith::composite_row`]; for [`Q12`] a row in wide
//! lanes, `composite.rs`) and the separable step written into its own input tile
//! ([`CrsdArith::step_separable_in_place`], no output buffer and no copy). Both give the same bits as the
//! per-pixel blend and the step into a buffer.

#[cfg(any(test, rph_arm_dsp))]
mod arm_dsp;
mod composite;
#[cfg(test)]
mod tests;
#[cfg(rph_x86_simd)]
mod x86;

mod simd;

pub use composite::{RowSource, composite_row_q12, composite_row_scalar};
pub use simd::{Isa, Simd};

#[cfg(rph_arm_dsp)]
pub use arm_dsp::{Q12Dsp, step_separable_q12_dsp};

use core::fmt;

use num_complex::{Complex, Complex32, Complex64};

use crate::error::LengthError;
use crate::kernel::{Kernel, MAX_K, q15_bits};
use crate::phase::PhasorTable;

/// One Q4.12 field sample: re and im as raw i16 bits (value = bits / 4096).
pub type Q12Sample = Complex<i16>;

/// Q4.12 scale: 2^12.
pub const Q12_ONE: f64 = 4096.0;

/// Converts an f64 value to Q4.12 bits, rounding to nearest and saturating; `true` if it saturated
/// (NaN gives 0 and counts as saturated).
pub fn q12_bits(v: f64) -> (i16, bool) {
    let x = libm::round(v * Q12_ONE);
    if x.is_nan() {
        (0, true)
    } else if x > 32767.0 {
        (32767, true)
    } else if x < -32768.0 {
        (-32768, true)
    } else {
        (x as i16, false)
    }
}

/// Counters of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Output (and scratch) components clamped to the sample range.
    pub saturated: u32,
}

/// Why a step refused its buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrsdError {
    /// A tile or the scratch has the wrong length: the input tile must hold exactly
    /// `(w + K - 1) x (h + K - 1)` samples, the output tile `w x h`, the scratch at least `w x (h + K - 1)`.
    Length(LengthError),
    /// A separable step was asked of a 2-D kernel.
    NotSeparable,
    /// The tile size overflows `usize`.
    TooLarge,
}

impl fmt::Display for CrsdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CrsdError::Length(e) => write!(f, "{e}"),
            CrsdError::NotSeparable => write!(f, "the kernel is not separable"),
            CrsdError::TooLarge => write!(f, "tile size overflows"),
        }
    }
}

impl core::error::Error for CrsdError {}

/// Input, scratch and output lengths of a `w x h` tile with a K x K kernel.
pub fn tile_lengths(k: usize, width: usize, height: usize) -> Result<(usize, usize, usize), CrsdError> {
    let halo = k.saturating_sub(1);
    let iw = width.checked_add(halo).ok_or(CrsdError::TooLarge)?;
    let ih = height.checked_add(halo).ok_or(CrsdError::TooLarge)?;
    let input = iw.checked_mul(ih).ok_or(CrsdError::TooLarge)?;
    let scratch = width.checked_mul(ih).ok_or(CrsdError::TooLarge)?;
    let output = width.checked_mul(height).ok_or(CrsdError::TooLarge)?;
    Ok((input, scratch, output))
}

fn check(k: usize, w: usize, h: usize, input: usize, scratch: Option<usize>, output: usize) -> Result<(), CrsdError> {
    let (ei, es, eo) = tile_lengths(k, w, h)?;
    if input != ei {
        return Err(CrsdError::Length(LengthError::exact("input tile", ei, input)));
    }
    if output != eo {
        return Err(CrsdError::Length(LengthError::exact("output tile", eo, output)));
    }
    if let Some(s) = scratch
        && s < es
    {
        return Err(CrsdError::Length(LengthError::at_least("scratch", es, s)));
    }
    Ok(())
}

/// The arithmetic of a C-RSD step: sample type, prepared taps, and the two step shapes.
pub trait CrsdArith {
    /// One complex field sample.
    type Sample: Copy + Default + PartialEq + fmt::Debug;
    /// Taps prepared for this arithmetic.
    type Taps: Clone + fmt::Debug;

    /// Prepares a kernel's taps (rounding them to this arithmetic's tap format).
    fn prepare(kernel: &Kernel) -> Self::Taps;
    /// Converts an f64 value to a sample; `true` if it saturated.
    fn from_c64(v: Complex64) -> (Self::Sample, bool);
    /// Converts a sample to f64.
    fn to_c64(s: Self::Sample) -> Complex64;
    /// Occlusion compositing of one sample, `u (1 - a) + (s A + b) a phasor` (`lae` = (s, b), `None`: s = 1,
    /// b = 0), for alpha `a` in (0, 1]; a non-finite emission amplitude counts as 0. Returns the sample and
    /// whether it saturated. The default evaluates in f64 and rounds once ([`CrsdArith::from_c64`]); [`Q12`]
    /// overrides it with integer blending (see [`Q12::blend_q12`]).
    fn blend(u: Self::Sample, a: f32, amp: f32, lae: Option<(f32, f32)>, phasor: Complex32) -> (Self::Sample, bool) {
        let a = a as f64;
        let mut e_amp = amp as f64;
        if let Some((s, b)) = lae {
            e_amp = s as f64 * e_amp + b as f64;
        }
        if !e_amp.is_finite() {
            e_amp = 0.0;
        }
        let e = Complex64::new(phasor.re as f64, phasor.im as f64) * e_amp;
        Self::from_c64(Self::to_c64(u) * (1.0 - a) + e * a)
    }
    /// Composites one source row over the field row `out`: [`CrsdArith::blend`] of every pixel `x` whose
    /// alpha, clamped to [0, 1] (non-finite: 0), is above 0, with the phasor of
    /// `RandomPhase::index_in(key, x, y)`; returns the saturated samples. The default is the scalar loop
    /// ([`composite_row_scalar`]); [`Q12`] overrides it with a row in wide lanes, bit-identical.
    /// `simd` is the instruction set of the taps the run was prepared with ([`CrsdArith::simd`]).
    fn composite_row(
        out: &mut [Self::Sample],
        row: RowSource<'_>,
        key: u64,
        y: u32,
        table: &PhasorTable,
        simd: Simd,
    ) -> u32 {
        let _ = simd;
        composite_row_scalar::<Self>(out, row, key, y, table)
    }
    /// The instruction set prepared taps carry (the default: [`Simd::BASE`]).
    fn simd(taps: &Self::Taps) -> Simd {
        let _ = taps;
        Simd::BASE
    }
    /// The taps with another instruction set (the default: unchanged, for arithmetics without levels).
    fn with_simd(taps: Self::Taps, simd: Simd) -> Self::Taps {
        let _ = simd;
        taps
    }
    /// One 2-D step: `input` is `(w + K - 1) x (h + K - 1)`, `output` is `w x h`.
    fn step(
        taps: &Self::Taps,
        input: &[Self::Sample],
        output: &mut [Self::Sample],
        width: usize,
        height: usize,
    ) -> Result<StepStats, CrsdError>;
    /// One separable step (rows into `scratch`, at least `w x (h + K - 1)`, then columns).
    fn step_separable(
        taps: &Self::Taps,
        input: &[Self::Sample],
        scratch: &mut [Self::Sample],
        output: &mut [Self::Sample],
        width: usize,
        height: usize,
    ) -> Result<StepStats, CrsdError>;
    /// The separable step written into its own input tile: `tile` is the `(w + K - 1) x (h + K - 1)` input,
    /// and output row `y` replaces tile row `y + r`, columns `r..r + w` (`r = K / 2`, K odd); the rest of the
    /// tile is left as it was. The same bits and counts as [`CrsdArith::step_separable`] followed by that
    /// copy (`strips_in_place`: no write lands on a row still to be read). `None`: this arithmetic has
    /// no such step (the default); the caller steps into a buffer and copies.
    fn step_separable_in_place(
        taps: &Self::Taps,
        tile: &mut [Self::Sample],
        scratch: &mut [Self::Sample],
        width: usize,
        height: usize,
    ) -> Option<Result<StepStats, CrsdError>> {
        let _ = (taps, tile, scratch, width, height);
        None
    }
}

/// `impl CrsdArith for $name`, a Q4.12 arithmetic that is [`Q12`] (samples, taps, conversions, the 2-D
/// step) but for its separable step `$step_separable` (a function of [`CrsdArith::step_separable`]'s
/// signature) and, where given, its blend `$blend` (else the trait's f64 default); the row compositing and
/// the in-place step keep the trait's defaults. The DSP arithmetic and the tests' reference arithmetics
/// say only what they change.
#[cfg(any(test, rph_arm_dsp))]
macro_rules! q12_variant {
    ($name:ty, step_separable: $step_separable:path $(, blend: $blend:path)? $(,)?) => {
        impl $crate::crsd::CrsdArith for $name {
            type Sample = $crate::crsd::Q12Sample;
            type Taps = $crate::crsd::TapsQ15;

            fn prepare(kernel: &$crate::kernel::Kernel) -> Self::Taps {
                <$crate::crsd::Q12 as $crate::crsd::CrsdArith>::prepare(kernel)
            }
            fn from_c64(v: num_complex::Complex64) -> (Self::Sample, bool) {
                <$crate::crsd::Q12 as $crate::crsd::CrsdArith>::from_c64(v)
            }
            fn to_c64(s: Self::Sample) -> num_complex::Complex64 {
                <$crate::crsd::Q12 as $crate::crsd::CrsdArith>::to_c64(s)
            }
            $(
                fn blend(
                    u: Self::Sample, a: f32, amp: f32, lae: Option<(f32, f32)>, phasor: num_complex::Complex32,
                ) -> (Self::Sample, bool) {
                    $blend(u, a, amp, lae, phasor)
                }
            )?
            fn step(
                t: &Self::Taps, input: &[Self::Sample], output: &mut [Self::Sample], w: usize, h: usize,
            ) -> Result<$crate::crsd::StepStats, $crate::crsd::CrsdError> {
                <$crate::crsd::Q12 as $crate::crsd::CrsdArith>::step(t, input, output, w, h)
            }
            fn step_separable(
                t: &Self::Taps, input: &[Self::Sample], scratch: &mut [Self::Sample], output: &mut [Self::Sample],
                w: usize, h: usize,
            ) -> Result<$crate::crsd::StepStats, $crate::crsd::CrsdError> {
                $step_separable(t, input, scratch, output, w, h)
            }
        }
    };
}
#[cfg(any(test, rph_arm_dsp))]
pub(crate) use q12_variant;

/// The fixed-point arithmetic: Q4.12 field, Q1.15 taps, i32 (or i64) accumulators.
#[derive(Clone, Copy, Debug)]
pub struct Q12;

/// The f32 arithmetic.
#[derive(Clone, Copy, Debug)]
pub struct F32;

/// Q1.15 taps prepared for [`Q12`], flipped so that the inner loop is a correlation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TapsQ15 {
    k: usize,
    separable: bool,
    taps2: [[Complex<i16>; MAX_K]; MAX_K],
    taps1: [Complex<i16>; MAX_K],
    wide2: bool,
    wide1: bool,
    simd: Simd,
}

impl TapsQ15 {
    /// The same taps run with the instruction set `simd` (the same bits; `Simd::detect` on a std host).
    pub const fn with_simd(mut self, simd: Simd) -> TapsQ15 {
        self.simd = simd;
        self
    }
    /// The instruction set these taps run with ([`Simd::BASE`] unless [`TapsQ15::with_simd`] chose one).
    pub const fn simd(&self) -> Simd {
        self.simd
    }
    /// Kernel side K.
    pub fn k(&self) -> usize {
        self.k
    }
    /// Whether the 2-D step (`true` for the first) and the separable passes (second) need the i64
    /// accumulator because `2^15 L + 2^14` could exceed `i32::MAX` (see the module docs).
    pub fn uses_wide_accumulator(&self) -> (bool, bool) {
        (self.wide2, self.wide1)
    }
    /// The Q1.15 tap bits applied to input sample `(i, j)` of the window (flipped kernel), 2-D.
    pub fn tap_bits(&self, i: usize, j: usize) -> Option<Complex<i16>> {
        if i < self.k && j < self.k { Some(self.taps2[j][i]) } else { None }
    }
}

/// f32 taps prepared for [`F32`] (flipped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TapsF32 {
    k: usize,
    separable: bool,
    taps2: [[Complex32; MAX_K]; MAX_K],
    taps1: [Complex32; MAX_K],
}

fn bound_is_wide<'a>(taps: impl Iterator<Item = &'a Complex<i16>>) -> bool {
    let l: u64 = taps.map(|t| t.re.unsigned_abs() as u64 + t.im.unsigned_abs() as u64).sum();
    l * 32768 + 16384 > i32::MAX as u64
}

/// Wide-enough accumulator for Q15 x Q12 products.
trait Acc: Copy {
    const ZERO: Self;
    fn add(self, p: i32) -> Self;
    /// Rounds to nearest (add 2^14, shift right 15) and saturates to i16; `true` if saturated.
    fn finish(self) -> (i16, bool);
}

impl Acc for i32 {
    const ZERO: Self = 0;
    #[inline(always)]
    fn add(self, p: i32) -> Self {
        self.wrapping_add(p)
    }
    #[inline(always)]
    fn finish(self) -> (i16, bool) {
        sat16(self.saturating_add(1 << 14) >> 15)
    }
}

impl Acc for i64 {
    const ZERO: Self = 0;
    #[inline(always)]
    fn add(self, p: i32) -> Self {
        self + p as i64
    }
    #[inline(always)]
    fn finish(self) -> (i16, bool) {
        let v = (self + (1 << 14)) >> 15;
        sat16(v.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
    }
}

/// `v` clamped to i16, and whether it had to be.
#[inline(always)]
fn sat16(v: i32) -> (i16, bool) {
    let c = v.clamp(i16::MIN as i32, i16::MAX as i32);
    (c as i16, c != v)
}

#[inline(always)]
fn mac<A: Acc>(re: &mut A, im: &mut A, t: Complex<i16>, v: Complex<i16>) {
    let (tr, ti, vr, vi) = (t.re as i32, t.im as i32, v.re as i32, v.im as i32);
    // Each product is at most 2^30 in magnitude, so it fits i32; products are added one at a time.
    *re = re.add(tr * vr).add(-(ti * vi));
    *im = im.add(tr * vi).add(ti * vr);
}

fn conv2_q<A: Acc>(t: &TapsQ15, input: &[Q12Sample], output: &mut [Q12Sample], w: usize, h: usize) -> u32 {
    let k = t.k;
    let iw = w + k - 1;
    let mut sat = 0u32;
    for y in 0..h {
        for x in 0..w {
            let (mut re, mut im) = (A::ZERO, A::ZERO);
            for (j, trow) in t.taps2.iter().enumerate().take(k) {
                let row = &input[(y + j) * iw + x..(y + j) * iw + x + k];
                for (tap, v) in trow.iter().zip(row) {
                    mac(&mut re, &mut im, *tap, *v);
                }
            }
            let (r, sr) = re.finish();
            let (i, si) = im.finish();
            sat += sr as u32 + si as u32;
            output[y * w + x] = Complex::new(r, i);
        }
    }
    sat
}

/// Where a 1-D pass reads and writes: output `(x, y)` of the `w x h` output is
/// `sum_i taps[i] in[y * in_row + x + i * step]`, stored at `y * w + x` (the row pass: `step = 1`; the
/// column pass over the scratch: `in_row = step = w`). One value, so that the four extents cannot be
/// passed in the wrong order, for every pass (scalar, x86, f32) alike.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pass {
    pub in_row: usize,
    pub step: usize,
    pub w: usize,
    pub h: usize,
}

/// The scalar 1-D pass over `g` with accumulator `A`; returns the saturated components.
fn pass_q<A: Acc>(taps: &[Complex<i16>], input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> u32 {
    let Pass { in_row, step, w, h } = g;
    let mut sat = 0u32;
    for y in 0..h {
        for x in 0..w {
            let (mut re, mut im) = (A::ZERO, A::ZERO);
            let base = y * in_row + x;
            for (i, tap) in taps.iter().enumerate() {
                mac(&mut re, &mut im, *tap, input[base + i * step]);
            }
            let (r, sr) = re.finish();
            let (i, si) = im.finish();
            sat += sr as u32 + si as u32;
            output[y * w + x] = Complex::new(r, i);
        }
    }
    sat
}

impl Q12 {
    /// Integer compositing in Q4.12, no f64: alpha becomes `a30 = a 2^30` (exact for an f32 alpha of at
    /// least 2^-7, else truncated by less than 2^-30), the emission `e = (s A + b) a phasor` is formed in
    /// f32 and truncated to units of 2^-42 (Q4.12 steps of 2^-30), and each component is
    /// `(u (2^30 - a30) + e_42 + 2^29) >> 30` in i64, saturated to i16: one rounding to nearest, like the
    /// f64 path. The value before that rounding is off the exact one by the f32 emission (relative 2^-22:
    /// at most 2^-7 of a step at |e| = 8, 2^-10 at |e| = 1) plus under 2^-15 of a step (alpha, truncation),
    /// so the rounded sample differs from the f64 path's by at most one step and only next to a tie
    /// (measured in the crsd tests).
    #[inline]
    pub fn blend_q12(u: Q12Sample, a: f32, amp: f32, lae: Option<(f32, f32)>, phasor: Complex32) -> (Q12Sample, bool) {
        let mut e_amp = amp;
        if let Some((s, b)) = lae {
            e_amp = s * e_amp + b;
        }
        if !e_amp.is_finite() {
            e_amp = 0.0;
        }
        const ONE: i64 = 1 << 30;
        let a30 = (a * ONE as f32) as i64;
        let k = e_amp * a * 4_398_046_511_104.0; // 2^42: Q4.12 samples times 2^30
        // `as i64` saturates (and an overflowing product saturates the sample below).
        let (er, ei) = ((k * phasor.re) as i64, (k * phasor.im) as i64);
        let keep = ONE - a30;
        let one = |u: i16, e: i64| -> (i16, bool) {
            let v = (u as i64 * keep).saturating_add(e).saturating_add(ONE / 2) >> 30;
            sat16(v.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
        };
        let (re, sr) = one(u.re, er);
        let (im, si) = one(u.im, ei);
        (Complex::new(re, im), sr || si)
    }
}

/// The i32-accumulator pass: the SIMD one on x86-64 (bit-identical, see `x86.rs`), else [`pass_q`].
fn pass_i32(simd: Simd, taps: &[Complex<i16>], input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> u32 {
    #[cfg(rph_x86_simd)]
    if x86::taps_fit(taps) {
        return x86::pass(simd, taps, input, g, output);
    }
    let _ = simd;
    pass_q::<i32>(taps, input, g, output)
}

/// The scalar pass with the i32 accumulator (the reference the SIMD pass is tested against).
#[cfg(test)]
pub(crate) fn pass_scalar_i32(taps: &[Complex<i16>], input: &[Q12Sample], g: Pass, output: &mut [Q12Sample]) -> u32 {
    pass_q::<i32>(taps, input, g, output)
}

impl CrsdArith for Q12 {
    type Sample = Q12Sample;
    type Taps = TapsQ15;

    fn prepare(kernel: &Kernel) -> TapsQ15 {
        let k = kernel.k().min(MAX_K);
        let r = (k / 2) as i32;
        let z = Complex::new(0i16, 0i16);
        let mut t = TapsQ15 {
            k,
            separable: kernel.is_separable(),
            taps2: [[z; MAX_K]; MAX_K],
            taps1: [z; MAX_K],
            wide2: false,
            wide1: false,
            simd: Simd::BASE,
        };
        for j in 0..k {
            for i in 0..k {
                let v = kernel.tap(r - i as i32, r - j as i32);
                t.taps2[j][i] = Complex::new(q15_bits(v.re), q15_bits(v.im));
            }
            if let Some(v) = kernel.tap_1d(r - j as i32) {
                t.taps1[j] = Complex::new(q15_bits(v.re), q15_bits(v.im));
            }
        }
        t.wide2 = bound_is_wide(t.taps2.iter().take(k).flat_map(|row| row.iter().take(k)));
        t.wide1 = bound_is_wide(t.taps1.iter().take(k));
        t
    }

    fn from_c64(v: Complex64) -> (Q12Sample, bool) {
        let (re, a) = q12_bits(v.re);
        let (im, b) = q12_bits(v.im);
        (Complex::new(re, im), a || b)
    }

    fn to_c64(s: Q12Sample) -> Complex64 {
        Complex64::new(s.re as f64 / Q12_ONE, s.im as f64 / Q12_ONE)
    }

    #[inline]
    fn blend(u: Q12Sample, a: f32, amp: f32, lae: Option<(f32, f32)>, phasor: Complex32) -> (Q12Sample, bool) {
        Q12::blend_q12(u, a, amp, lae, phasor)
    }

    #[inline]
    fn composite_row(
        out: &mut [Q12Sample],
        row: RowSource<'_>,
        key: u64,
        y: u32,
        table: &PhasorTable,
        simd: Simd,
    ) -> u32 {
        composite_row_q12(out, row, key, y, table, simd)
    }

    fn simd(taps: &TapsQ15) -> Simd {
        taps.simd
    }

    fn with_simd(taps: TapsQ15, simd: Simd) -> TapsQ15 {
        taps.with_simd(simd)
    }

    fn step(
        t: &TapsQ15,
        input: &[Q12Sample],
        output: &mut [Q12Sample],
        w: usize,
        h: usize,
    ) -> Result<StepStats, CrsdError> {
        check(t.k, w, h, input.len(), None, output.len())?;
        let saturated =
            if t.wide2 { conv2_q::<i64>(t, input, output, w, h) } else { conv2_q::<i32>(t, input, output, w, h) };
        Ok(StepStats { saturated })
    }

    fn step_separable(
        t: &TapsQ15,
        input: &[Q12Sample],
        scratch: &mut [Q12Sample],
        output: &mut [Q12Sample],
        w: usize,
        h: usize,
    ) -> Result<StepStats, CrsdError> {
        let (k, taps) = (t.k, &t.taps1[..t.k]);
        if t.wide1 {
            strips(k, t.separable, input, scratch, output, w, h, |i, g, o| pass_q::<i64>(taps, i, g, o))
        } else {
            strips(k, t.separable, input, scratch, output, w, h, |i, g, o| pass_i32(t.simd, taps, i, g, o))
        }
    }

    fn step_separable_in_place(
        t: &TapsQ15,
        tile: &mut [Q12Sample],
        scratch: &mut [Q12Sample],
        w: usize,
        h: usize,
    ) -> Option<Result<StepStats, CrsdError>> {
        let (k, taps) = (t.k, &t.taps1[..t.k]);
        if t.wide1 {
            strips_in_place(k, t.separable, tile, scratch, w, h, |i, g, o| pass_q::<i64>(taps, i, g, o))
        } else {
            strips_in_place(k, t.separable, tile, scratch, w, h, |i, g, o| pass_i32(t.simd, taps, i, g, o))
        }
    }
}

/// Output rows per strip of the separable step: the row pass fills a scratch of `STRIP + K - 1` rows
/// (200 KB at W = 1280, K = 9, Q4.12: it stays in L2) that the column pass reads straight back.
pub const STRIP: usize = 32;

/// The separable step strip-mined, for either arithmetic: the buffers are checked ([`separable_shape`]), then
/// for each strip of [`STRIP`] output rows the row pass (`pass(input, g, out)`, `g` a [`Pass`] along input
/// rows) computes the scratch rows the strip adds, the column pass (along scratch columns) writes the strip's
/// output, and the last `K - 1` scratch rows move to the top for the next strip. Every scratch row is
/// computed once, with the same arithmetic as a whole-tile row pass, so the output and the saturation count
/// (the sum of what `pass` returns) are the same bits; only the first `w (STRIP + K - 1)` samples of
/// `scratch` are used.
#[allow(clippy::too_many_arguments)]
fn strips<S: Copy>(
    k: usize,
    separable: bool,
    input: &[S],
    scratch: &mut [S],
    output: &mut [S],
    w: usize,
    h: usize,
    mut pass: impl FnMut(&[S], Pass, &mut [S]) -> u32,
) -> Result<StepStats, CrsdError> {
    let (iw, _) = separable_shape(k, separable, w, h, input.len(), scratch.len(), output.len())?;
    let mut sat = 0u32;
    let (mut y, mut have) = (0usize, 0usize);
    while y < h {
        let n = STRIP.min(h - y);
        let need = n + k - 1;
        let rows = Pass { in_row: iw, step: 1, w, h: need - have };
        sat += pass(&input[(y + have) * iw..], rows, &mut scratch[have * w..need * w]);
        let columns = Pass { in_row: w, step: w, w, h: n };
        sat += pass(&scratch[..need * w], columns, &mut output[y * w..(y + n) * w]);
        scratch.copy_within((need - (k - 1)) * w..need * w, 0);
        have = k - 1;
        y += n;
    }
    Ok(StepStats { saturated: sat })
}

/// The strip-mined separable step written into its input tile (see [`CrsdArith::step_separable_in_place`]),
/// `None` for an even K (the output position `(y + r, r)` is the window's centre only for odd K): the
/// buffers are checked ([`in_place_shape`]), then [`strips`]' row passes and scratch, but the column pass of
/// each output row `y` writes tile row `y + r` at column `r`. Why nothing is read after it is overwritten:
/// the strip of output rows `[y, y + n)` writes tile rows up to `y + n - 1 + r`, and every later row pass
/// reads tile rows from `y + n + K - 1` on (the strip's last `K - 1` scratch rows are carried), which is past
/// them because `r < K`; within a strip the row pass runs before any write. So every pass sees the input it
/// would see in [`strips`], and the output and the saturation count are the same bits.
fn strips_in_place<S: Copy>(
    k: usize,
    separable: bool,
    tile: &mut [S],
    scratch: &mut [S],
    w: usize,
    h: usize,
    mut pass: impl FnMut(&[S], Pass, &mut [S]) -> u32,
) -> Option<Result<StepStats, CrsdError>> {
    if k.is_multiple_of(2) {
        return None;
    }
    let iw = match in_place_shape(k, separable, w, h, tile.len(), scratch.len()) {
        Ok(iw) => iw,
        Err(e) => return Some(Err(e)),
    };
    let r = k / 2;
    let mut sat = 0u32;
    let (mut y, mut have) = (0usize, 0usize);
    while y < h {
        let n = STRIP.min(h - y);
        let need = n + k - 1;
        let rows = Pass { in_row: iw, step: 1, w, h: need - have };
        sat += pass(&tile[(y + have) * iw..], rows, &mut scratch[have * w..need * w]);
        let column = Pass { in_row: w, step: w, w, h: 1 };
        for i in 0..n {
            let o = (y + i + r) * iw + r;
            sat += pass(&scratch[i * w..need * w], column, &mut tile[o..o + w]);
        }
        scratch.copy_within((need - (k - 1)) * w..need * w, 0);
        have = k - 1;
        y += n;
    }
    Some(Ok(StepStats { saturated: sat }))
}

/// Checks an in-place separable step's buffers (the tile, the scratch) and returns the tile width.
fn in_place_shape(
    k: usize,
    separable: bool,
    w: usize,
    h: usize,
    tile: usize,
    scratch: usize,
) -> Result<usize, CrsdError> {
    let (_, _, out) = tile_lengths(k, w, h)?;
    separable_shape(k, separable, w, h, tile, scratch, out)?;
    Ok(w + k - 1)
}

/// Checks a separable step's buffers and returns the input tile's (width, height); shared by both
/// arithmetics so that they accept exactly the same geometry.
fn separable_shape(
    k: usize,
    separable: bool,
    w: usize,
    h: usize,
    input: usize,
    scratch: usize,
    output: usize,
) -> Result<(usize, usize), CrsdError> {
    if !separable {
        return Err(CrsdError::NotSeparable);
    }
    check(k, w, h, input, Some(scratch), output)?;
    Ok((w + k - 1, h + k - 1))
}

fn conv2_f(t: &TapsF32, input: &[Complex32], output: &mut [Complex32], w: usize, h: usize) {
    let k = t.k;
    let iw = w + k - 1;
    for y in 0..h {
        for x in 0..w {
            let mut acc = Complex32::new(0.0, 0.0);
            for (j, trow) in t.taps2.iter().enumerate().take(k) {
                let row = &input[(y + j) * iw + x..(y + j) * iw + x + k];
                for (tap, v) in trow.iter().zip(row) {
                    acc += tap * v;
                }
            }
            output[y * w + x] = acc;
        }
    }
}

/// The f32 1-D pass over `g`; returns 0, the saturated count of an arithmetic that does not saturate (the
/// same pass shape as [`pass_q`], for [`strips`]).
fn pass_f(taps: &[Complex32], input: &[Complex32], g: Pass, output: &mut [Complex32]) -> u32 {
    let Pass { in_row, step, w, h } = g;
    for y in 0..h {
        for x in 0..w {
            let mut acc = Complex32::new(0.0, 0.0);
            let base = y * in_row + x;
            for (i, tap) in taps.iter().enumerate() {
                acc += tap * input[base + i * step];
            }
            output[y * w + x] = acc;
        }
    }
    0
}

impl CrsdArith for F32 {
    type Sample = Complex32;
    type Taps = TapsF32;

    fn prepare(kernel: &Kernel) -> TapsF32 {
        let k = kernel.k().min(MAX_K);
        let r = (k / 2) as i32;
        let z = Complex32::new(0.0, 0.0);
        let mut t = TapsF32 { k, separable: kernel.is_separable(), taps2: [[z; MAX_K]; MAX_K], taps1: [z; MAX_K] };
        let c = |v: Complex64| Complex32::new(v.re as f32, v.im as f32);
        for j in 0..k {
            for i in 0..k {
                t.taps2[j][i] = c(kernel.tap(r - i as i32, r - j as i32));
            }
            if let Some(v) = kernel.tap_1d(r - j as i32) {
                t.taps1[j] = c(v);
            }
        }
        t
    }

    fn from_c64(v: Complex64) -> (Complex32, bool) {
        (Complex32::new(v.re as f32, v.im as f32), false)
    }

    fn to_c64(s: Complex32) -> Complex64 {
        Complex64::new(s.re as f64, s.im as f64)
    }

    fn step(
        t: &TapsF32,
        input: &[Complex32],
        output: &mut [Complex32],
        w: usize,
        h: usize,
    ) -> Result<StepStats, CrsdError> {
        check(t.k, w, h, input.len(), None, output.len())?;
        conv2_f(t, input, output, w, h);
        Ok(StepStats::default())
    }

    fn step_separable(
        t: &TapsF32,
        input: &[Complex32],
        scratch: &mut [Complex32],
        output: &mut [Complex32],
        w: usize,
        h: usize,
    ) -> Result<StepStats, CrsdError> {
        let taps = &t.taps1[..t.k];
        strips(t.k, t.separable, input, scratch, output, w, h, |i, g, o| pass_f(taps, i, g, o))
    }

    fn step_separable_in_place(
        t: &TapsF32,
        tile: &mut [Complex32],
        scratch: &mut [Complex32],
        w: usize,
        h: usize,
    ) -> Option<Result<StepStats, CrsdError>> {
        let taps = &t.taps1[..t.k];
        strips_in_place(t.k, t.separable, tile, scratch, w, h, |i, g, o| pass_f(taps, i, g, o))
    }
}
