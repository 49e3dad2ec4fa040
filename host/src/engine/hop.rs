//! The long hop as three passes over memory instead of about twelve: the same transform as
//! [`FullFrame::run`] on the same 5-smooth grid (rustfft, f32), with the passes fused.
//!
//! 1. **Rows**: each of the `H` input rows is placed in a grid row (zeros beside it) and transformed; the
//!    other `gh - H` grid rows are zero and so is their transform, so they are never stored.
//! 2. **Columns**: blocks of [`BLOCK`] columns are gathered from the `H` rows into a scratch column block
//!    (zeros above and below: the zero rows), transformed, multiplied by H, transformed back, and only the
//!    `H` rows the output keeps are stored, column-major.
//! 3. **Rows back**: [`LINES`] rows at a time are gathered from the column-major block (one cache line per
//!    column), transformed back, and the `W` samples of the window are written to the output.
//!
//! The transfer function is stored as one quadrant (H depends on `|fx|`, `|fy|` only; [`Transfer::fill`]
//! mirrors it the same way), with the FFTs' `1 / (gw gh)` folded in: a quarter of the table's bytes and no
//! separate normalisation pass. Per colour it holds `H x gw` + `gw x H` samples and the quadrant (red at
//! 1280 x 800 on 1728 x 1152: 11 + 11 + 4 MB) where the unfused hop holds three full grids (48 MB).

use rph_core::LengthError;
use std::sync::Arc;

use num_complex::Complex32;
use rayon::prelude::*;
use rph_core::longhop::{FullFrame, LongHopError, Transfer};
use rustfft::FftPlanner;

/// Columns per block of the column pass: 16 complex f32 = 128 bytes of each row per gather, and a
/// block of 16 x gh samples (147 KB at gh = 1152) stays in L2 through both transforms.
pub const BLOCK: usize = 16;
/// Rows per task of the row passes (8 samples = one 64-byte cache line of a column-major column).
pub const LINES: usize = 8;

const ZERO: Complex32 = Complex32::new(0.0, 0.0);

/// A colour's fused long hop: the plan's geometry, the FFT plans, the H quadrant and the two buffers.
pub struct FusedHop {
    w: usize,
    h: usize,
    gw: usize,
    gh: usize,
    left: usize,
    top: usize,
    fx: (Arc<dyn rustfft::Fft<f32>>, Arc<dyn rustfft::Fft<f32>>),
    fy: (Arc<dyn rustfft::Fft<f32>>, Arc<dyn rustfft::Fft<f32>>),
    scratch_x: usize,
    scratch_y: usize,
    /// H (times `1 / (gw gh)`) at bins `(x, y)`, `x <= gw / 2`, `y <= gh / 2`, column-major:
    /// `x (gh / 2 + 1) + y`.
    quadrant: Vec<Complex32>,
    rows: Vec<Complex32>,
    cols: Vec<Complex32>,
}

impl std::fmt::Debug for FusedHop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FusedHop({} x {} on {} x {})", self.w, self.h, self.gw, self.gh)
    }
}

/// Mirror of a bin onto the quadrant that [`Transfer::fill`] evaluates.
fn fold(k: usize, n: usize) -> usize {
    if k <= n / 2 { k } else { n - k }
}

impl FusedHop {
    /// Plans the fused hop of `plan` (its grid, window offset and transfer function); the H quadrant is
    /// evaluated over the pool.
    pub fn new(plan: &FullFrame, w: usize, h: usize) -> Result<FusedHop, LongHopError> {
        let (gw, gh) = plan.grid();
        let (left, top) = plan.offset();
        if left + w > gw || top + h > gh || w == 0 || h == 0 {
            return Err(LongHopError::BufferLength(LengthError::exact("long-hop window", gw.min(gh), w.max(h))));
        }
        let mut planner = FftPlanner::new();
        let fx = (planner.plan_fft_forward(gw), planner.plan_fft_inverse(gw));
        let fy = (planner.plan_fft_forward(gh), planner.plan_fft_inverse(gh));
        let scratch_x = fx.0.get_inplace_scratch_len().max(fx.1.get_inplace_scratch_len());
        let scratch_y = fy.0.get_inplace_scratch_len().max(fy.1.get_inplace_scratch_len());
        let quadrant = quadrant(plan.transfer(), gw, gh);
        Ok(FusedHop {
            w,
            h,
            gw,
            gh,
            left,
            top,
            fx,
            fy,
            scratch_x,
            scratch_y,
            quadrant,
            rows: vec![ZERO; h * gw],
            cols: vec![ZERO; gw * h],
        })
    }

