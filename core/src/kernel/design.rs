//! Kernel design arithmetic: the band-limited ASM transfer function, weighted least squares over a
//! symmetric basis, and the dense gain check. All f64, fixed-size arrays, no allocation.
//!
//! Every kernel here is 8-fold symmetric (the ASM transfer function depends on fx^2 + fy^2 only), so a
//! K x K kernel is given by its distinct taps `c[p][q]`, p >= q >= 0, and its frequency response is real
//! basis functions times complex coefficients:
//! `G(wx, wy) = sum_{p >= q} c_pq B_pq(wx, wy)`, `B_pq = C_p(wx) C_q(wy) + C_q(wx) C_p(wy)` (one term when
//! p = q), `C_0 = 1`, `C_n(w) = 2 cos(n w)`. The 1-D kernels of the separable design are the same with one
//! axis. Sums over a frequency grid run over one octant with multiplicities.

use core::f64::consts::{PI, TAU};

use num_complex::Complex64;

use super::{MAX_DISTINCT, MAX_R};

/// Points per axis of the grid the 2-D least squares are fitted on (one period, FFT frequencies).
pub const FIT_GRID_2D: usize = 128;
/// Points per axis of the grid the 2-D gain, energy and renormalisation are evaluated on.
pub const CHECK_GRID_2D: usize = 256;
/// Points of the grid the 1-D (separable) least squares are fitted on.
pub const FIT_GRID_1D: usize = 1024;
/// Points of the grid the 1-D gain is evaluated on.
pub const CHECK_GRID_1D: usize = 4096;
/// Points per axis of the grid the plain crop is the inverse DFT of (2-D and 1-D).
pub const CROP_GRID: usize = 1024;
/// Iterations of the gain-constraint reweighting.
const BOUND_ITERATIONS: usize = 16;
/// Weight of out-of-band points in a band fit (relative to in-band points): only enough to keep the
/// normal equations regular. At 1e-3 the out-of-band term (|G| ~ 1 over a fifth of the grid) outweighed
/// the in-band error and the larger kernels spent their taps suppressing it: the in-band error *rose*
/// with K past 9 (1-D, 0.25 mm, 520 nm: 2.5e-3 at K = 9, 5.1e-3 at K = 13); at 1e-5, 2.0e-3 and 1.3e-3.
const OUT_OF_BAND_WEIGHT: f64 = 1e-5;
/// The out-of-band weight of the second 2-D reweighting ([`fit2`]).
const OUT_OF_BAND_WEIGHT_2D_ALT: f64 = 1e-3;
/// Iterations of the ADMM gain-bounded least squares ([`bounded_fit`]) for kernels up to K = 11: converged
/// to 3 digits for the 1-D fits; about 10 ms per 1-D kernel.
const ADMM_ITERATIONS: usize = 600;
/// Iterations at K = 13, which converges more slowly (at 600 its in-band error is 1.6e-3, at 1500 6.9e-4).
const ADMM_ITERATIONS_K13: usize = 1500;
/// ADMM penalty (the objective's in-band weight is 1).
const ADMM_RHO: f64 = 1.0;
/// The gain bound ADMM enforces on the fit grid; the caller's exact scaling on the finer check grid
/// removes whatever overshoot remains between fit points.
const ADMM_GAIN: f64 = 0.9995;

/// Physical parameters of one propagation, in the form the design loops use.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Propagation {
    /// k z = 2 pi z / lambda.
    pub kz: f64,
    /// `kz mod 2 pi`: the carrier phase.
    pub kz_mod: f64,
    /// lambda / (2 pitch): sin of the angle at Nyquist, so `s = u * s_nyquist` for u = f / f_N.
    pub s_nyquist: f64,
}

impl Propagation {
    pub(crate) fn new(z: f64, wavelength: f64, pitch: f64) -> Self {
        let kz = TAU * z / wavelength;
        Propagation { kz, kz_mod: kz % TAU, s_nyquist: wavelength / (2.0 * pitch) }
    }

    /// The carrier-free phase `-kz s^2 / (1 + sqrt(1 - s^2))` at `s^2`, or `None` if evanescent.
    fn relative_phase(&self, s2: f64) -> Option<f64> {
        if s2 >= 1.0 {
            return None;
        }
        Some(-self.kz * s2 / (1.0 + libm::sqrt(1.0 - s2)))
    }

