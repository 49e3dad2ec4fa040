//! Physics tests of the ASM: each catches a failure mode of published code. Every tolerance is derived in
//! a comment from the error sources that remain when the implementation is right.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use rph_core::optics::{Colour, Optics, OpticsParams};

use super::*;
use crate::reference::fft::Fft2;
use crate::reference::test_util::{centroid, energy, gaussian, random_field, rel_l2, variance};

const P: f64 = 10.8e-6;
const GREEN: f64 = 520e-9;

/// A field whose spectrum is white inside |fx|, |fy| < `fmax` (cycles/m) and zero outside.
fn band_limited(w: usize, h: usize, fmax: f64, seed: u64) -> Field {
    let mut f = random_field(w, h, seed);
    let fft = Fft2::new();
    fft.forward(&mut f);
    let (fx, fy) = (fftfreq(w, P), fftfreq(h, P));
    for y in 0..h {
        for x in 0..w {
            if fx[x].abs() >= fmax || fy[y].abs() >= fmax {
                f[(x, y)] = Complex64::new(0.0, 0.0);
            }
        }
    }
    fft.inverse(&mut f);
    f
}

#[test]
fn forward_then_backward_is_the_identity_on_band_limited_input() {
    // Periodic (no padding): then the operator is exactly F^-1 diag(H(z)) F, and H(z) H(-z) = 1 to one
    // rounding inside the band (the phase is computed odd in z), so the round trip is the identity on any
    // field whose spectrum lies inside the band. Remaining error: four FFTs of 64 x 48, ~ eps log2(N) ~
    // 3e-15 each. Tolerance 1e-10 (the brief's); a padded round trip is not exact (the crop discards the
    // light that left the window), which is why this test is periodic.
    let prop = AsmPropagator::new();
    let opts = AsmOptions::periodic();
    // 5 mm: the band limit 1 / (lambda sqrt((2z/L)^2 + 1)) = 132 c/mm is above Nyquist (46 c/mm), so the
    // whole sampled band passes and a white field is band-limited.
    let u = random_field(64, 48, 1);
    let v = prop.propagate_raw(&prop.propagate_raw(&u, P, GREEN, 5e-3, &opts).unwrap(), P, GREEN, -5e-3, &opts);
    let e = rel_l2(&v.unwrap(), &u);
    assert!(e < 1e-10, "5 mm white: {e}");
    // 100 mm on L_y = 0.52 mm: the band limit (4.98 c/mm in y) binds. Inside it, still exact...
    let u = band_limited(64, 48, 4.5e3, 2);
    let v = prop.propagate_raw(&prop.propagate_raw(&u, P, GREEN, 0.1, &opts).unwrap(), P, GREEN, -0.1, &opts);
    let e = rel_l2(&v.unwrap(), &u);
    assert!(e < 1e-10, "100 mm band-limited: {e}");
    // ... while a white field loses everything outside it (proof that the limit is applied).
    let u = random_field(64, 48, 3);
    let v = prop.propagate_raw(&prop.propagate_raw(&u, P, GREEN, 0.1, &opts).unwrap(), P, GREEN, -0.1, &opts);
    assert!(rel_l2(&v.unwrap(), &u) > 0.5);
}

#[test]
fn unpadded_propagation_of_a_band_limited_field_conserves_energy() {
    // |H| = 1 inside the band and the FFT pair is unitary up to the 1/N of the inverse, so Parseval gives
    // sum |ASM(u)|^2 = sum |u|^2 up to rounding (~1e-15 relative, summing 3072 positive terms adds ~1e-13
    // at worst). Tolerance 1e-12.
    let prop = AsmPropagator::new();
    for (z, u) in [(5e-3, random_field(64, 48, 4)), (-0.1, band_limited(64, 48, 4.5e3, 5))] {
        let v = prop.propagate_raw(&u, P, GREEN, z, &AsmOptions::periodic()).unwrap();
        let r = energy(&v) / energy(&u) - 1.0;
        assert!(r.abs() < 1e-12, "z = {z}: {r}");
    }
}

