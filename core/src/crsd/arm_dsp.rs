//! The Q12 separable C-RSD step for Cortex-M4/M7 with the DSP extension: dual 16-bit multiply-accumulates on
//! packed `Complex<i16>` words, the kernel's symmetry folded, two outputs per iteration.
//!
//! A `Complex<i16>` is one little-endian 32-bit word (re low, im high), and so is a Q1.15 tap. One complex
//! multiply-accumulate is two instructions: `SMLSD` (re += xr tr - xi ti) and `SMLADX` (im += xr ti + xi tr).
//! The band-fit 1-D taps are symmetric (`t[i] == t[8 - i]`), so the pair of samples under equal taps is first
//! added lane-wise (`SADD16`): 4 pre-adds and 5 complex MACs per K = 9 output instead of 9 MACs. Every
//! iteration makes two outputs that sit next to each other in memory, so one `LDRD` fetches one sample of
//! each and one `STRD` stores both.
//!
//! Bit-exactness with [`Q12::step_separable`] (same outputs, same saturation count), proved here and tested:
//! - `SADD16` wraps; the sum of two samples is exact iff it fits i16. The fast path runs only when every input
//!   component is in `[-8192, 8191]` (|x| < 2 in Q4.12; one `SSAT16 #14` per word sets the sticky Q flag
//!   otherwise), so first-pass pre-adds are in `[-16384, 16382]`.
//! - Taps: `L = sum_t (|tr_t| + |ti_t|) <= 65533` raw (the generic i32 bound allows 65535). A first-pass
//!   accumulator is then in `[-8192 L, 8192 L]` and its rounded output `(acc + 2^14) >> 15` in
//!   `[-16383, 16383]` (at L = 65534 it can reach 16384, and two of those overflow the next pre-add: the
//!   bound is sharp, a test shows it). So the second pass's pre-adds fit i16 as well; there `acc` is in
//!   `[-16384 L, 16384 L]` and the rounded output in `[-32766, 32767]`. Nothing can saturate in either pass
//!   and the generic step counts 0 too, so the output is `(acc + 2^14) >> 15` without a clamp: `ASR #15` for
//!   re, `PKHBT ..., LSL #1` takes bits 30..15 of im.
//! - The accumulators start at the rounding constant 2^14 and wrap mod 2^32 like the generic i32 sum; the
//!   true sum fits i32, so both are equal.
//!
//! Anything else (another K, asymmetric or wide taps, a larger field component, odd width, a buffer not
//! 4-byte aligned) runs [`Q12::step_separable`], so the result is always the generic one.
//!
//! The scratch buffer holds the row pass in a pair-interleaved column layout (word `(x / 2) * 2 ih + 2 y +
//! x % 2`), not the generic row-major one, so that the column pass also reads adjacent output pairs with one
//! `LDRD`; its content is not part of the contract.
//!
//! On the host (tests) the same plan runs on a portable model of the instructions (`model::Model`), which the
//! unit tests compare with the generic step; on the target the firmware (`mcu/`) compares the assembly.

use num_complex::Complex;

use super::{CrsdArith, CrsdError, Q12, Q12Sample, StepStats, TapsQ15, separable_shape};

/// The kernel side the assembly is written for (the default separable band fit).
const K: usize = 9;
/// Largest raw tap sum `L` for which the fast path cannot saturate (module docs).
const L_MAX: u64 = 65533;
/// Input components of the fast path are in `[-IN_LIMIT, IN_LIMIT - 1]`.
const IN_LIMIT: i16 = 8192;

/// The taps as the inner loop reads them, as packed words: t0, rounding constant 2^14, t1, t2, t3, t4 (centre).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
struct TapBlock([u32; 6]);

fn pack(c: Complex<i16>) -> u32 {
    (c.re as u16 as u32) | ((c.im as u16 as u32) << 16)
}