    /// The full 2-D transfer function (carrier included) at normalised frequencies u = f / f_N.
    pub(crate) fn h2(&self, ux: f64, uy: f64) -> Complex64 {
        let s2 = (ux * ux + uy * uy) * self.s_nyquist * self.s_nyquist;
        match self.relative_phase(s2) {
            Some(p) => Complex64::from_polar(1.0, self.kz_mod + p),
            None => Complex64::new(0.0, 0.0),
        }
    }

    /// The carrier-free 1-D transfer function of one axis.
    pub(crate) fn h1(&self, u: f64) -> Complex64 {
        let s2 = u * u * self.s_nyquist * self.s_nyquist;
        match self.relative_phase(s2) {
            Some(p) => Complex64::from_polar(1.0, p),
            None => Complex64::new(0.0, 0.0),
        }
    }
}

/// Multiplicity of a folded index `a` in 0..=n/2 of an n-point grid (0 and n/2 once, the others twice).
fn mult1(a: usize, n: usize) -> f64 {
    if a == 0 || 2 * a == n { 1.0 } else { 2.0 }
}

/// Frequency of bin `a` of an n-point fit grid as a fraction of Nyquist: `2 a / n`.
#[inline(always)]
fn grid_u(a: usize, n: usize) -> f64 {
    2.0 * a as f64 / n as f64
}

/// Whether a frequency `u` (fraction of Nyquist) lies in the band, with slack for the grid's rounding.
#[inline(always)]
fn in_band(u: f64, band: f64) -> bool {
    u <= band + 1e-12
}

/// [`cos_row`] at bin `a` of an n-point fit grid (`w = 2 pi a / n`, rounded as `PI * 2 a / n`).
#[inline(always)]
fn cos_row_at(a: usize, n: usize, r: usize) -> [f64; MAX_R + 1] {
    cos_row(PI * 2.0 * a as f64 / n as f64, r)
}

/// Keeps the higher-scoring of the best fit so far and a new one (the reweighted loops' running choice).
#[inline(always)]
fn keep_best<const N: usize>(best: &mut (f64, [Complex64; N]), score: f64, fit: [Complex64; N]) {
    if score > best.0 {
        *best = (score, fit);
    }
}

/// Multiplicity of an octant point (a, b), b <= a, of an n-point grid: the two axes' [`mult1`], twice off
/// the diagonal (the point and its mirror (b, a)).
#[inline(always)]
fn mult2(a: usize, b: usize, n: usize) -> f64 {
    mult1(a, n) * mult1(b, n) * if a == b { 1.0 } else { 2.0 }
}

/// The octant points (a, b), b <= a, of an n-point fit grid in the order of the fits' arrays (a outer).
#[inline(always)]
fn octant(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..=n / 2).flat_map(|a| (0..=a).map(move |b| (a, b)))
}

/// Index of the distinct tap (p, q), p >= q.
pub(crate) fn idx(p: usize, q: usize) -> usize {
    p * (p + 1) / 2 + q
}

/// `C_n(w)` for n = 0..=r.
fn cos_row(w: f64, r: usize) -> [f64; MAX_R + 1] {
    let mut c = [0.0; MAX_R + 1];
    c[0] = 1.0;
    for (n, v) in c.iter_mut().enumerate().take(r + 1).skip(1) {
        *v = 2.0 * libm::cos(n as f64 * w);
    }
    c
}

/// The 2-D basis vector at one frequency from the two `cos_row`s.
fn basis2(cx: &[f64; MAX_R + 1], cy: &[f64; MAX_R + 1], r: usize, out: &mut [f64; MAX_DISTINCT]) {
    for p in 0..=r {
        for q in 0..=p {
            out[idx(p, q)] = if p == q { cx[p] * cy[p] } else { cx[p] * cy[q] + cx[q] * cy[p] };
        }
    }
}

/// `sum c_j b_j`.
fn combine(c: &[Complex64], b: &[f64]) -> Complex64 {
    let mut g = Complex64::new(0.0, 0.0);
    for (cj, bj) in c.iter().zip(b) {
        g += cj * bj;
    }
    g
}

/// Frequency response of a symmetric 2-D kernel given by its distinct taps, at u = f / f_N.
pub(crate) fn response2(c: &[Complex64; MAX_DISTINCT], r: usize, ux: f64, uy: f64) -> Complex64 {
    let mut b = [0.0; MAX_DISTINCT];
    basis2(&cos_row(PI * ux, r), &cos_row(PI * uy, r), r, &mut b);
    combine(&c[..idx(r, r) + 1], &b[..idx(r, r) + 1])
}

