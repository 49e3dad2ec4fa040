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
use rayon::prelude::*;
use rph_core::longhop::{Fft, LongHopError};
use rustfft::FftPlanner;

/// Columns gathered per transpose block: 16 complex f32 = 128 bytes of each row per gather.
const BLOCK: usize = 16;
/// FFT lines per rayon task.
const LINES: usize = 8;

/// True when `n >= 1` has no prime factor above 5.
pub fn is_5_smooth(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

/// The smallest 5-smooth size `>= n` (`None` on overflow).
pub fn smooth_5(n: usize) -> Option<usize> {
    let mut m = n.max(1);
    while !is_5_smooth(m) {
        m = m.checked_add(1)?;
    }
    Some(m)
}

/// One transform length planned with rustfft (forward and inverse). Rows and columns of a grid are spread
/// over rayon's pool ([`Fft::rows`], [`Fft::columns`]): columns through a blocked transpose into a grid
/// buffer kept here, so every 1-D FFT runs on contiguous memory.
pub struct RustFft {
    n: usize,
    forward: Arc<dyn rustfft::Fft<f32>>,
    inverse: Arc<dyn rustfft::Fft<f32>>,
    scratch_len: usize,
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
        let scratch_len = forward.get_inplace_scratch_len().max(inverse.get_inplace_scratch_len());
        RustFft { n: n.max(1), forward, inverse, scratch_len, transposed: Mutex::new(Vec::new()) }
    }

    /// Transforms whole lines of `data` (a multiple of n), `LINES` per rayon task, inverse divided by n.
    fn lines(&self, data: &mut [Complex32], inverse: bool) {
        let n = self.n;
        let plan = if inverse { &self.inverse } else { &self.forward };
        let s = 1.0 / n as f32;
        data.par_chunks_mut(n * LINES).for_each_init(
            || vec![Complex32::new(0.0, 0.0); self.scratch_len],
            |scratch, chunk| {
                plan.process_with_scratch(chunk, scratch);
                if inverse {
                    chunk.iter_mut().for_each(|v| *v *= s);
                }
            },
        );
    }

    fn check(&self, data: &[Complex32]) -> Result<(), LongHopError> {
        if data.len() != self.n {
            return Err(LongHopError::BufferLength(LengthError::exact("FFT line", self.n, data.len())));
        }
        Ok(())
    }
}

/// `dst` (`w` rows of `h`) = transpose of `src` (`h` rows of `w`), in blocks of [`BLOCK`] output rows per
/// rayon task (each task reads BLOCK consecutive samples of every input row).
fn transpose(src: &[Complex32], dst: &mut [Complex32], w: usize, h: usize) {
    dst.par_chunks_mut(BLOCK * h).enumerate().for_each(|(b, out)| {
        let x0 = b * BLOCK;
        let bw = out.len() / h;
        for (y, row) in src.chunks_exact(w).enumerate() {
            for (c, v) in row[x0..x0 + bw].iter().enumerate() {
                out[c * h + y] = *v;
            }
        }
    });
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
        t.resize(width * h, Complex32::new(0.0, 0.0));
        transpose(data, &mut t, width, h);
        self.lines(&mut t, inverse);
        transpose(&t, data, h, width);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rph_core::longhop::FftSize;

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_5(1666), Some(1728));
        assert_eq!(smooth_5(1368), Some(1440));
        assert_eq!(smooth_5(1), Some(1));
        assert!(is_5_smooth(1875) && !is_5_smooth(1680) && !is_5_smooth(7) && !is_5_smooth(0));
    }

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