/// The centroid shift, in pixels, of a tilted Gaussian (1 um pitch, 0.5 um light, waist 20 px, tilt
/// 0.3 cycles/px so sin(theta) = 0.15) after 200 um, propagated with `kernel_for(grid)`.
fn tilted_shift(kernel_for: impl Fn(&PaddedGrid) -> Field) -> (f64, f64) {
    let (p, l, z) = (1e-6, 0.5e-6, 200e-6);
    let u = gaussian(256, 48, (100.0, 24.0), (20.0, 6.0), 0.3);
    let prop = AsmPropagator::new();
    let pad = Padding::Spread.per_side(spread_px(p, l, z)).unwrap();
    let grid = PaddedGrid::new(256, 48, pad, false).unwrap();
    let v = prop.apply(&u, &grid, &kernel_for(&grid), p, None).unwrap();
    let (c0, c1) = (centroid(&u), centroid(&v));
    (c1.0 - c0.0, c1.1 - c0.1)
}

/// The analytic shift for [`tilted_shift`]: z <tan(theta_x)> over the beam's spectrum, where
/// tan(theta_x) = sx / sqrt(1 - sx^2 - sy^2), s = lambda f. |U|^2 is Gaussian with variance
/// 1 / (4 pi^2 w^2) per axis (w the 1/e amplitude radius), so to second order
/// z (g(s0) + g''(s0) lambda^2 var_x / 2 + s0 (1 - s0^2)^(-3/2) lambda^2 var_y / 2), g(s) = s / sqrt(1 - s^2),
/// g'' = 3 s / (1 - s^2)^(5/2). The y term (the ASM is not separable: a spread in fy tilts the x phase slope)
/// is 2.7e-3 px here, the x term 7.5e-4 px; the fourth-order terms are ~1e-7 px.
fn analytic_shift() -> f64 {
    let (l, z, wx, wy, s0): (f64, f64, f64, f64, f64) = (0.5, 200.0, 20.0, 6.0, 0.15); // micrometres, 1 px = 1 um
    let var = |w: f64| 1.0 / (4.0 * PI * PI * w * w);
    let c = 1.0 - s0 * s0;
    let g = s0 / c.sqrt();
    let g2 = 3.0 * s0 / c.powf(2.5);
    let gy = s0 / c.powf(1.5);
    z * (g + 0.5 * g2 * l * l * var(wx) + 0.5 * gy * l * l * var(wy))
}

#[test]
fn tilted_beam_shifts_by_z_tan_theta_and_the_half_bin_grid_fails() {
    // Tolerance 1e-4 px: the analytic shift above is exact for the continuous ASM up to ~1e-7 px; the
    // sampled Gaussian (20 px waist, spectrum 25 sigma inside Nyquist) and its tails at the window edges
    // (>= 5 waists, e^-50) differ from the continuum by far less; rounding is ~1e-12 px. It separates the
    // exact grid from the two classic mistakes by two orders of magnitude: the paraxial shift z sin(theta)
    // is 0.34 px short, and a half-bin grid adds z g'(s0) lambda / (2 L) = 0.144 px (L = 360 px padded).
    // (Dropping the non-separable y term of the analytic shift, 2.7e-3 px, also fails it.)
    let tol = 1e-4;
    let expected = analytic_shift();
    let (p, l, z) = (1e-6, 0.5e-6, 200e-6);
    let prop = Propagation { pitch: p, wavelength: l, z, taper: 0.0 };
    let exact = |g: &PaddedGrid| transfer_function_on(&fftfreq(g.width, p), &fftfreq(g.height, p), &prop);
    let (dx, dy) = tilted_shift(exact);
    assert!((dx - expected).abs() < tol, "shift {dx} px, analytic {expected} px");
    assert!(dy.abs() < tol, "no vertical shift: {dy}");
    assert!((200.0 * 0.15 - expected).abs() > 100.0 * tol, "the test must tell tan from sin");

    // The published grid: linspace(-1/2p + 1/2L, 1/2p - 1/2L, N), ifftshifted = fftfreq + 1/(2L) for even N.
    let half_bin = |g: &PaddedGrid| {
        let shift = |n: usize| fftfreq(n, p).into_iter().map(|f| f + 1.0 / (2.0 * n as f64 * p)).collect::<Vec<_>>();
        assert!(g.width.is_multiple_of(2) && g.height.is_multiple_of(2), "the half-bin offset exists for even sizes");
        transfer_function_on(&shift(g.width), &shift(g.height), &prop)
    };
    let (dx_bad, _) = tilted_shift(half_bin);
    let err = (dx_bad - expected).abs();
    assert!(err > 100.0 * tol, "the half-bin grid must fail this test: error {err} px");
}