/// Frequency response of a symmetric 1-D kernel `g[0..=r]`.
pub(crate) fn response1(g: &[Complex64; MAX_R + 1], r: usize, u: f64) -> Complex64 {
    let c = cos_row(PI * u, r);
    combine(&g[..=r], &c[..=r])
}

/// Normal equations of a weighted least-squares fit with a real basis and complex targets.
#[allow(clippy::needless_range_loop)]
struct Normal<const N: usize> {
    m: [[f64; N]; N],
    rhs: [Complex64; N],
    n: usize,
}

#[allow(clippy::needless_range_loop)]
impl<const N: usize> Normal<N> {
    fn new(n: usize) -> Self {
        Normal { m: [[0.0; N]; N], rhs: [Complex64::new(0.0, 0.0); N], n }
    }

    fn add(&mut self, b: &[f64], target: Complex64, w: f64) {
        for i in 0..self.n {
            let wb = w * b[i];
            self.rhs[i] += target * wb;
            for j in 0..=i {
                self.m[i][j] += wb * b[j];
            }
        }
    }

    /// Cholesky solve (the matrix is symmetric positive definite for a valid grid), with a tiny ridge.
    fn solve(self) -> Option<[Complex64; N]> {
        let x = Cholesky::new(&self.m, self.n)?.solve(&self.rhs);
        if x[..self.n].iter().all(|v| v.re.is_finite() && v.im.is_finite()) { Some(x) } else { None }
    }
}

/// A Cholesky factor of a real symmetric positive definite N x N matrix (first `n` rows), for solving with
/// many right-hand sides.
#[allow(clippy::needless_range_loop)]
struct Cholesky<const N: usize> {
    l: [[f64; N]; N],
    n: usize,
}

#[allow(clippy::needless_range_loop)]
impl<const N: usize> Cholesky<N> {
    /// Factor `m` (lower triangle used) with a tiny ridge; `None` if it is not positive definite.
    fn new(m: &[[f64; N]; N], n: usize) -> Option<Self> {
        let mut scale = 0.0f64;
        for i in 0..n {
            scale = scale.max(m[i][i]);
        }
        if scale.is_nan() || scale <= 0.0 {
            return None;
        }
        let mut l = [[0.0f64; N]; N];
        for i in 0..n {
            for j in 0..=i {
                let mut s = m[i][j] + if i == j { 1e-13 * scale } else { 0.0 };
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if i == j {
                    if s.is_nan() || s <= 0.0 {
                        return None;
                    }
                    l[i][i] = libm::sqrt(s);
                } else {
                    l[i][j] = s / l[j][j];
                }
            }
        }
        Some(Cholesky { l, n })
    }

    fn solve(&self, rhs: &[Complex64; N]) -> [Complex64; N] {
        let (l, n) = (&self.l, self.n);
        let mut y = [Complex64::new(0.0, 0.0); N];
        for i in 0..n {
            let mut s = rhs[i];
            for k in 0..i {
                s -= y[k] * l[i][k];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [Complex64::new(0.0, 0.0); N];
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s -= x[k] * l[k][i];
            }
            x[i] = s / l[i][i];
        }
        x
    }
}

