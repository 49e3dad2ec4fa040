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
/// Weight of out-of-band points in a band fit (relative to in-band points).
const OUT_OF_BAND_WEIGHT: f64 = 1e-3;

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
    fn solve(mut self) -> Option<[Complex64; N]> {
        let n = self.n;
        let mut scale = 0.0f64;
        for i in 0..n {
            scale = scale.max(self.m[i][i]);
        }
        if scale.is_nan() || scale <= 0.0 {
            return None;
        }
        for i in 0..n {
            self.m[i][i] += 1e-13 * scale;
        }
        let mut l = [[0.0f64; N]; N];
        for i in 0..n {
            for j in 0..=i {
                let mut s = self.m[i][j];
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
        let mut y = [Complex64::new(0.0, 0.0); N];
        for i in 0..n {
            let mut s = self.rhs[i];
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
        if x[..n].iter().all(|v| v.re.is_finite() && v.im.is_finite()) { Some(x) } else { None }
    }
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
        let ux = 2.0 * a as f64 / n as f64;
        let cx = cos_row(PI * ux, r);
        for b in 0..=a {
            let uy = 2.0 * b as f64 / n as f64;
            let h = prop.h2(ux, uy);
            if h.re == 0.0 && h.im == 0.0 {
                continue;
            }
            let cy = cos_row(PI * uy, r);
            let m = mult1(a, n) * mult1(b, n) * if a == b { 1.0 } else { 2.0 };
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
        let u = 2.0 * a as f64 / n as f64;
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
pub(crate) fn fit2(prop: &Propagation, r: usize, band: f64) -> Option<[Complex64; MAX_DISTINCT]> {
    let n = FIT_GRID_2D;
    let nd = idx(r, r) + 1;
    let mut weight = [1.0f64; OCTANT_2D];
    let mut target = [Complex64::new(0.0, 0.0); OCTANT_2D];
    // Initial weights and targets.
    let mut i = 0;
    for a in 0..=n / 2 {
        for b in 0..=a {
            let (ux, uy) = (2.0 * a as f64 / n as f64, 2.0 * b as f64 / n as f64);
            let inside = ux <= band + 1e-12 && uy <= band + 1e-12;
            weight[i] = if inside { 1.0 } else { OUT_OF_BAND_WEIGHT };
            target[i] = if inside { prop.h2(ux, uy) } else { Complex64::new(0.0, 0.0) };
            i += 1;
        }
    }
    let mut c = [Complex64::new(0.0, 0.0); MAX_DISTINCT];
    let mut best = (f64::NEG_INFINITY, c);
    let mut b = [0.0; MAX_DISTINCT];
    for it in 0..=BOUND_ITERATIONS {
        let mut normal = Normal::<MAX_DISTINCT>::new(nd);
        let mut i = 0;
        for a in 0..=n / 2 {
            let cx = cos_row(PI * 2.0 * a as f64 / n as f64, r);
            for bb in 0..=a {
                let cy = cos_row(PI * 2.0 * bb as f64 / n as f64, r);
                basis2(&cx, &cy, r, &mut b);
                let m = mult1(a, n) * mult1(bb, n) * if a == bb { 1.0 } else { 2.0 };
                normal.add(&b[..nd], target[i], weight[i] * m);
                i += 1;
            }
        }
        c = normal.solve()?;
        // Score: in-band energy after scaling to max |G| = 1 on the fit grid; keep the best iterate.
        let (mut max, mut eb, mut wb) = (0.0f64, 0.0, 0.0);
        for a in 0..=n / 2 {
            let cx = cos_row(PI * 2.0 * a as f64 / n as f64, r);
            for bb in 0..=a {
                let cy = cos_row(PI * 2.0 * bb as f64 / n as f64, r);
                basis2(&cx, &cy, r, &mut b);
                let e = combine(&c[..nd], &b[..nd]).norm_sqr();
                max = max.max(e);
                let (ux, uy) = (2.0 * a as f64 / n as f64, 2.0 * bb as f64 / n as f64);
                if ux <= band + 1e-12 && uy <= band + 1e-12 {
                    let m = mult1(a, n) * mult1(bb, n) * if a == bb { 1.0 } else { 2.0 };
                    eb += m * e;
                    wb += m;
                }
            }
        }
        let score = eb / wb.max(1.0) / max.max(1.0);
        if score > best.0 {
            best = (score, c);
        }
        if it == BOUND_ITERATIONS {
            break;
        }
        // Reweight: points whose gain exceeds 1 get more weight and a target of modulus just below 1.
        let mut i = 0;
        for a in 0..=n / 2 {
            let cx = cos_row(PI * 2.0 * a as f64 / n as f64, r);
            for bb in 0..=a {
                let cy = cos_row(PI * 2.0 * bb as f64 / n as f64, r);
                basis2(&cx, &cy, r, &mut b);
                let g = combine(&c[..nd], &b[..nd]);
                let mag = g.norm();
                if mag > 0.999 {
                    weight[i] = (weight[i] * 3.0).min(1e6);
                    let (ux, uy) = (2.0 * a as f64 / n as f64, 2.0 * bb as f64 / n as f64);
                    let inside = ux <= band + 1e-12 && uy <= band + 1e-12;
                    target[i] = if inside { prop.h2(ux, uy) * 0.999 } else { g * (0.999 / mag) };
                }
                i += 1;
            }
        }
    }
    Some(best.1)
}

/// The 1-D analogue of [`fit2`] for the separable design (carrier-free 1-D transfer function).
pub(crate) fn fit1(prop: &Propagation, r: usize, band: f64) -> Option<[Complex64; MAX_R + 1]> {
    let n = FIT_GRID_1D;
    let mut weight = [1.0f64; HALF_1D];
    let mut target = [Complex64::new(0.0, 0.0); HALF_1D];
    for a in 0..=n / 2 {
        let u = 2.0 * a as f64 / n as f64;
        let inside = u <= band + 1e-12;
        weight[a] = if inside { 1.0 } else { OUT_OF_BAND_WEIGHT };
        target[a] = if inside { prop.h1(u) } else { Complex64::new(0.0, 0.0) };
    }
    let mut g = [Complex64::new(0.0, 0.0); MAX_R + 1];
    let mut best = (f64::NEG_INFINITY, g);
    for it in 0..=BOUND_ITERATIONS {
        let mut normal = Normal::<{ MAX_R + 1 }>::new(r + 1);
        for a in 0..=n / 2 {
            let c = cos_row(PI * 2.0 * a as f64 / n as f64, r);
            normal.add(&c[..=r], target[a], weight[a] * mult1(a, n));
        }
        g = normal.solve()?;
        let (mut max, mut eb, mut wb) = (0.0f64, 0.0, 0.0);
        for a in 0..=n / 2 {
            let u = 2.0 * a as f64 / n as f64;
            let e = response1(&g, r, u).norm_sqr();
            max = max.max(e);
            if u <= band + 1e-12 {
                eb += mult1(a, n) * e;
                wb += mult1(a, n);
            }
        }
        let score = eb / wb.max(1.0) / max.max(1.0);
        if score > best.0 {
            best = (score, g);
        }
        if it == BOUND_ITERATIONS {
            break;
        }
        for a in 0..=n / 2 {
            let u = 2.0 * a as f64 / n as f64;
            let v = response1(&g, r, u);
            let mag = v.norm();
            if mag > 0.999 {
                weight[a] = (weight[a] * 3.0).min(1e6);
                target[a] = if u > band + 1e-12 { v * (0.999 / mag) } else { prop.h1(u) * 0.999 };
            }
        }
    }
    Some(best.1)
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
        let ux = 2.0 * a as f64 / n as f64;
        for b in 0..=a {
            let uy = 2.0 * b as f64 / n as f64;
            let g = response2(c, r, ux, uy);
            let m = mult1(a, n) * mult1(b, n) * if a == b { 1.0 } else { 2.0 };
            let e = g.norm_sqr();
            s.max_gain = s.max_gain.max(libm::sqrt(e));
            s.full_energy += m * e;
            wf += m;
            if ux <= band + 1e-12 && uy <= band + 1e-12 {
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
        let u = 2.0 * a as f64 / n as f64;
        let e = response1(g, r, u).norm_sqr();
        let m = mult1(a, n);
        max = max.max(libm::sqrt(e));
        ef += m * e;
        wf += m;
        if u <= band + 1e-12 {
            eb += m * e;
            wb += m;
        }
    }
    (max, eb / wb.max(1.0), ef / wf.max(1.0))
}