/// The packed taps if they qualify for the fast path: K = 9, separable, symmetric, `L <= L_MAX` (hence the
/// narrow accumulator too).
fn tap_block(t: &TapsQ15) -> Option<TapBlock> {
    if !t.separable || t.k != K || t.wide1 {
        return None;
    }
    let taps = &t.taps1[..K];
    if (0..K / 2).any(|i| taps[i] != taps[K - 1 - i]) {
        return None;
    }
    let l: u64 = taps.iter().map(|c| c.re.unsigned_abs() as u64 + c.im.unsigned_abs() as u64).sum();
    if l > L_MAX {
        return None;
    }
    Some(TapBlock([pack(taps[0]), 1 << 14, pack(taps[1]), pack(taps[2]), pack(taps[3]), pack(taps[4])]))
}

/// One instruction set for the plan: the range scan and the two passes over raw buffers.
trait Engine {
    /// Whether every component of `s` is in `[-IN_LIMIT, IN_LIMIT - 1]`.
    fn in_range(s: &[Q12Sample]) -> bool;
    /// Row pass: `input` is `iw x ih` row-major (iw = w + 8), `scratch` gets the pair-interleaved layout.
    fn rows(tb: &TapBlock, input: &[Q12Sample], scratch: &mut [Q12Sample], w: usize, ih: usize);
    /// Column pass: pair-interleaved `scratch` (w x ih) -> row-major `output` (w x h).
    fn columns(tb: &TapBlock, scratch: &[Q12Sample], output: &mut [Q12Sample], w: usize, h: usize);
}

fn aligned(s: &[Q12Sample]) -> bool {
    (s.as_ptr() as usize).is_multiple_of(4)
}

/// The plan shared by the assembly and the model: check, scan, two passes, or the generic step.
fn step_with<E: Engine>(
    t: &TapsQ15,
    input: &[Q12Sample],
    scratch: &mut [Q12Sample],
    output: &mut [Q12Sample],
    w: usize,
    h: usize,
) -> Result<StepStats, CrsdError> {
    let (_, ih) = separable_shape(t.k, t.separable, w, h, input.len(), scratch.len(), output.len())?;
    let fast = w >= 2 && w.is_multiple_of(2) && h >= 1 && aligned(input) && aligned(scratch) && aligned(output);
    if let Some(tb) = tap_block(t).filter(|_| fast)
        && E::in_range(input)
    {
        let scratch = &mut scratch[..w * ih];
        E::rows(&tb, input, scratch, w, ih);
        E::columns(&tb, scratch, output, w, h);
        return Ok(StepStats { saturated: 0 });
    }
    Q12::step_separable(t, input, scratch, output, w, h)
}

/// [`Q12::step_separable`] with the Cortex-M4 DSP inner loop: same contract, same output bits and saturation
/// count (module docs), about 6x fewer instructions for the default K = 9 kernel; other kernels and inputs
/// outside |x| < 2 run the generic step. The scratch content differs from the generic step's.
#[cfg(rph_arm_dsp)]
pub fn step_separable_q12_dsp(
    taps: &TapsQ15,
    input: &[Q12Sample],
    scratch: &mut [Q12Sample],
    output: &mut [Q12Sample],
    width: usize,
    height: usize,
) -> Result<StepStats, CrsdError> {
    step_with::<asm::Dsp>(taps, input, scratch, output, width, height)
}

/// [`Q12`] with [`step_separable_q12_dsp`] as its separable step, so that the pipeline
/// (`rph_core::pipeline::run::<Q12Dsp, _>`) runs the DSP loop; everything else is [`Q12`]'s.
#[cfg(rph_arm_dsp)]
#[derive(Clone, Copy, Debug)]
pub struct Q12Dsp;

// Q12's integer compositing, so that `Q12Dsp` pipelines are bit-identical to `Q12` ones.
#[cfg(rph_arm_dsp)]
super::q12_variant!(Q12Dsp, step_separable: step_separable_q12_dsp, blend: Q12::blend_q12);