/// Gain-bounded weighted least squares by ADMM: minimise `sum_i wm_i |B_i c - t_i|^2` subject to
/// `|B_i c| <= ADMM_GAIN` at every fit point (a second-order cone program, convex), with the split
/// `z_i = B_i c`: a fixed linear solve for `c`, a projection of each `z_i` onto the disc, and a dual
/// update, `iterations` times. The constraint terms weigh each point by its grid multiplicity
/// `mult_i`. `basis(i, out)` writes the real basis row of point i. This is the solver the reweighting
/// ([`fit1`], [`fit2`]) approximates; it keeps about 0.999 of the in-band energy where the reweighting
/// plateaus near 0.99 (docs/KERNELS.md).
#[allow(clippy::needless_range_loop)]
fn bounded_fit<const N: usize, const P: usize>(
    nd: usize,
    basis: &dyn Fn(usize, &mut [f64; N]),
    wm: &[f64; P],
    mult: &[f64; P],
    target: &[Complex64; P],
    iterations: usize,
) -> Option<[Complex64; N]> {
    let zero = Complex64::new(0.0, 0.0);
    let mut m = [[0.0f64; N]; N];
    let mut rhs0 = [zero; N];
    let mut b = [0.0f64; N];
    for i in 0..P {
        basis(i, &mut b);
        let w = wm[i] + ADMM_RHO * mult[i];
        for p in 0..nd {
            rhs0[p] += target[i] * (wm[i] * b[p]);
            for q in 0..=p {
                m[p][q] += w * b[p] * b[q];
            }
        }
    }
    let chol = Cholesky::<N>::new(&m, nd)?;
    let mut z = [zero; P];
    let mut u = [zero; P];
    let mut c = [zero; N];
    for _ in 0..iterations {
        let mut rhs = rhs0;
        for i in 0..P {
            basis(i, &mut b);
            let d = (z[i] - u[i]) * (ADMM_RHO * mult[i]);
            for p in 0..nd {
                rhs[p] += d * b[p];
            }
        }
        c = chol.solve(&rhs);
        for i in 0..P {
            basis(i, &mut b);
            let v = combine(&c[..nd], &b[..nd]);
            let w = v + u[i];
            let mag = w.norm();
            z[i] = if mag > ADMM_GAIN { w * (ADMM_GAIN / mag) } else { w };
            u[i] = w - z[i];
        }
    }
    if c[..nd].iter().all(|v| v.re.is_finite() && v.im.is_finite()) { Some(c) } else { None }
}

/// Octant of the 2-D fit grid: `(a, b)` with `FIT_GRID_2D / 2 >= a >= b >= 0`.
const OCTANT_2D: usize = (FIT_GRID_2D / 2 + 1) * (FIT_GRID_2D / 2 + 2) / 2;
const HALF_1D: usize = FIT_GRID_1D / 2 + 1;

/// Plain crop of the 2-D impulse response: the centre K x K of the inverse DFT of H on a
/// [`CROP_GRID`]^2 grid (the same as an unweighted least-squares fit over that grid).
pub(crate) fn crop2(prop: &Propagation, r: usize) -> [Complex64; MAX_DISTINCT] {
    let n = CROP_GRID;
    let mut c = [Complex64::new(0.0, 0.0); MAX_DISTINCT];
    for a in 0..=n / 2 {
        let ux = grid_u(a, n);
        let cx = cos_row(PI * ux, r);
        for b in 0..=a {
            let uy = grid_u(b, n);
            let h = prop.h2(ux, uy);
            if h.re == 0.0 && h.im == 0.0 {
                continue;
            }
            let cy = cos_row(PI * uy, r);
            let m = mult2(a, b, n);
            for p in 0..=r {
                for q in 0..=p {
                    // C_n = 2 cos(n w) for n > 0: the tap needs cos(p wx) cos(q wy), symmetrised over the swap.
                    let hp = |v: &[f64; MAX_R + 1], k: usize| if k == 0 { 1.0 } else { 0.5 * v[k] };
                    let s = 0.5 * (hp(&cx, p) * hp(&cy, q) + hp(&cx, q) * hp(&cy, p));
                    c[idx(p, q)] += h * (m * s);
                }
            }
        }
    }
    let norm = 1.0 / (n as f64 * n as f64);
    for v in c.iter_mut() {
        *v *= norm;
    }
    c
}

/// Plain crop of the 1-D carrier-free impulse response on a [`CROP_GRID`]-point grid.
pub(crate) fn crop1(prop: &Propagation, r: usize) -> [Complex64; MAX_R + 1] {
    let n = CROP_GRID;
    let mut g = [Complex64::new(0.0, 0.0); MAX_R + 1];
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        let h = prop.h1(u);
        let c = cos_row(PI * u, r);
        for k in 0..=r {
            let ck = if k == 0 { 1.0 } else { 0.5 * c[k] };
            g[k] += h * (mult1(a, n) * ck);
        }
    }
    for v in g.iter_mut() {
        *v /= n as f64;
    }
    g
}