#[test]
fn gaussian_beam_width_follows_w0_sqrt_1_plus_z_over_zr_squared() {
    // Tolerance 1e-3 relative (the brief asks for 1 %): the formula is paraxial, and the exact ASM departs
    // from it by ~(lambda / (pi w0))^2 = 1e-5 here (w0 = 5 px = 54 um); the sampled Gaussian's moments
    // match the continuum's to e^-100; the crop to 64 px keeps > 2.8 beam radii each side at 2 zR (energy
    // cut ~1e-7, variance ~1e-6).
    let prop = AsmPropagator::new();
    let w0 = 5.0;
    let u = gaussian(64, 64, (32.0, 32.0), (w0, w0), 0.0);
    let zr = PI * (w0 * P).powi(2) / GREEN;
    for zf in [0.5, 1.0, 2.0, -1.0] {
        let z = zf * zr;
        let v = prop.propagate_raw(&u, P, GREEN, z, &AsmOptions::default()).unwrap();
        let expected = w0 * (1.0 + zf * zf).sqrt();
        // |u|^2 = exp(-2 r^2 / w^2) has variance w^2 / 4 per axis.
        let (vx, vy) = variance(&v);
        for (axis, var) in [("x", vx), ("y", vy)] {
            let w = 2.0 * var.sqrt();
            assert!((w / expected - 1.0).abs() < 1e-3, "z = {zf} zR, {axis}: w = {w} px, expected {expected} px");
        }
    }
}

/// Brute-force Rayleigh-Sommerfeld (first kind) sum: u(x) = sum u0(x') h(x - x') p^2,
/// h = z / (2 pi r^2) (1 / r - i k) exp(i k r).
fn rayleigh_sommerfeld(u0: &Field, p: f64, l: f64, z: f64) -> Field {
    let k = TAU / l;
    let (w, h) = u0.shape();
    Field::from_fn(w, h, |x, y| {
        let mut s = Complex64::new(0.0, 0.0);
        for m in 0..h {
            for n in 0..w {
                let a = u0[(n, m)];
                if a.norm_sqr() == 0.0 {
                    continue;
                }
                let (dx, dy) = ((x as f64 - n as f64) * p, (y as f64 - m as f64) * p);
                let r2 = dx * dx + dy * dy + z * z;
                let r = r2.sqrt();
                let kern = Complex64::new(1.0 / r, -k) * Complex64::from_polar(z / (TAU * r2), k * r);
                s += a * kern;
            }
        }
        s * p * p
    })
}

#[test]
fn agrees_with_a_brute_force_rayleigh_sommerfeld_sum() {
    // 32 x 32 at 10.8 um, 520 nm, z = 30 mm, Gaussian source of waist 3 px (Fresnel number of the window
    // (16 p)^2 / (lambda z) = 1.9). The ASM is the exact Fourier form of RS-I (Weyl), so the two differ only
    // by (a) the source's spectrum beyond Nyquist, e^(-pi^2 w0^2 / 4) = 2e-10, which the ASM drops; (b) the
    // quadrature (Poisson) error of the RS sum, set by the integrand's spectrum at the sampling rate 1/p:
    // the kernel's local frequency over the source's support (|x - x'| <= 32 px) is <= 0.0115 / lambda =
    // 22 c/mm, far below 1/p = 93 c/mm, so that error is e^(-60) small; (c) wrap-around in the ASM, kept
    // out by padding twice the spread (134 px) around a beam of ~15 px; (d) rounding of k r ~ 3.6e5 rad,
    // ~1e-10 rad. Tolerance 1e-6 relative L2, with orders of magnitude to spare; a half-bin or
    // paraxial kernel would be off by ~1e-2.
    let (l, z) = (GREEN, 30e-3);
    let u0 = gaussian(32, 32, (16.0, 16.0), (3.0, 3.0), 0.0);
    let rs = rayleigh_sommerfeld(&u0, P, l, z);
    let prop = AsmPropagator::new();
    let opts = AsmOptions { padding: Padding::SpreadMultiple(2.0), taper: 0.0, aperture: None };
    let asm = prop.propagate_raw(&u0, P, l, z, &opts).unwrap();
    let e = rel_l2(&asm, &rs);
    assert!(e < 1e-6, "ASM vs RS: {e}");
}

