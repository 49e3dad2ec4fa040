//! Helpers shared by the reference tests: norms, moments, deterministic fields.

use num_complex::Complex64;

use crate::grid::{Field, Plane};

/// Relative L2 distance `|a - b| / |b|` (the metric of [`crate::metrics::relative_l2`]; panics on a shape
/// mismatch, which in a test is a bug in the test).
pub fn rel_l2(a: &Field, b: &Field) -> f64 {
    crate::metrics::relative_l2(a, b).expect("same shapes")
}

/// Sum of |u|^2.
pub fn energy(f: &Field) -> f64 {
    f.data().iter().map(|v| v.norm_sqr()).sum()
}

/// Intensity-weighted mean column and row, pixels.
pub fn centroid(f: &Field) -> (f64, f64) {
    let (mut sx, mut sy, mut s) = (0.0, 0.0, 0.0);
    for y in 0..f.height() {
        for x in 0..f.width() {
            let i = f[(x, y)].norm_sqr();
            sx += i * x as f64;
            sy += i * y as f64;
            s += i;
        }
    }
    (sx / s, sy / s)
}

/// Intensity-weighted variance along x and y, pixels^2.
pub fn variance(f: &Field) -> (f64, f64) {
    let (cx, cy) = centroid(f);
    let (mut vx, mut vy, mut s) = (0.0, 0.0, 0.0);
    for y in 0..f.height() {
        for x in 0..f.width() {
            let i = f[(x, y)].norm_sqr();
            vx += i * (x as f64 - cx).powi(2);
            vy += i * (y as f64 - cy).powi(2);
            s += i;
        }
    }
    (vx / s, vy / s)
}

/// `exp(-((x - cx)^2 / wx^2 + (y - cy)^2 / wy^2)) exp(i 2 pi fx_px (x - cx))`: a Gaussian beam of 1/e
/// amplitude radii (wx, wy) pixels, tilted by `fx_px` cycles per pixel.
pub fn gaussian(w: usize, h: usize, (cx, cy): (f64, f64), (wx, wy): (f64, f64), fx_px: f64) -> Field {
    Field::from_fn(w, h, |x, y| {
        let (dx, dy) = (x as f64 - cx, y as f64 - cy);
        let a = (-(dx * dx) / (wx * wx) - (dy * dy) / (wy * wy)).exp();
        Complex64::from_polar(a, std::f64::consts::TAU * fx_px * dx)
    })
}

/// A white complex field, components uniform in [-1, 1).
pub fn random_field(w: usize, h: usize, seed: u64) -> Field {
    let mut rng = crate::rng::SplitMix64::new(seed);
    Field::from_fn(w, h, |_, _| Complex64::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)))
}

/// A real plane, uniform in [0, 1).
pub fn random_plane(w: usize, h: usize, seed: u64) -> Plane {
    let mut rng = crate::rng::SplitMix64::new(seed);
    Plane::from_fn(w, h, |_, _| rng.next_f64())
}
