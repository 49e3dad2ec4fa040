//! The long hop's FFT on the host: rustfft (f32, mixed radix, AVX where the CPU has it) behind the core's
//! [`rph_core::longhop::Fft`] trait, on 5-smooth grids instead of microfft's powers of two.
//!
//! 1280 x 800 needs, with the hard edge (taper 0), (W + 2 pad) x (H + 2 pad) = 1666 x 1186, 1726 x 1246, 1848 x 1368 (pad 193, 223,
//! 284 px for blue, green, red); the 5-smooth grids just above, 1728 x 1200, 1728 x 1250, 1875 x 1440,
//! hold 0.49, 0.51, 0.64 of microfft's 2048 x 2048 samples. Columns are transformed in blocks gathered into contiguous memory, so every 1-D
//! FFT reads consecutive samples; rows and column blocks are spread over rayon's pool.

use rph_core::LengthError;
use std::sync::{Arc, Mutex};

use num_complex::Complex32;
use rph_core::longhop::{Fft, LongHopError};
use rustfft::FftPlanner;

use crate::fft::{columns, lines, next_smooth};

/// The smallest 5-smooth size `>= n` (`None` on overflow): the long hop's grid sides.
pub fn smooth_5(n: usize) -> Option<usize> {
    next_smooth(n, &[2, 3, 5])
}

/// One transform length planned with rustfft (forward and inverse). Rows and columns of a grid are spread
/// over rayon's pool ([`Fft::rows`], [`Fft::columns`]): columns through a blocked transpose into a grid
/// buffer kept here, so every 1-D FFT runs on contiguous memory.
pub struct RustFft {
    n: usize,
    forward: Arc<dyn rustfft::Fft<f32>>,
    inverse: Arc<dyn rustfft::Fft<f32>>,
    transposed: Mutex<Vec<Complex32>>,
}

impl std::fmt::Debug for RustFft {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RustFft({})", self.n)
    }
}

impl RustFft {
    /// Plans an `n`-point transform (`n >= 1`).
    pub fn new(planner: &mut FftPlanner<f32>, n: usize) -> RustFft {
        let forward = planner.plan_fft_forward(n.max(1));
        let inverse = planner.plan_fft_inverse(n.max(1));
        RustFft { n: n.max(1), forward, inverse, transposed: Mutex::new(Vec::new()) }
    }

    /// Transforms whole lines of `data` (a multiple of n), inverse divided by n.
    fn lines(&self, data: &mut [Complex32], inverse: bool) {
        let (plan, scale) = self.plan(inverse);
        lines(&**plan, data, scale);
    }

    fn plan(&self, inverse: bool) -> (&Arc<dyn rustfft::Fft<f32>>, Option<f32>) {
        if inverse { (&self.inverse, Some(1.0 / self.n as f32)) } else { (&self.forward, None) }
    }

    fn check(&self, data: &[Complex32]) -> Result<(), LongHopError> {
        if data.len() != self.n {
            return Err(LongHopError::BufferLength(LengthError::exact("FFT line", self.n, data.len())));
        }
        Ok(())
    }
}

impl Fft for RustFft {
    fn len(&self) -> usize {
        self.n
    }

    fn forward(&self, data: &mut [Complex32]) -> Result<(), LongHopError> {
        self.check(data)?;
        self.lines(data, false);
        Ok(())
    }

    fn inverse(&self, data: &mut [Complex32]) -> Result<(), LongHopError> {
        self.check(data)?;
        self.lines(data, true);
        Ok(())
    }

    fn rows(&self, data: &mut [Complex32], rows: std::ops::Range<usize>, inverse: bool) -> Result<(), LongHopError> {
        let n = self.n;
        let (lo, hi) = (rows.start.min(data.len() / n), rows.end.min(data.len() / n));
        if lo < hi {
            self.lines(&mut data[lo * n..hi * n], inverse);
        }
        Ok(())
    }

    fn columns(
        &self,
        data: &mut [Complex32],
        width: usize,
        _column: &mut [Complex32],
        inverse: bool,
    ) -> Result<(), LongHopError> {
        let h = self.n;
        if data.len() != width * h {
            return Err(LongHopError::BufferLength(LengthError::exact("2-D FFT grid", width * h, data.len())));
        }
        let mut t = self.transposed.lock().unwrap_or_else(|e| e.into_inner());
        let (plan, scale) = self.plan(inverse);
        columns(&**plan, data, width, &mut t, scale);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::longhop::FftSize;

    #[test]
    fn matches_microfft_lines_and_columns() {
        // Same transform as microfft on power-of-two lengths (f32 rounding, ~1e-7 relative), with the same
        // inverse normalisation; the blocked column pass equals the default one-column pass.
        let mut planner = FftPlanner::new();
        let n = 64;
        let r = RustFft::new(&mut planner, n);
        let x: Vec<Complex32> =
            (0..n).map(|i| Complex32::new((i as f32 * 0.37).sin(), (i as f32 * 0.11).cos())).collect();
        let (mut a, mut b) = (x.clone(), x.clone());
        r.forward(&mut a).unwrap();
        FftSize::N64.forward(&mut b).unwrap();
        let err = a.iter().zip(&b).map(|(p, q)| (p - q).norm()).fold(0.0f32, f32::max);
        assert!(err < 1e-4, "{err}");
        r.inverse(&mut a).unwrap();
        let err = a.iter().zip(&x).map(|(p, q)| (p - q).norm()).fold(0.0f32, f32::max);
        assert!(err < 1e-5, "{err}");
        assert!(r.forward(&mut a[1..]).is_err());
        let width = 37;
        let grid: Vec<Complex32> =
            (0..width * n).map(|i| Complex32::new((i as f32).sin(), (i as f32 * 0.5).cos())).collect();
        let (mut g1, mut g2) = (grid.clone(), grid);
        let mut col = vec![Complex32::new(0.0, 0.0); n];
        r.columns(&mut g1, width, &mut col, false).unwrap();
        FftSize::N64.columns(&mut g2, width, &mut col, false).unwrap();
        let err = g1.iter().zip(&g2).map(|(p, q)| (p - q).norm()).fold(0.0f32, f32::max);
        assert!(err < 1e-4, "{err}");
    }
}
