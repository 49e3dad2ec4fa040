//! Helpers shared by the test suites of rph-host and rph-tests (public so that the cross-crate tests
//! reach them; nothing in the product calls them).

use num_complex::{Complex32, Complex64};

use crate::grid::Field;

/// A complex sample as f64, whatever its storage.
pub trait AsComplex64 {
    /// The sample in f64.
    fn c64(&self) -> Complex64;
}

impl AsComplex64 for Complex64 {
    fn c64(&self) -> Complex64 {
        *self
    }
}

impl AsComplex64 for Complex32 {
    fn c64(&self) -> Complex64 {
        Complex64::new(self.re as f64, self.im as f64)
    }
}

impl AsComplex64 for (f64, f64) {
    fn c64(&self) -> Complex64 {
        Complex64::new(self.0, self.1)
    }
}

/// Relative L2 distance `|a - b| / |b|` in f64 (pairs up to the shorter slice; no checks, unlike
/// [`crate::metrics::relative_l2`], because a test's inputs are its own).
pub fn rel_l2<A: AsComplex64, B: AsComplex64>(a: &[A], b: &[B]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x.c64() - y.c64()).norm_sqr()).sum();
    let den: f64 = b.iter().map(|y| y.c64().norm_sqr()).sum();
    (num / den).sqrt()
}

/// `n` unit-amplitude random phasors (a speckle field, the long hop's typical input) from a 64-bit LCG
/// (Knuth's MMIX constants), phase = the top 24 bits of the state; the same values the long-hop tests and
/// docs/ACCURACY.md's figures were measured with.
pub fn speckle(n: usize, seed: u64) -> Vec<Complex32> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let p = (s >> 40) as f64 / (1u64 << 24) as f64 * std::f64::consts::TAU;
            Complex32::new(p.cos() as f32, p.sin() as f32)
        })
        .collect()
}

/// An f32 frame (`w * h`, row-major) as an f64 [`Field`].
pub fn field_of(w: usize, h: usize, x: &[Complex32]) -> Field {
    Field::from_fn(w, h, |i, j| x[j * w + i].c64())
}