/// Weighted least squares of a symmetric 2-D kernel to H over the square band |ux|, |uy| <= `band`
/// (out-of-band points weigh [`OUT_OF_BAND_WEIGHT`], or 1 when `band >= 1`), reweighted
/// [`BOUND_ITERATIONS`] times to push max |G| towards 1. The caller scales the result to max |G| <= 1.
///
/// ADMM is not used in 2-D: on the 2145-point octant it costs 0.1-0.6 s per kernel (28 distinct taps) for
/// an in-band error at most 2.8x lower (K <= 9) and none at K >= 11 (measured by
/// `solvers_compared_on_one_gap`), so the 2-D designs stay with the reweighting.
///
/// The reweighting runs twice, with the out-of-band weight at [`OUT_OF_BAND_WEIGHT`] and at the earlier
/// 1e-3 ([`OUT_OF_BAND_WEIGHT_2D_ALT`]), and the lower in-band error wins: in 2-D the reweighting with the
/// small weight loses up to K = 9 (K = 5: 4.4e-2 against 3.2e-2 at 520 nm) and wins from K = 11 on.
pub(crate) fn fit2(prop: &Propagation, r: usize, band: f64) -> Option<[Complex64; MAX_DISTINCT]> {
    let a = fit2_with(prop, r, band, Solver::Reweighted, OUT_OF_BAND_WEIGHT)?;
    let b = fit2_with(prop, r, band, Solver::Reweighted, OUT_OF_BAND_WEIGHT_2D_ALT)?;
    Some(if band_error2(&b, r, prop, band) < band_error2(&a, r, prop, band) { b } else { a })
}

/// Which gain-bounded solver a fit uses (tests compare them; designs use the best).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Solver {
    /// Iteratively reweighted least squares only.
    Reweighted,
    /// ADMM only.
    Admm,
    /// Both; the one with the lower in-band error after scaling to max |G| <= 1.
    Best,
}

fn fit2_with(
    prop: &Propagation,
    r: usize,
    band: f64,
    solver: Solver,
    out_of_band_weight: f64,
) -> Option<[Complex64; MAX_DISTINCT]> {
    let n = FIT_GRID_2D;
    let nd = idx(r, r) + 1;
    let mut weight = [1.0f64; OCTANT_2D];
    let mut target = [Complex64::new(0.0, 0.0); OCTANT_2D];
    // Initial weights and targets.
    for (i, (a, b)) in octant(n).enumerate() {
        let (ux, uy) = (grid_u(a, n), grid_u(b, n));
        let inside = in_band(ux, band) && in_band(uy, band);
        weight[i] = if inside { 1.0 } else { out_of_band_weight };
        target[i] = if inside { prop.h2(ux, uy) } else { Complex64::new(0.0, 0.0) };
    }
    // The fit grid's cosine rows, evaluated once for every pass below.
    let mut rows = [[0.0f64; MAX_R + 1]; FIT_GRID_2D / 2 + 1];
    for (a, row) in rows.iter_mut().enumerate() {
        *row = cos_row_at(a, n, r);
    }
    let mut c = [Complex64::new(0.0, 0.0); MAX_DISTINCT];
    let mut best = (f64::NEG_INFINITY, c);
    let mut b = [0.0; MAX_DISTINCT];
    for it in 0..=BOUND_ITERATIONS {
        let mut normal = Normal::<MAX_DISTINCT>::new(nd);
        for (i, (a, bb)) in octant(n).enumerate() {
            basis2(&rows[a], &rows[bb], r, &mut b);
            normal.add(&b[..nd], target[i], weight[i] * mult2(a, bb, n));
        }
        c = normal.solve()?;
        keep_best(&mut best, score2(&c, r, band), c);
        if it == BOUND_ITERATIONS {
            break;
        }
        // Reweight: points whose gain exceeds 1 get more weight and a target of modulus just below 1.
        for (i, (a, bb)) in octant(n).enumerate() {
            basis2(&rows[a], &rows[bb], r, &mut b);
            let g = combine(&c[..nd], &b[..nd]);
            let mag = g.norm();
            if mag > 0.999 {
                weight[i] = (weight[i] * 3.0).min(1e6);
                let (ux, uy) = (grid_u(a, n), grid_u(bb, n));
                let inside = in_band(ux, band) && in_band(uy, band);
                target[i] = if inside { prop.h2(ux, uy) * 0.999 } else { g * (0.999 / mag) };
            }
        }
    }
    // The exact constrained solution (ADMM) on the original weights; keep whichever scores higher.
    let mut at = [(0u8, 0u8); OCTANT_2D];
    let (mut wm, mut mult, mut t0) = ([0.0f64; OCTANT_2D], [0.0f64; OCTANT_2D], [Complex64::new(0.0, 0.0); OCTANT_2D]);
    for (i, (a, bb)) in octant(n).enumerate() {
        let (ux, uy) = (grid_u(a, n), grid_u(bb, n));
        let inside = in_band(ux, band) && in_band(uy, band);
        at[i] = (a as u8, bb as u8);
        mult[i] = mult2(a, bb, n);
        wm[i] = mult[i] * if inside { 1.0 } else { out_of_band_weight };
        t0[i] = if inside { prop.h2(ux, uy) } else { Complex64::new(0.0, 0.0) };
    }
    let basis = |i: usize, out: &mut [f64; MAX_DISTINCT]| {
        let (a, bb) = at[i];
        basis2(&rows[a as usize], &rows[bb as usize], r, out);
    };
    if solver == Solver::Reweighted {
        return Some(best.1);
    }
    let admm = bounded_fit::<MAX_DISTINCT, OCTANT_2D>(nd, &basis, &wm, &mult, &t0, ADMM_ITERATIONS)?;
    if solver == Solver::Admm || band_error2(&admm, r, prop, band) < band_error2(&best.1, r, prop, band) {
        return Some(admm);
    }
    Some(best.1)
}

