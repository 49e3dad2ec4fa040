//! 2-D FFT on rustfft (f64), numpy's `fftfreq`, and FFT-friendly sizes.
//!
//! Conventions are numpy's: the forward transform is unnormalised, the inverse divides by the number of
//! samples, and frequencies come in FFT order (0, 1, .., ceil(N/2)-1, -floor(N/2), .., -1) / (N pitch).
//! A 2-D transform is row FFTs then column FFTs (columns through a blocked transpose, so every 1-D FFT
//! runs on contiguous memory); rows and columns are spread over rayon's pool.

use std::sync::{Arc, Mutex};

use num_complex::Complex64;
use rayon::prelude::*;
use rustfft::{Fft, FftDirection, FftPlanner};

use crate::grid::Field;

/// Sample frequencies of an `n`-point DFT with sample spacing `pitch`, exactly as `numpy.fft.fftfreq`:
/// `k * (1 / (n * pitch))` for k = 0, 1, .., ceil(n/2)-1, -floor(n/2), .., -1.
///
/// These are the frequencies the DFT bins really have. A symmetric `linspace(-1/2p + 1/2L, .., 1/2p -
/// 1/2L)` grid, as in several published ASM codes, is half a bin off for even `n` (a lateral shift of the
/// propagated field of `lambda z / (2 L)`); the ASM tests pin this.
pub fn fftfreq(n: usize, pitch: f64) -> Vec<f64> {
    let val = 1.0 / (n as f64 * pitch);
    let positive = n.div_ceil(2);
    (0..positive).map(|k| k as f64 * val).chain((1..=n / 2).rev().map(|k| -(k as f64) * val)).collect()
}

/// The smallest size `>= n` whose prime factors are all 2, 3, 5 or 7 (rustfft's fastest mixed-radix
/// sizes; `None` on overflow).
pub fn smooth_size(n: usize) -> Option<usize> {
    crate::fft::next_smooth(n, &[2, 3, 5, 7])
}

/// A reusable 2-D FFT: one [`FftPlanner`] behind a mutex, so plans (and their twiddles) are built once per
/// size and shared across threads.
pub struct Fft2 {
    planner: Mutex<FftPlanner<f64>>,
}

impl Default for Fft2 {
    fn default() -> Self {
        Fft2::new()
    }
}

impl std::fmt::Debug for Fft2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Fft2")
    }
}

impl Fft2 {
    /// A planner with no plans yet.
    pub fn new() -> Self {
        Fft2 { planner: Mutex::new(FftPlanner::new()) }
    }

    /// The 1-D plan of length `n` in `direction`.
    fn plan(&self, n: usize, direction: FftDirection) -> Arc<dyn Fft<f64>> {
        // A poisoned lock only means another thread panicked while planning; the planner is still usable.
        let mut planner = self.planner.lock().unwrap_or_else(|e| e.into_inner());
        planner.plan_fft(n, direction)
    }

    /// Unnormalised 2-D forward DFT in place: `X[k, l] = sum x[n, m] exp(-2 pi i (k n / W + l m / H))`.
    pub fn forward(&self, grid: &mut Field) {
        let (w, h) = grid.shape();
        self.rows(grid.data_mut(), w, FftDirection::Forward);
        self.columns(grid.data_mut(), w, h, FftDirection::Forward);
    }

    /// Inverse 2-D DFT in place, divided by `W * H` (so `inverse(forward(x)) == x`).
    pub fn inverse(&self, grid: &mut Field) {
        let (w, h) = grid.shape();
        self.columns(grid.data_mut(), w, h, FftDirection::Inverse);
        self.rows(grid.data_mut(), w, FftDirection::Inverse);
        let scale = 1.0 / (w * h).max(1) as f64;
        grid.data_mut().par_iter_mut().for_each(|v| *v *= scale);
    }

    /// Unnormalised 1-D FFTs of every whole `width`-long row of `data` (a trailing partial row is left
    /// untouched).
    pub fn rows(&self, data: &mut [Complex64], width: usize, direction: FftDirection) {
        if width == 0 || data.is_empty() {
            return;
        }
        let whole = data.len() / width * width;
        crate::fft::lines(&*self.plan(width, direction), &mut data[..whole], None);
    }

