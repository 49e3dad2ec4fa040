//! Helpers of the training tests: seeded random fields and the complex inner product.

use num_complex::Complex64;

use crate::rng::SplitMix64;

/// `w * h` complex samples, each part uniform in [-1, 1).
pub fn random_field(w: usize, h: usize, seed: u64) -> Vec<Complex64> {
    let mut r = SplitMix64::new(seed);
    (0..w * h).map(|_| Complex64::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0))).collect()
}

/// `<a, b> = sum conj(a) b`.
pub fn dot(a: &[Complex64], b: &[Complex64]) -> Complex64 {
    a.iter().zip(b).map(|(a, b)| a.conj() * b).sum()
}