/// In-band energy after scaling to max |G| = 1 on the 2-D fit grid (the selection score of [`fit2`]).
fn score2(c: &[Complex64; MAX_DISTINCT], r: usize, band: f64) -> f64 {
    let n = FIT_GRID_2D;
    let nd = idx(r, r) + 1;
    let mut b = [0.0; MAX_DISTINCT];
    let (mut max, mut eb, mut wb) = (0.0f64, 0.0, 0.0);
    for a in 0..=n / 2 {
        let cx = cos_row_at(a, n, r);
        for bb in 0..=a {
            let cy = cos_row_at(bb, n, r);
            basis2(&cx, &cy, r, &mut b);
            let e = combine(&c[..nd], &b[..nd]).norm_sqr();
            max = max.max(e);
            let (ux, uy) = (grid_u(a, n), grid_u(bb, n));
            if in_band(ux, band) && in_band(uy, band) {
                let m = mult2(a, bb, n);
                eb += m * e;
                wb += m;
            }
        }
    }
    eb / wb.max(1.0) / max.max(1.0)
}

/// The 1-D analogue of [`fit2`] for the separable design (carrier-free 1-D transfer function).
pub(crate) fn fit1(prop: &Propagation, r: usize, band: f64) -> Option<[Complex64; MAX_R + 1]> {
    fit1_with(prop, r, band, Solver::Best)
}

fn fit1_with(prop: &Propagation, r: usize, band: f64, solver: Solver) -> Option<[Complex64; MAX_R + 1]> {
    let n = FIT_GRID_1D;
    let mut weight = [1.0f64; HALF_1D];
    let mut target = [Complex64::new(0.0, 0.0); HALF_1D];
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        let inside = in_band(u, band);
        weight[a] = if inside { 1.0 } else { OUT_OF_BAND_WEIGHT };
        target[a] = if inside { prop.h1(u) } else { Complex64::new(0.0, 0.0) };
    }
    let mut g = [Complex64::new(0.0, 0.0); MAX_R + 1];
    let mut best = (f64::NEG_INFINITY, g);
    for it in 0..=BOUND_ITERATIONS {
        let mut normal = Normal::<{ MAX_R + 1 }>::new(r + 1);
        for a in 0..=n / 2 {
            let c = cos_row_at(a, n, r);
            normal.add(&c[..=r], target[a], weight[a] * mult1(a, n));
        }
        g = normal.solve()?;
        keep_best(&mut best, score1(&g, r, band), g);
        if it == BOUND_ITERATIONS {
            break;
        }
        for a in 0..=n / 2 {
            let u = grid_u(a, n);
            let v = response1(&g, r, u);
            let mag = v.norm();
            if mag > 0.999 {
                weight[a] = (weight[a] * 3.0).min(1e6);
                target[a] = if in_band(u, band) { prop.h1(u) * 0.999 } else { v * (0.999 / mag) };
            }
        }
    }
    // The exact constrained solution (ADMM) on the original weights; keep whichever scores higher.
    let mut rows = [[0.0f64; MAX_R + 1]; HALF_1D];
    let (mut wm, mut mult, mut t0) = ([0.0f64; HALF_1D], [0.0f64; HALF_1D], [Complex64::new(0.0, 0.0); HALF_1D]);
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        rows[a] = cos_row(PI * u, r);
        let inside = in_band(u, band);
        mult[a] = mult1(a, n);
        wm[a] = mult[a] * if inside { 1.0 } else { OUT_OF_BAND_WEIGHT };
        t0[a] = if inside { prop.h1(u) } else { Complex64::new(0.0, 0.0) };
    }
    let basis = |i: usize, out: &mut [f64; MAX_R + 1]| *out = rows[i];
    if solver == Solver::Reweighted {
        return Some(best.1);
    }
    let iterations = if r == MAX_R { ADMM_ITERATIONS_K13 } else { ADMM_ITERATIONS };
    let admm = bounded_fit::<{ MAX_R + 1 }, HALF_1D>(r + 1, &basis, &wm, &mult, &t0, iterations)?;
    if solver == Solver::Admm || band_error1(&admm, r, prop, band) < band_error1(&best.1, r, prop, band) {
        return Some(admm);
    }
    Some(best.1)
}