    /// Unnormalised 1-D FFTs of every column of a `width` x `height` row-major array (does nothing when
    /// `data.len() != width * height`).
    pub fn columns(&self, data: &mut [Complex64], width: usize, height: usize, direction: FftDirection) {
        if width == 0 || height == 0 || data.len() != width * height {
            return;
        }
        crate::fft::columns(&*self.plan(height, direction), data, width, &mut Vec::new(), None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    use crate::test_support::rel_l2;

    fn test_field(w: usize, h: usize) -> Field {
        Field::from_fn(w, h, |x, y| {
            let t = (x * 7 + y * 13) as f64;
            Complex64::new((0.37 * t).sin() + 0.1 * x as f64, (0.91 * t).cos() - 0.05 * y as f64)
        })
    }

    /// The naive O(N^2) DFT, straight from the definition.
    fn naive_dft(f: &Field) -> Field {
        let (w, h) = f.shape();
        Field::from_fn(w, h, |k, l| {
            let mut s = Complex64::new(0.0, 0.0);
            for m in 0..h {
                for n in 0..w {
                    let ph = -TAU * ((k * n) as f64 / w as f64 + (l * m) as f64 / h as f64);
                    s += f[(n, m)] * Complex64::from_polar(1.0, ph);
                }
            }
            s
        })
    }

    #[test]
    fn fft2_matches_naive_dft_on_mixed_radix_and_prime_sizes() {
        // 6 x 5 (mixed radix 2*3 and 5), 7 x 11 (primes: rustfft's Rader/Bluestein paths), 16 x 3, 1 x 4.
        // Tolerance: both sides sum ~N = 77 terms with |term| ~ 1, rounding ~ N * eps ~ 2e-14 relative;
        // 1e-12 leaves margin and still catches any wrong sign, scale or transposition (errors ~ 1).
        let fft = Fft2::new();
        for (w, h) in [(6, 5), (7, 11), (16, 3), (1, 4)] {
            let f = test_field(w, h);
            let mut g = f.clone();
            fft.forward(&mut g);
            let e = rel_l2(g.data(), naive_dft(&f).data());
            assert!(e < 1e-12, "{w}x{h}: {e}");
            fft.inverse(&mut g);
            let e = rel_l2(g.data(), f.data());
            assert!(e < 1e-14, "{w}x{h} round trip: {e}");
        }
    }

    #[test]
    fn fft2_of_a_tone_is_one_bin() {
        let (w, h) = (12, 10);
        let (kx, ky) = (3, 7);
        let mut f = Field::from_fn(w, h, |x, y| {
            Complex64::from_polar(1.0, TAU * ((kx * x) as f64 / w as f64 + (ky * y) as f64 / h as f64))
        });
        Fft2::new().forward(&mut f);
        for y in 0..h {
            for x in 0..w {
                let expected = if (x, y) == (kx, ky) { (w * h) as f64 } else { 0.0 };
                assert!((f[(x, y)] - expected).norm() < 1e-11, "({x},{y}) {}", f[(x, y)]);
            }
        }
    }

    #[test]
    fn partial_rows_are_left_alone_and_the_types_are_shareable() {
        fn shareable<T: Send + Sync>() {}
        shareable::<Fft2>();
        shareable::<crate::reference::AsmPropagator>();
        let mut d = vec![Complex64::new(1.0, 0.0); 7];
        Fft2::new().rows(&mut d, 3, FftDirection::Forward);
        assert_eq!(d[0], Complex64::new(3.0, 0.0));
        assert_eq!(d[6], Complex64::new(1.0, 0.0));
    }

    #[test]
    fn fftfreq_is_numpys() {
        // numpy.fft.fftfreq(5, 0.5) = [0, 0.4, 0.8, -0.8, -0.4]; fftfreq(4, 0.5) = [0, 0.5, -1, -0.5].
        assert_eq!(fftfreq(5, 0.5), vec![0.0, 0.4, 0.8, -0.8, -0.4]);
        assert_eq!(fftfreq(4, 0.5), vec![0.0, 0.5, -1.0, -0.5]);
        assert_eq!(fftfreq(1, 2.0), vec![0.0]);
        assert!(fftfreq(0, 1.0).is_empty());
        // Same arithmetic as numpy (k * (1 / (n d))), so bit-identical, not merely close.
        let f = fftfreq(1366, 10.8e-6);
        assert_eq!(f[683], -683.0 * (1.0 / (1366.0 * 10.8e-6)));
        assert_eq!(f[682], 682.0 * (1.0 / (1366.0 * 10.8e-6)));
    }

    #[test]
    fn smooth_sizes_are_minimal() {
        for n in 0..3000 {
            let m = smooth_size(n).unwrap();
            assert!(m >= n.max(1) && crate::fft::is_smooth(m, &[2, 3, 5, 7]));
            assert!((n.max(1)..m).all(|k| !crate::fft::is_smooth(k, &[2, 3, 5, 7])), "{n} -> {m}");
        }
        assert_eq!(smooth_size(1846), Some(1875));
        assert_eq!(smooth_size(1366), Some(1372));
        assert_eq!(smooth_size(usize::MAX), None);
    }
}