    /// Bytes it holds (buffers and the H quadrant).
    pub fn bytes(&self) -> usize {
        (self.rows.len() + self.cols.len() + self.quadrant.len()) * std::mem::size_of::<Complex32>()
    }

    /// Propagates `input` (`W x H`, row-major) into `output`, the same transform as
    /// [`FullFrame::run`] with a transfer table, up to f32 rounding.
    pub fn run(&mut self, input: &[Complex32], output: &mut [Complex32]) -> Result<(), LongHopError> {
        let (w, h, gw, gh, left, top) = (self.w, self.h, self.gw, self.gh, self.left, self.top);
        for (what, got) in [("long-hop input", input.len()), ("long-hop output", output.len())] {
            if got != w * h {
                return Err(LongHopError::BufferLength(LengthError::exact(what, w * h, got)));
            }
        }
        // 1. Rows forward.
        let fx = &self.fx;
        let sx = self.scratch_x;
        self.rows.par_chunks_mut(gw * LINES).zip(input.par_chunks(w * LINES)).for_each_init(
            || vec![ZERO; sx],
            |scratch, (grid, src)| {
                for (g, s) in grid.chunks_exact_mut(gw).zip(src.chunks_exact(w)) {
                    g[..left].fill(ZERO);
                    g[left..left + w].copy_from_slice(s);
                    g[left + w..].fill(ZERO);
                }
                fx.0.process_with_scratch(grid, scratch);
            },
        );
        // 2. Column blocks: gather, forward, H, inverse, keep the window's rows.
        let (rows, fy, sy, quadrant) = (&self.rows, &self.fy, self.scratch_y, &self.quadrant);
        let qh = gh / 2 + 1;
        self.cols.par_chunks_mut(BLOCK * h).enumerate().for_each_init(
            || (vec![ZERO; BLOCK * gh], vec![ZERO; sy]),
            |(block, scratch), (b, kept)| {
                let x0 = b * BLOCK;
                let bw = kept.len() / h;
                let block = &mut block[..bw * gh];
                for c in 0..bw {
                    block[c * gh..c * gh + top].fill(ZERO);
                    block[c * gh + top + h..(c + 1) * gh].fill(ZERO);
                }
                for (y, row) in rows.chunks_exact(gw).enumerate() {
                    for (c, v) in row[x0..x0 + bw].iter().enumerate() {
                        block[c * gh + top + y] = *v;
                    }
                }
                fy.0.process_with_scratch(block, scratch);
                for (c, col) in block.chunks_exact_mut(gh).enumerate() {
                    let hq = &quadrant[fold(x0 + c, gw) * qh..][..qh];
                    let (lo, hi) = col.split_at_mut(qh);
                    for (v, t) in lo.iter_mut().zip(hq) {
                        *v *= *t;
                    }
                    // Bins qh..gh mirror onto gh - y, i.e. hq[gh - qh], hq[gh - qh - 1], ...
                    for (v, t) in hi.iter_mut().zip(hq[..gh - qh + 1].iter().rev()) {
                        *v *= *t;
                    }
                }
                fy.1.process_with_scratch(block, scratch);
                for (c, out) in kept.chunks_exact_mut(h).enumerate() {
                    out.copy_from_slice(&block[c * gh + top..c * gh + top + h]);
                }
            },
        );
        // 3. Rows back: gather LINES rows from the column-major block, inverse, write the window.
        let (cols, fx) = (&self.cols, &self.fx);
        output.par_chunks_mut(w * LINES).enumerate().for_each_init(
            || (vec![ZERO; LINES * gw], vec![ZERO; sx]),
            |(lines, scratch), (t, out)| {
                let y0 = t * LINES;
                let n = out.len() / w;
                let lines = &mut lines[..n * gw];
                for (x, col) in cols.chunks_exact(h).enumerate() {
                    for (r, v) in col[y0..y0 + n].iter().enumerate() {
                        lines[r * gw + x] = *v;
                    }
                }
                fx.1.process_with_scratch(lines, scratch);
                for (o, l) in out.chunks_exact_mut(w).zip(lines.chunks_exact(gw)) {
                    o.copy_from_slice(&l[left..left + w]);
                }
            },
        );
        Ok(())
    }
}

