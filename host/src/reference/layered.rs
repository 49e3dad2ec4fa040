//! The float64 model of the layered pipeline (docs/DESIGN.md section 3), one for every f64 user: the
//! layer loop ([`run_layers`]: propagate across the gap, composite the layer, skip the propagation while
//! the field is dark), and the core's C-RSD step in f64 ([`Taps`], [`step`], [`front_crsd`]).
//!
//! [`super::composite`] runs the loop with exact ASM gaps; the trainer (`crate::train::model`, forward and
//! reverse) and the cross-crate pipeline tests run it with the core's kernels. The step is a K x K
//! convolution of the frame with zero outside it (`out(x, y) = sum tap(dx, dy) u(x - dx, y - dy)`,
//! `rph_core::crsd`), separable or 2-D; its adjoint is the correlation with the conjugate taps
//! (`g_in(x) = sum conj(tap(d)) g_out(x + d)`).

use num_complex::Complex64;
use rph_core::kernel::Kernel;

/// The layer loop: for each of `count` layers, `gap(l, field)` across the gap before layer `l` (not before
/// layer 0, nor while nothing is lit: a dark field stays dark), then `layer(l, field)`, which composites
/// layer `l` and says whether it lit anything. Returns whether anything was lit.
pub fn run_layers<F, E>(
    count: usize,
    field: &mut F,
    mut gap: impl FnMut(usize, &mut F) -> Result<(), E>,
    mut layer: impl FnMut(usize, &mut F) -> Result<bool, E>,
) -> Result<bool, E> {
    let mut lit = false;
    for l in 0..count {
        if l > 0 && lit {
            gap(l, field)?;
        }
        lit |= layer(l, field)?;
    }
    Ok(lit)
}

/// The front field of a `w x h` frame through the core's gap kernels in f64 (`taps[l - 1]` is the gap
/// before layer `l`): [`run_layers`] with [`step`], zero to start; `layer` composites one layer in place.
pub fn front_crsd(
    taps: &[Taps],
    w: usize,
    h: usize,
    mut layer: impl FnMut(usize, &mut [Complex64]) -> bool,
) -> Vec<Complex64> {
    let zero = Complex64::new(0.0, 0.0);
    let mut u = vec![zero; w * h];
    let (mut next, mut scratch) = (vec![zero; w * h], vec![zero; w * h]);
    let gap = |l: usize, u: &mut Vec<Complex64>| -> Result<(), std::convert::Infallible> {
        step(&taps[l - 1], u, &mut next, &mut scratch, w, h);
        std::mem::swap(u, &mut next);
        Ok(())
    };
    run_layers(taps.len() + 1, &mut u, gap, |l, u| Ok(layer(l, u))).unwrap_or_else(|e| match e {});
    u
}

/// The taps of one gap kernel in f64, indexed `d + r`.
#[derive(Clone, Debug, PartialEq)]
pub enum Taps {
    /// `g (x) g`: the 1-D taps.
    Separable(Vec<Complex64>),
    /// 2-D taps, row `dy + r`, column `dx + r`.
    Full(Vec<Vec<Complex64>>),
}

impl Taps {
    /// The taps the core applies for `kernel` (its design taps; the core's F32 path rounds them to f32,
    /// its Q4.12 path to Q1.15: both within the fixed-point error the forward test allows).
    pub fn of(kernel: &Kernel) -> Taps {
        let r = kernel.r() as i32;
        if kernel.is_separable() {
            Taps::Separable((-r..=r).map(|d| kernel.tap_1d(d).unwrap_or_default()).collect())
        } else {
            Taps::Full((-r..=r).map(|dy| (-r..=r).map(|dx| kernel.tap(dx, dy)).collect()).collect())
        }
    }

    /// The adjoint's taps: conjugated and reversed (so that [`step`] with them is the correlation).
    pub fn adjoint(&self) -> Taps {
        match self {
            Taps::Separable(g) => Taps::Separable(g.iter().rev().map(|v| v.conj()).collect()),
            Taps::Full(t) => {
                Taps::Full(t.iter().rev().map(|row| row.iter().rev().map(|v| v.conj()).collect()).collect())
            }
        }
    }
}