/// Relative RMS in-band error against H after scaling to max |G| <= 1 on the 1-D fit grid: how the
/// solvers' results are compared (the least-squares objective under the gain constraint).
fn band_error1(g: &[Complex64; MAX_R + 1], r: usize, prop: &Propagation, band: f64) -> f64 {
    let n = FIT_GRID_1D;
    let mut max = 0.0f64;
    for a in 0..=n / 2 {
        max = max.max(response1(g, r, grid_u(a, n)).norm());
    }
    let s = 1.0 / max.max(1.0);
    let (mut e, mut h2) = (0.0, 0.0);
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        if in_band(u, band) {
            let h = prop.h1(u);
            e += mult1(a, n) * (response1(g, r, u) * s - h).norm_sqr();
            h2 += mult1(a, n) * h.norm_sqr();
        }
    }
    libm::sqrt(e / h2.max(f64::MIN_POSITIVE))
}

/// The 2-D analogue of [`band_error1`] on the 2-D fit grid.
fn band_error2(c: &[Complex64; MAX_DISTINCT], r: usize, prop: &Propagation, band: f64) -> f64 {
    let n = FIT_GRID_2D;
    let mut max = 0.0f64;
    for a in 0..=n / 2 {
        for bb in 0..=a {
            max = max.max(response2(c, r, grid_u(a, n), grid_u(bb, n)).norm());
        }
    }
    let s = 1.0 / max.max(1.0);
    let (mut e, mut h2) = (0.0, 0.0);
    for a in 0..=n / 2 {
        for bb in 0..=a {
            let (ux, uy) = (grid_u(a, n), grid_u(bb, n));
            if in_band(ux, band) && in_band(uy, band) {
                let m = mult2(a, bb, n);
                let h = prop.h2(ux, uy);
                e += m * (response2(c, r, ux, uy) * s - h).norm_sqr();
                h2 += m * h.norm_sqr();
            }
        }
    }
    libm::sqrt(e / h2.max(f64::MIN_POSITIVE))
}

/// In-band energy after scaling to max |G| = 1 on the 1-D fit grid (the reweighting's selection score).
fn score1(g: &[Complex64; MAX_R + 1], r: usize, band: f64) -> f64 {
    let n = FIT_GRID_1D;
    let (mut max, mut eb, mut wb) = (0.0f64, 0.0, 0.0);
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        let e = response1(g, r, u).norm_sqr();
        max = max.max(e);
        if in_band(u, band) {
            eb += mult1(a, n) * e;
            wb += mult1(a, n);
        }
    }
    eb / wb.max(1.0) / max.max(1.0)
}

/// Statistics of a symmetric 2-D kernel over the [`CHECK_GRID_2D`]^2 grid.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Stats {
    /// max |G|.
    pub max_gain: f64,
    /// mean |G|^2 over the square band.
    pub band_energy: f64,
    /// mean |G|^2 over the whole grid (= sum |taps|^2).
    pub full_energy: f64,
    /// max |G - H| / |H| over the band.
    pub band_max_error: f64,
}