#[cfg(rph_arm_dsp)]
#[allow(unsafe_code)]
mod asm {
    //! The Thumb-2 DSP code. Registers: r0 input window, r1 output, r2 output stride (bytes), r3 end of the
    //! window pointer, r4 r5 / r8 r9 accumulators (re, im) of the two outputs, r10 r11 samples, r12 lr samples
    //! and taps; the tap block is copied to the stack (sp-relative loads: no register is left for its address).
    //! r6 and r7 are reserved by LLVM and not used.

    use core::arch::asm;

    use super::{Engine, IN_LIMIT, Q12Sample, TapBlock};

    /// Two outputs: 48 instructions (the loop adds `cmp`/`bne` once per two of these). Offsets `{cN}` come from
    /// the `asm!` that expands it.
    macro_rules! pair_body {
        () => {
            concat!(
                // i = 0 and 8: pre-add, then start the accumulators at 2^14 (tap block word 1).
                "ldrd r12, lr, [r0, #{c8}]\n",
                "ldrd r10, r11, [r0], #8\n",
                "sadd16 r10, r10, r12\n",
                "sadd16 r11, r11, lr\n",
                "ldrd r12, lr, [sp]\n",
                "smlsd r4, r10, r12, lr\n",
                "smladx r5, r10, r12, lr\n",
                "smlsd r8, r11, r12, lr\n",
                "smladx r9, r11, r12, lr\n",
                // i = 1 and 7.
                "ldrd r10, r11, [r0, #{c1}]\n",
                "ldrd r12, lr, [r0, #{c7}]\n",
                "sadd16 r10, r10, r12\n",
                "sadd16 r11, r11, lr\n",
                "ldr r12, [sp, #8]\n",
                "smlsd r4, r10, r12, r4\n",
                "smladx r5, r10, r12, r5\n",
                "smlsd r8, r11, r12, r8\n",
                "smladx r9, r11, r12, r9\n",
                // i = 2 and 6.
                "ldrd r10, r11, [r0, #{c2}]\n",
                "ldrd r12, lr, [r0, #{c6}]\n",
                "sadd16 r10, r10, r12\n",
                "sadd16 r11, r11, lr\n",
                "ldr r12, [sp, #12]\n",
                "smlsd r4, r10, r12, r4\n",
                "smladx r5, r10, r12, r5\n",
                "smlsd r8, r11, r12, r8\n",
                "smladx r9, r11, r12, r9\n",
                // i = 3 and 5.
                "ldrd r10, r11, [r0, #{c3}]\n",
                "ldrd r12, lr, [r0, #{c5}]\n",
                "sadd16 r10, r10, r12\n",
                "sadd16 r11, r11, lr\n",
                "ldr r12, [sp, #16]\n",
                "smlsd r4, r10, r12, r4\n",
                "smladx r5, r10, r12, r5\n",
                "smlsd r8, r11, r12, r8\n",
                "smladx r9, r11, r12, r9\n",
                // i = 4, the centre.
                "ldrd r10, r11, [r0, #{c4}]\n",
                "ldr r12, [sp, #20]\n",
                "smlsd r4, r10, r12, r4\n",
                "smladx r5, r10, r12, r5\n",
                "smlsd r8, r11, r12, r8\n",
                "smladx r9, r11, r12, r9\n",
                // (acc + 2^14) >> 15 without a clamp (cannot saturate): re in the low half, im bits
                // 30..15 in the high half.
                "asr r4, r4, #15\n",
                "pkhbt r4, r4, r5, lsl #1\n",
                "asr r8, r8, #15\n",
                "pkhbt r8, r8, r9, lsl #1\n",
                "strd r4, r8, [r1]\n",
                "add r1, r1, r2\n",
            )
        };
    }