#[test]
fn default_padding_stops_wrap_around_and_periodic_does_not() {
    // 320 x 64 px at 1 um pitch, 0.5 um light. A beam at x = 44 px (waist 8 px) tilted left
    // (0.25 cycles/px, sin(theta) = -0.125) leaves the window by 101 px over 800 um, to x = -57 with
    // w = 17.8 px. With the spread padding (206 px per side) it lands in the padding and is cropped away:
    // what reaches the right half (x >= 160) is its tail, > 12 beam radii out. Periodic, it re-enters at
    // x = 263. Thresholds: 1e-12 and 0.5. The window is wide enough that even periodic the band limit
    // (0.37 c/px in x, 0.08 c/px in y) passes the beam's spectrum (0.25 +- 0.02 c/px, 0 +- 0.02 c/px);
    // on a 128 x 32 window it would remove the beam instead of wrapping it.
    // The input must be clean for this to test padding alone: its edges are >= 4 waists from the beam
    // (amplitude <= e^-16) and its spectrum at Nyquist is <= e^-39; a 4 px x waist 10 px from the edge
    // instead puts 1e-8 .. 1e-4 of the energy everywhere whatever the padding (the window edge and the hard
    // band edge both give slowly decaying tails).
    let (p, l, z) = (1e-6, 0.5e-6, 800e-6);
    let u = gaussian(320, 64, (44.0, 32.0), (8.0, 8.0), -0.25);
    let prop = AsmPropagator::new();
    let right_fraction = |v: &Field| {
        let right: f64 = (0..v.height()).flat_map(|y| (160..320).map(move |x| (x, y))).map(|i| v[i].norm_sqr()).sum();
        right / energy(&u)
    };
    let padded = prop.propagate_raw(&u, p, l, z, &AsmOptions::default()).unwrap();
    let periodic = prop.propagate_raw(&u, p, l, z, &AsmOptions::periodic()).unwrap();
    assert!(right_fraction(&padded) < 1e-12, "padded: {}", right_fraction(&padded));
    assert!(right_fraction(&periodic) > 0.5, "periodic: {}", right_fraction(&periodic));
}

#[test]
fn optics_entry_point_matches_the_raw_one_and_caches() {
    let optics = Optics::default();
    let u = random_field(40, 24, 9);
    let prop = AsmPropagator::new();
    let z = 0.25e-3;
    let a = prop.propagate(&u, &optics, Colour::Red, z, &AsmOptions::default()).unwrap();
    let b = prop.propagate_raw(&u, optics.pitch(), 660e-9, z, &AsmOptions::default()).unwrap();
    assert_eq!(a, b);
    assert_eq!(prop.cached_transfer_functions(), 1);
    prop.propagate(&u, &optics, Colour::Red, -z, &AsmOptions::default()).unwrap();
    assert_eq!(prop.cached_transfer_functions(), 2);
    let none = AsmPropagator::with_cache_limit(0);
    assert_eq!(none.propagate(&u, &optics, Colour::Red, z, &AsmOptions::default()).unwrap(), a);
    assert_eq!(none.cached_transfer_functions(), 0);
    // Zero distance is the identity; an empty field stays empty.
    assert_eq!(prop.propagate(&u, &optics, Colour::Red, 0.0, &AsmOptions::default()).unwrap(), u);
    let empty = Field::new(0, 0, Complex64::new(0.0, 0.0));
    assert_eq!(prop.propagate(&empty, &optics, Colour::Red, z, &AsmOptions::default()).unwrap(), empty);
}

#[test]
fn rejects_bad_input_without_panicking() {
    let prop = AsmPropagator::new();
    let u = random_field(8, 8, 1);
    let optics = OpticsParams { width: 8, height: 8, ..Default::default() }.validate().unwrap();
    assert!(prop.propagate(&u, &optics, Colour::Blue, f64::NAN, &AsmOptions::default()).is_err());
    assert!(
        prop.propagate(&u, &optics, Colour::Blue, 1e-3, &AsmOptions { taper: -0.1, ..Default::default() }).is_err()
    );
    assert!(prop.propagate_raw(&u, -1.0, 0.5e-6, 1e-3, &AsmOptions::default()).is_err());
    assert!(prop.propagate_raw(&u, 1e-6, 0.5e-6, 1e3, &AsmOptions::default()).is_err(), "padded grid too large");
    let bad = SpectralAperture { centre_fx: f64::NAN, centre_fy: 0.0, radius: 1.0 };
    assert!(
        prop.propagate_raw(&u, 1e-6, 0.5e-6, 1e-3, &AsmOptions { aperture: Some(bad), ..AsmOptions::default() })
            .is_err()
    );
}