/// [`Stats`] of a 2-D kernel on the check grid against `prop`'s H, square band `band`.
pub(crate) fn stats2(c: &[Complex64; MAX_DISTINCT], r: usize, prop: &Propagation, band: f64) -> Stats {
    let n = CHECK_GRID_2D;
    let mut s = Stats::default();
    let (mut wb, mut wf) = (0.0, 0.0);
    for a in 0..=n / 2 {
        let ux = grid_u(a, n);
        for b in 0..=a {
            let uy = grid_u(b, n);
            let g = response2(c, r, ux, uy);
            let m = mult2(a, b, n);
            let e = g.norm_sqr();
            s.max_gain = s.max_gain.max(libm::sqrt(e));
            s.full_energy += m * e;
            wf += m;
            if in_band(ux, band) && in_band(uy, band) {
                s.band_energy += m * e;
                wb += m;
                let h = prop.h2(ux, uy);
                if h.norm() > 0.0 {
                    s.band_max_error = s.band_max_error.max((g - h).norm() / h.norm());
                }
            }
        }
    }
    s.band_energy /= wb.max(1.0);
    s.full_energy /= wf.max(1.0);
    s
}

/// max |g| and mean |g|^2 over the band / over the whole 1-D check grid.
pub(crate) fn stats1(g: &[Complex64; MAX_R + 1], r: usize, band: f64) -> (f64, f64, f64) {
    let n = CHECK_GRID_1D;
    let (mut max, mut eb, mut ef, mut wb, mut wf) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    for a in 0..=n / 2 {
        let u = grid_u(a, n);
        let e = response1(g, r, u).norm_sqr();
        let m = mult1(a, n);
        max = max.max(libm::sqrt(e));
        ef += m * e;
        wf += m;
        if in_band(u, band) {
            eb += m * e;
            wb += m;
        }
    }
    (max, eb / wb.max(1.0), ef / wf.max(1.0))
}

#[cfg(test)]
mod solver_tests {
    use super::*;

    /// The two gain-bounded solvers on one gap (0.25 mm, 520 nm, 10.8 um, band 0.8), every K: ADMM must
    /// respect its bound on the fit grid (to 1e-3: it is converged only to ~3 digits) and, for the 1-D fits
    /// up to K = 11, beat the reweighting's in-band error (measured 1.1-2.6x lower); the design's choice
    /// is never worse than the reweighting. `-- --nocapture` prints the table in docs/KERNELS.md.
    #[test]
    fn solvers_compared_on_one_gap() {
        let prop = Propagation::new(0.25e-3, 520e-9, 10.8e-6);
        for r in 1..=MAX_R {
            let irls = fit1_with(&prop, r, 0.8, Solver::Reweighted).unwrap();
            let admm = fit1_with(&prop, r, 0.8, Solver::Admm).unwrap();
            let best = fit1(&prop, r, 0.8).unwrap();
            let (ei, ea, eb) = (
                band_error1(&irls, r, &prop, 0.8),
                band_error1(&admm, r, &prop, 0.8),
                band_error1(&best, r, &prop, 0.8),
            );
            let (max_admm, _, _) = stats1(&admm, r, 0.8);
            std::println!("K = {:2}: 1-D in-band error reweighted {ei:.2e}, ADMM {ea:.2e}, chosen {eb:.2e}", 2 * r + 1);
            assert!(max_admm <= ADMM_GAIN + 1e-3, "K = {}: max |G| {max_admm}", 2 * r + 1);
            assert!(eb <= ei, "K = {}", 2 * r + 1);
            {
                assert!(ea < ei, "K = {}: ADMM {ea} vs reweighted {ei}", 2 * r + 1);
            }
            let small = fit2_with(&prop, r, 0.8, Solver::Reweighted, OUT_OF_BAND_WEIGHT).unwrap();
            let alt = fit2_with(&prop, r, 0.8, Solver::Reweighted, OUT_OF_BAND_WEIGHT_2D_ALT).unwrap();
            let chosen = fit2(&prop, r, 0.8).unwrap();
            let (es, ea2, ec) = (
                band_error2(&small, r, &prop, 0.8),
                band_error2(&alt, r, &prop, 0.8),
                band_error2(&chosen, r, &prop, 0.8),
            );
            std::println!("         2-D in-band error reweighted w 1e-5 {es:.2e}, w 1e-3 {ea2:.2e}, chosen {ec:.2e}");
            assert!(ec <= es.min(ea2));
        }
    }
}