    /// One line of output pairs. `E` is the byte distance between a window's successive samples as seen by one
    /// output (4: row pass, 8: column pass on the pair-interleaved scratch); the window advances 8 bytes per
    /// pair. `EO(i) = i * E - 8` are the offsets after the post-indexed first load.
    macro_rules! line {
        ($name:ident, $e:expr) => {
            /// # Safety
            /// `p .. end` is a non-empty multiple of 8 bytes; the window `p + 8 n + i * E + {0, 4}`, i in 0..=8,
            /// is readable and 4-aligned for every pair n, and `o + n * s + {0, 4}` writable and 4-aligned.
            #[inline(always)]
            unsafe fn $name(tb: &TapBlock, p: *const u32, end: *const u32, o: *mut u32, s: usize) {
                // SAFETY: the caller's contract; the block only touches the given window, the output pairs and
                // 24 bytes of stack it pushes and pops itself.
                unsafe {
                    asm!(
                        "ldm {tb}, {{r5, r8, r9, r10, r11, r12}}",
                        "push {{r5, r8, r9, r10, r11, r12}}",
                        // An odd number of pairs enters at the second copy of the unrolled body.
                        "sub r5, r3, r0",
                        "tst r5, #8",
                        "bne 3f",
                        "2:",
                        pair_body!(),
                        "3:",
                        pair_body!(),
                        "cmp r0, r3",
                        "bne 2b",
                        "add sp, sp, #24",
                        tb = in(reg) tb as *const TapBlock,
                        c8 = const 8 * $e,
                        c1 = const $e - 8,
                        c7 = const 7 * $e - 8,
                        c2 = const 2 * $e - 8,
                        c6 = const 6 * $e - 8,
                        c3 = const 3 * $e - 8,
                        c5 = const 5 * $e - 8,
                        c4 = const 4 * $e - 8,
                        inout("r0") p => _,
                        inout("r1") o => _,
                        in("r2") s,
                        in("r3") end,
                        out("r4") _,
                        out("r5") _,
                        out("r8") _,
                        out("r9") _,
                        out("r10") _,
                        out("r11") _,
                        out("r12") _,
                        out("lr") _,
                    );
                }
            }
        };
    }

    line!(line_rows, 4);
    line!(line_columns, 8);

    /// The Cortex-M4 DSP engine.
    pub(super) struct Dsp;

    impl Engine for Dsp {
        fn in_range(s: &[Q12Sample]) -> bool {
            let n8 = s.len() / 8 * 8;
            let mut q: u32 = 0;
            if n8 > 0 {
                let p = s.as_ptr() as *const u32;
                // SAFETY: `p .. p + n8` words are the first n8 samples (4-aligned, checked by the caller); the
                // block only reads them.
                unsafe {
                    asm!(
                        "msr APSR_nzcvq, {q}",
                        "2:",
                        "ldm {p}!, {{r2, r3, r4, r5, r8, r9, r10, r11}}",
                        "ssat16 r2, #14, r2",
                        "ssat16 r3, #14, r3",
                        "ssat16 r4, #14, r4",
                        "ssat16 r5, #14, r5",
                        "ssat16 r8, #14, r8",
                        "ssat16 r9, #14, r9",
                        "ssat16 r10, #14, r10",
                        "ssat16 r11, #14, r11",
                        "cmp {p}, {end}",
                        "bne 2b",
                        "mrs {q}, APSR",
                        p = inout(reg) p => _,
                        end = in(reg) p.add(n8),
                        q = inout(reg) q,
                        out("r2") _,
                        out("r3") _,
                        out("r4") _,
                        out("r5") _,
                        out("r8") _,
                        out("r9") _,
                        out("r10") _,
                        out("r11") _,
                        options(nostack, readonly),
                    );
                }
            }
            let ok = |c: i16| (-IN_LIMIT..IN_LIMIT).contains(&c);
            q & (1 << 27) == 0 && s[n8..].iter().all(|c| ok(c.re) && ok(c.im))
        }