/// H at the quadrant's bins, times `1 / (gw gh)` (both FFTs unnormalised), column-major, columns over
/// the pool: [`Transfer::weight_phase`] (the core's definition, f64), then [`sin_cos`] of the phase, the
/// same H as [`Transfer::value`] to f32 rounding (tested).
fn quadrant(t: &Transfer, gw: usize, gh: usize) -> Vec<Complex32> {
    let qh = gh / 2 + 1;
    let scale = 1.0 / (gw as f64 * gh as f64);
    let mut q = vec![ZERO; (gw / 2 + 1) * qh];
    q.par_chunks_mut(qh).enumerate().for_each(|(x, col)| {
        for (y, v) in col.iter_mut().enumerate() {
            *v = match t.weight_phase(x, y) {
                Some((w, p)) => {
                    let (s, c) = sin_cos(p);
                    let w = w * scale;
                    Complex32::new((w * c) as f32, (w * s) as f32)
                }
                None => ZERO,
            };
        }
    });
    q
}

/// (sin, cos) of `p` to ~1e-9 absolute: enough for an f32 result (H is stored in f32;
/// its relative rounding is 6e-8) and no libm call. `p` is reduced by the nearest multiple of pi/2 (the
/// integer by the 1.5 * 2^52 rounding trick, plain f64 adds), leaving |t| <= pi/4 + 1e-11 for |p| <
/// 1e6 rad (`k HI` is exact for |k| < 2^20; beyond, std's `sin_cos`), and the Taylor series of sin to t^11 and
/// of cos to t^12 (truncation below 1e-11 at pi/4) pick the quadrant.
fn sin_cos(p: f64) -> (f64, f64) {
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: x + ROUND - ROUND rounds x to an integer
    // pi/2 in two parts (the high part has 33 significant bits, so k * HI is exact for |k| < 2^20).
    const HI: f64 = 1.570_796_326_734_125_6; // 0x1.921fb544p+0
    const LO: f64 = 6.077_100_506_506_192e-11;
    if p.is_nan() || p.abs() >= 1.0e6 {
        return p.sin_cos(); // beyond the exact k * HI (and NaN): the platform's
    }
    let k = (p * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let t = (p - k * HI) - k * LO;
    let t2 = t * t;
    let s = t
        * (1.0
            + t2 * (-1.0 / 6.0
                + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0 + t2 * (1.0 / 362_880.0 + t2 * (-1.0 / 39_916_800.0))))));
    let c = 1.0
        + t2 * (-0.5
            + t2 * (1.0 / 24.0
                + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40_320.0 + t2 * (-1.0 / 3_628_800.0 + t2 / 479_001_600.0)))));
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fft::{RustFft, smooth_5};
    use crate::reference::{AsmOptions, AsmPropagator, Padding};
    use crate::test_support::{field_of, rel_l2, speckle};
    use rph_core::longhop::{Fft2, HopWork};
    use rph_core::optics::{Colour, Optics, OpticsParams};

    /// The fused hop against the unfused one (same plan, same FFTs: they differ by f32 rounding in
    /// another order, bound 1e-6 relative L2, 40x the f32 epsilon of 1.2e-7 for ~20 roundings) and both
    /// against the f64 padded ASM with the same taper (bound 1e-3, as tests/tests/longhop.rs), on odd
    /// sizes (window and grid not multiples of BLOCK or LINES), all three colours.
    #[test]
    fn fused_hop_matches_the_unfused_hop_and_the_f64_reference() {
        let (w, h, z, taper) = (203usize, 77usize, -15e-3, 0.1);
        let optics: Optics =
            OpticsParams { width: w as u32, height: h as u32, ..OpticsParams::default() }.validate().unwrap();
        let x = speckle(w * h, 0x5EED);
        for colour in Colour::ALL {
            let (mw, mh) = FullFrame::min_grid(&optics, colour, z, taper).unwrap();
            let grid = (smooth_5(mw).unwrap(), smooth_5(mh).unwrap());
            let plan = FullFrame::with_grid(&optics, colour, z, taper, grid).unwrap();
            let mut fused = FusedHop::new(&plan, w, h).unwrap();
            let mut a = vec![ZERO; w * h];
            fused.run(&x, &mut a).unwrap();
            // A second run on the reused buffers gives the same bits.
            let mut a2 = vec![ZERO; w * h];
            fused.run(&x, &mut a2).unwrap();
            assert_eq!(a, a2);

            let mut planner = FftPlanner::new();
            let fft = Fft2 { x: RustFft::new(&mut planner, grid.0), y: RustFft::new(&mut planner, grid.1) };
            let mut work = vec![ZERO; plan.work_len()];
            let mut column = vec![ZERO; plan.column_len()];
            let mut table = vec![ZERO; plan.work_len()];
            plan.transfer().fill(&mut table).unwrap();
            let mut b = vec![ZERO; w * h];
            plan.run(&fft, &x, &mut b, HopWork::new(&mut work, &mut column).with_table(Some(&table))).unwrap();
            let e_unfused = rel_l2(&a, &b);

            let options = AsmOptions { padding: Padding::SpreadMultiple(3.0), taper, aperture: None };
            let want = AsmPropagator::with_cache_limit(0)
                .propagate(&field_of(w, h, &x), &optics, colour, z, &options)
                .unwrap();
            let (e_fused, e_ref) = (rel_l2(&a, want.data()), rel_l2(&b, want.data()));
            println!(
                "{colour:?} {grid:?}: fused vs unfused {e_unfused:.2e}, vs f64 {e_fused:.2e} (unfused {e_ref:.2e})"
            );
            assert!(e_unfused <= 1e-6, "{colour:?}: {e_unfused}");
            assert!(e_fused <= 1e-3 && e_ref <= 1e-3, "{colour:?}: {e_fused} {e_ref}");
        }
        // The quadrant is Transfer::value times 1 / (gw gh), to f32 rounding (relative 2^-23 of |H| <= 1,
        // twice: the product and the scale; bound 3e-7).
        let plan = FullFrame::with_grid(&optics, Colour::Red, z, taper, (400, 300)).unwrap();
        let q = quadrant(plan.transfer(), 400, 300);
        let mut worst = 0.0f32;
        for x in 0..=200 {
            for y in 0..=150 {
                let want = plan.transfer().value(x, y);
                worst = worst.max((q[x * 151 + y] * (400.0 * 300.0) - want).norm());
            }
        }
        assert!(worst < 3e-7, "{worst}");
        // sin_cos against std over the phases a hop sees (|p| up to 1e6 rad) and the quadrant edges.
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let p = (i as f64 - 100_000.0) * 9.999_37 + (i % 7) as f64 * std::f64::consts::FRAC_PI_4;
            let p = if i % 1000 == 0 { p * 100.0 } else { p };
            let ((s, c), (s0, c0)) = (sin_cos(p), p.sin_cos());
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 1e-9, "{worst}");
        // Wrong buffer lengths are refused.
        let plan = FullFrame::with_grid(&optics, Colour::Green, z, taper, (400, 300)).unwrap();
        let mut fused = FusedHop::new(&plan, w, h).unwrap();
        let mut out = vec![ZERO; w * h];
        assert!(fused.run(&x[1..], &mut out).is_err());
        assert!(fused.run(&x, &mut out[1..]).is_err());
    }
}
