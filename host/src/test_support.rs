//! Helpers shared by the test suites of rph-host and rph-tests (public so that the cross-crate tests
//! reach them; nothing in the product calls them).

use num_complex::{Complex32, Complex64};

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