        fn rows(tb: &TapBlock, input: &[Q12Sample], scratch: &mut [Q12Sample], w: usize, ih: usize) {
            let iw = w + super::K - 1;
            debug_assert!(input.len() == iw * ih && scratch.len() == w * ih);
            let (ip, sp) = (input.as_ptr() as *const u32, scratch.as_mut_ptr() as *mut u32);
            for y in 0..ih {
                // SAFETY: row y of the input holds iw = w + 8 words, the window of the last pair ends at word
                // w + 7; the pair (x, x + 1) goes to words x ih + 2 y + {0, 1} < w ih. All 4-aligned.
                unsafe { line_rows(tb, ip.add(y * iw), ip.add(y * iw + w), sp.add(2 * y), 8 * ih) }
            }
        }

        fn columns(tb: &TapBlock, scratch: &[Q12Sample], output: &mut [Q12Sample], w: usize, h: usize) {
            let ih = h + super::K - 1;
            debug_assert!(scratch.len() == w * ih && output.len() == w * h);
            let (sp, op) = (scratch.as_ptr() as *const u32, output.as_mut_ptr() as *mut u32);
            for j in 0..w / 2 {
                // SAFETY: pair column j is words 2 ih j .. 2 ih (j + 1); output y's window ends at word
                // 2 (y + 8) + 1 < 2 ih. The pair goes to words y w + 2 j + {0, 1} < w h.
                unsafe { line_columns(tb, sp.add(2 * ih * j), sp.add(2 * ih * j + 2 * h), op.add(2 * j), 4 * w) }
            }
        }
    }
}

/// A portable model of the instructions, with the same data flow as the assembly (host tests).
#[cfg(test)]
pub(super) mod model {
    use super::{Engine, IN_LIMIT, K, Q12Sample, TapBlock, pack};
    use num_complex::Complex;

    fn lo(x: u32) -> i64 {
        x as u16 as i16 as i64
    }
    fn hi(x: u32) -> i64 {
        (x >> 16) as u16 as i16 as i64
    }
    /// `SMLSD`: acc + lo lo - hi hi, mod 2^32.
    pub fn smlsd(x: u32, y: u32, acc: u32) -> u32 {
        acc.wrapping_add((lo(x) * lo(y) - hi(x) * hi(y)) as u32)
    }
    /// `SMLADX`: acc + lo hi + hi lo, mod 2^32.
    pub fn smladx(x: u32, y: u32, acc: u32) -> u32 {
        acc.wrapping_add((lo(x) * hi(y) + hi(x) * lo(y)) as u32)
    }
    /// `SADD16`: lane-wise wrapping add.
    pub fn sadd16(x: u32, y: u32) -> u32 {
        (x as u16).wrapping_add(y as u16) as u32 | (((x >> 16) as u16).wrapping_add((y >> 16) as u16) as u32) << 16
    }
    /// `ASR #15` then `PKHBT ..., LSL #1`.
    pub fn finish(re: u32, im: u32) -> u32 {
        (((re as i32) >> 15) as u32 & 0xFFFF) | ((im << 1) & 0xFFFF_0000)
    }

    /// Two outputs from the window words `wd(i)` = (sample i of output 0, sample i of output 1).
    fn pair(tb: &TapBlock, wd: impl Fn(usize) -> (u32, u32)) -> (u32, u32) {
        let tap = [tb.0[0], tb.0[2], tb.0[3], tb.0[4]];
        let (mut r0, mut i0, mut r1, mut i1) = (tb.0[1], tb.0[1], tb.0[1], tb.0[1]);
        for (i, &t) in tap.iter().enumerate() {
            let (a0, a1) = wd(i);
            let (b0, b1) = wd(K - 1 - i);
            let (p0, p1) = (sadd16(a0, b0), sadd16(a1, b1));
            (r0, i0, r1, i1) = (smlsd(p0, t, r0), smladx(p0, t, i0), smlsd(p1, t, r1), smladx(p1, t, i1));
        }
        let (c0, c1) = wd(K / 2);
        let t = tb.0[5];
        (r0, i0, r1, i1) = (smlsd(c0, t, r0), smladx(c0, t, i0), smlsd(c1, t, r1), smladx(c1, t, i1));
        (finish(r0, i0), finish(r1, i1))
    }