/// `out(x) += sum_d g(d) src(x - d)` along one row of length `w`, zero outside.
fn row_conv_add(g: &[Complex64], src: &[Complex64], out: &mut [Complex64]) {
    let w = src.len();
    let r = (g.len() / 2) as isize;
    for (i, &t) in g.iter().enumerate() {
        let d = i as isize - r;
        // out[x] += t * src[x - d] for 0 <= x - d < w.
        let (x0, x1) = ((d.max(0)) as usize, ((w as isize + d).min(w as isize)).max(0) as usize);
        if x0 >= x1 {
            continue;
        }
        let s0 = (x0 as isize - d) as usize;
        for (o, s) in out[x0..x1].iter_mut().zip(&src[s0..s0 + (x1 - x0)]) {
            *o += t * s;
        }
    }
}

/// One step of the frame `u` (`w x h`, row-major) into `out` (`scratch`: `w * h`, used by the separable
/// form).
pub fn step(taps: &Taps, u: &[Complex64], out: &mut [Complex64], scratch: &mut [Complex64], w: usize, h: usize) {
    let zero = Complex64::new(0.0, 0.0);
    match taps {
        Taps::Separable(g) => {
            scratch.fill(zero);
            for (src, dst) in u.chunks_exact(w).zip(scratch.chunks_exact_mut(w)) {
                row_conv_add(g, src, dst);
            }
            columns(g, scratch, out, w, h);
        }
        Taps::Full(t) => {
            out.fill(zero);
            let r = (t.len() / 2) as isize;
            for y in 0..h {
                let dst = &mut out[y * w..(y + 1) * w];
                for (j, row_taps) in t.iter().enumerate() {
                    let sy = y as isize - (j as isize - r);
                    if sy < 0 || sy >= h as isize {
                        continue;
                    }
                    let sy = sy as usize;
                    row_conv_add(row_taps, &u[sy * w..(sy + 1) * w], dst);
                }
            }
        }
    }
}

/// `out(x, y) = sum_d g(d) src(x, y - d)`, zero outside.
fn columns(g: &[Complex64], src: &[Complex64], out: &mut [Complex64], w: usize, h: usize) {
    out.fill(Complex64::new(0.0, 0.0));
    let r = (g.len() / 2) as isize;
    for y in 0..h {
        let dst = &mut out[y * w..(y + 1) * w];
        for (i, &t) in g.iter().enumerate() {
            let sy = y as isize - (i as isize - r);
            if sy < 0 || sy >= h as isize {
                continue;
            }
            let s = &src[sy as usize * w..(sy as usize + 1) * w];
            for (o, v) in dst.iter_mut().zip(s) {
                *o += t * v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::testing::{dot, random_field};

    fn taps_sep() -> Taps {
        Taps::Separable(random_field(5, 1, 3))
    }
    fn taps_full() -> Taps {
        Taps::Full((0..3).map(|i| random_field(3, 1, 10 + i)).collect())
    }

    #[test]
    fn matches_direct_sum_and_adjoint_identity() {
        let (w, h) = (7, 5);
        for taps in [taps_sep(), taps_full()] {
            let u = random_field(w, h, 1);
            let mut out = vec![Complex64::default(); w * h];
            let mut scratch = out.clone();
            step(&taps, &u, &mut out, &mut scratch, w, h);
            // Direct sum with zero outside the frame.
            let tap = |dx: isize, dy: isize| match &taps {
                Taps::Separable(g) => g[(dx + 2) as usize] * g[(dy + 2) as usize],
                Taps::Full(t) => t[(dy + 1) as usize][(dx + 1) as usize],
            };
            let r: isize = if matches!(taps, Taps::Separable(_)) { 2 } else { 1 };
            for y in 0..h as isize {
                for x in 0..w as isize {
                    let mut s = Complex64::default();
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let (sx, sy) = (x - dx, y - dy);
                            if (0..w as isize).contains(&sx) && (0..h as isize).contains(&sy) {
                                s += tap(dx, dy) * u[(sy * w as isize + sx) as usize];
                            }
                        }
                    }
                    assert!((s - out[(y * w as isize + x) as usize]).norm() < 1e-12);
                }
            }
            // <A u, v> = <u, A^H v> to rounding.
            let v = random_field(w, h, 2);
            let mut ahv = vec![Complex64::default(); w * h];
            step(&taps.adjoint(), &v, &mut ahv, &mut scratch, w, h);
            let (a, b) = (dot(&out, &v), dot(&u, &ahv));
            assert!((a - b).norm() < 1e-12 * a.norm().max(1.0), "{a} vs {b}");
        }
    }
}