    fn unpack(x: u32) -> Q12Sample {
        Complex::new(x as u16 as i16, (x >> 16) as u16 as i16)
    }

    pub struct Model;

    impl Engine for Model {
        fn in_range(s: &[Q12Sample]) -> bool {
            let ok = |c: i16| (-IN_LIMIT..IN_LIMIT).contains(&c);
            s.iter().all(|c| ok(c.re) && ok(c.im))
        }
        fn rows(tb: &TapBlock, input: &[Q12Sample], scratch: &mut [Q12Sample], w: usize, ih: usize) {
            let iw = w + K - 1;
            for y in 0..ih {
                for x in (0..w).step_by(2) {
                    let at = |i: usize| pack(input[y * iw + x + i]);
                    let (a, b) = pair(tb, |i| (at(i), at(i + 1)));
                    scratch[x * ih + 2 * y] = unpack(a);
                    scratch[x * ih + 2 * y + 1] = unpack(b);
                }
            }
        }
        fn columns(tb: &TapBlock, scratch: &[Q12Sample], output: &mut [Q12Sample], w: usize, h: usize) {
            let ih = h + K - 1;
            for x in (0..w).step_by(2) {
                for y in 0..h {
                    let at = |i: usize| pack(scratch[x * ih + 2 * (y + i)]);
                    let at1 = |i: usize| pack(scratch[x * ih + 2 * (y + i) + 1]);
                    let (a, b) = pair(tb, |i| (at(i), at1(i)));
                    output[y * w + x] = unpack(a);
                    output[y * w + x + 1] = unpack(b);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::vec;
    use std::vec::Vec;

    use num_complex::Complex;

    use super::model::{Model, finish, sadd16, smladx, smlsd};
    use super::*;
    use crate::crsd::tile_lengths;
    use crate::kernel::{Kernel, KernelSpec};

    fn recommended() -> TapsQ15 {
        Q12::prepare(&Kernel::design(&KernelSpec::recommended(0.25e-3, 520e-9, 10.8e-6)).unwrap())
    }

    /// splitmix64.
    fn next(s: &mut u64) -> u64 {
        *s = s.wrapping_add(crate::phase::GAMMA);
        crate::phase::mix64(*s)
    }

    /// Components uniform in `[lo, hi]`.
    fn field(n: usize, lo: i32, hi: i32, seed: u64) -> Vec<Q12Sample> {
        let mut s = seed;
        let mut c = || (lo + (next(&mut s) % (hi - lo + 1) as u64) as i32) as i16;
        (0..n).map(|_| Complex::new(c(), c())).collect()
    }

    /// Runs the model plan and the generic step; returns (model result, generic result, fast path taken).
    fn both(
        t: &TapsQ15,
        input: &[Q12Sample],
        w: usize,
        h: usize,
    ) -> (Vec<Q12Sample>, StepStats, Vec<Q12Sample>, StepStats, bool) {
        let (_, ns, no) = tile_lengths(t.k(), w, h).unwrap();
        let (mut s1, mut o1) = (vec![Complex::new(0, 0); ns], vec![Complex::new(0, 0); no]);
        let (mut s2, mut o2) = (s1.clone(), o1.clone());
        let a = step_with::<Model>(t, input, &mut s1, &mut o1, w, h).unwrap();
        let b = Q12::step_separable(t, input, &mut s2, &mut o2, w, h).unwrap();
        let fast = tap_block(t).is_some() && Model::in_range(input) && w.is_multiple_of(2);
        (o1, a, o2, b, fast)
    }

    #[test]
    fn instruction_models_match_their_definitions() {
        let mut s = 7u64;
        for _ in 0..10_000 {
            let (x, y, acc) = (next(&mut s) as u32, next(&mut s) as u32, next(&mut s) as u32);
            let (xr, xi, yr, yi) = (x as i16 as i64, (x >> 16) as i16 as i64, y as i16 as i64, (y >> 16) as i16 as i64);
            assert_eq!(smlsd(x, y, acc) as i64, ((acc as i64 + xr * yr - xi * yi) as u32) as i64);
            assert_eq!(smladx(x, y, acc), (acc as i64 + xr * yi + xi * yr) as u32);
            let sum = sadd16(x, y);
            assert_eq!((sum as i16, (sum >> 16) as i16), ((xr + yr) as i16, (xi + yi) as i16));
            let (re, im) = ((acc as i32 >> 15) as i16, ((acc as i32) >> 15) as i16);
            let f = finish(acc, acc);
            assert_eq!((f as i16, (f >> 16) as i16), (re, im));
        }
    }

    #[test]
    fn the_default_kernel_takes_the_fast_path_and_matches_the_generic_step() {
        let t = recommended();
        assert!(tap_block(&t).is_some(), "the recommended K = 9 band fit is symmetric and narrow");
        for (w, h, seed) in [(32, 32, 1), (2, 1, 2), (14, 9, 3), (64, 16, 4)] {
            let (iw, ih) = (w + 8, h + 8);
            // Unit-magnitude-ish and full fast range.
            for (lo, hi) in [(-4096, 4096), (-8192, 8191)] {
                let input = field(iw * ih, lo, hi, seed);
                let (o1, a, o2, b, fast) = both(&t, &input, w, h);
                assert!(fast);
                assert_eq!(a, b);
                assert_eq!(o1, o2, "{w} x {h}, components in [{lo}, {hi}]");
            }
        }
    }

    #[test]
    fn extreme_constant_inputs_match() {
        let t = recommended();
        let (w, h) = (8, 6);
        for v in [-8192i16, 8191, -8191, 0, 1, -1] {
            for (re, im) in [(v, v), (v, 0), (0, v), (v, -1 - v)] {
                let input = vec![Complex::new(re, im); (w + 8) * (h + 8)];
                let (o1, a, o2, b, fast) = both(&t, &input, w, h);
                assert!(fast);
                assert_eq!((o1, a), (o2, b), "constant ({re}, {im})");
            }
        }
    }

    #[test]
    fn saturating_and_out_of_range_inputs_fall_back_with_the_same_count() {
        let t = recommended();
        let (w, h) = (16, 12);
        // Full Q4.12 range: saturates (the generic step counts > 0); the fast path must not be taken.
        let input = field((w + 8) * (h + 8), -32768, 32767, 9);
        let (o1, a, o2, b, fast) = both(&t, &input, w, h);
        assert!(!fast);
        assert!(b.saturated > 0);
        assert_eq!((o1, a), (o2, b));
        // One component just outside the fast range.
        let mut input = field((w + 8) * (h + 8), -8192, 8191, 10);
        input[77].im = 8192;
        let (o1, a, o2, b, fast) = both(&t, &input, w, h);
        assert!(!fast);
        assert_eq!((o1, a), (o2, b));
        // Odd width.
        let input = field((15 + 8) * (h + 8), -4096, 4096, 11);
        let (o1, a, o2, b, _) = both(&t, &input, 15, h);
        assert_eq!((o1, a), (o2, b));
    }

    /// Symmetric real taps with raw sum `L` (centre gets the remainder), sign `sign`.
    fn taps_with_l(l: i32, sign: i16) -> TapsQ15 {
        let mut t = recommended();
        let side = (l / 9) as i16;
        let centre = (l - 8 * side as i32) as i16;
        for i in 0..9 {
            t.taps1[i] = Complex::new(sign * if i == 4 { centre } else { side }, 0);
        }
        t.wide1 = super::super::bound_is_wide(t.taps1.iter().take(9));
        t
    }

    #[test]
    fn the_tap_bound_is_sharp() {
        let (w, h) = (4, 2);
        let worst = vec![Complex::new(-8192i16, -8192i16); (w + 8) * (h + 8)];
        // At L = 65533 (accepted) the worst input still matches; positive taps and the top input too.
        for (sign, v) in [(-1i16, -8192i16), (1, 8191), (1, -8192), (-1, 8191)] {
            let t = taps_with_l(65533, sign);
            assert!(tap_block(&t).is_some());
            let input = vec![Complex::new(v, v); (w + 8) * (h + 8)];
            let (o1, a, o2, b, fast) = both(&t, &input, w, h);
            assert!(fast);
            assert_eq!((o1, a), (o2, b));
        }
        // At L = 65534 the plan refuses, and rightly: forced through the fast passes it differs.
        let t = taps_with_l(65534, -1);
        assert!(!t.wide1 && tap_block(&t).is_none());
        let tb = TapBlock([
            pack(t.taps1[0]),
            1 << 14,
            pack(t.taps1[1]),
            pack(t.taps1[2]),
            pack(t.taps1[3]),
            pack(t.taps1[4]),
        ]);
        let (_, ns, no) = tile_lengths(9, w, h).unwrap();
        let (mut s, mut o) = (vec![Complex::new(0, 0); ns], vec![Complex::new(0, 0); no]);
        Model::rows(&tb, &worst, &mut s, w, h + 8);
        assert_eq!(s[0], Complex::new(16384, 16384), "the first pass reaches 16384");
        Model::columns(&tb, &s, &mut o, w, h);
        let (mut s2, mut o2) = (s.clone(), o.clone());
        Q12::step_separable(&t, &worst, &mut s2, &mut o2, w, h).unwrap();
        assert_ne!(o, o2, "the pre-add of two 16384s wraps");
    }

    #[test]
    fn random_symmetric_taps_up_to_the_bound_match() {
        // 300 random symmetric complex tap sets scaled to L in [1, 65533] (many near the bound), random even
        // widths and heights, inputs uniform over the fast range or only its two extremes.
        let mut s = 42u64;
        for case in 0..300 {
            let mut t = recommended();
            let raw: Vec<(i64, i64)> = (0..5)
                .map(|_| ((next(&mut s) % 65536) as i64 - 32768, (next(&mut s) % 65536) as i64 - 32768))
                .collect();
            let l_raw: i64 =
                raw.iter().enumerate().map(|(i, c)| (if i < 4 { 2 } else { 1 }) * (c.0.abs() + c.1.abs())).sum();
            let target = if case % 3 == 0 { 65533 } else { 1 + (next(&mut s) % 65533) as i64 };
            // Clamping only lowers L, so every set stays within the bound.
            let sc = |v: i64| (v * target / l_raw.max(1)).clamp(-32768, 32767) as i16;
            for (i, r) in raw.iter().enumerate() {
                let c = Complex::new(sc(r.0), sc(r.1));
                t.taps1[i] = c;
                t.taps1[8 - i] = c;
            }
            t.wide1 = super::super::bound_is_wide(t.taps1.iter().take(9));
            assert!(tap_block(&t).is_some(), "case {case}: L <= {target} qualifies");
            let (w, h) = (2 * (1 + (next(&mut s) % 12) as usize), 1 + (next(&mut s) % 20) as usize);
            let n = (w + 8) * (h + 8);
            let input = if case % 2 == 0 {
                field(n, -8192, 8191, case)
            } else {
                let mut z = case;
                (0..n)
                    .map(|_| {
                        let b = next(&mut z);
                        Complex::new(if b & 1 == 0 { -8192 } else { 8191 }, if b & 2 == 0 { -8192 } else { 8191 })
                    })
                    .collect()
            };
            let (o1, a, o2, b, fast) = both(&t, &input, w, h);
            assert!(fast);
            assert_eq!((o1, a), (o2, b), "case {case}, {w} x {h}");
        }
    }

    #[test]
    fn other_kernels_fall_back() {
        let mut t = recommended();
        t.taps1[0].re = t.taps1[0].re.wrapping_add(1);
        assert!(tap_block(&t).is_none(), "asymmetric");
        let input = field(18 * 18, -4096, 4096, 12);
        let (o1, a, o2, b, fast) = both(&t, &input, 10, 10);
        assert!(!fast);
        assert_eq!((o1, a), (o2, b));
    }
}
