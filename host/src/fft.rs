//! The host's FFT building blocks, shared by the engine's f32 long hop ([`crate::engine::fft`]), the f64
//! reference ([`crate::reference::fft`]) and the trainer's padded grid ([`crate::train::fft`]): smooth
//! sizes, the blocked transpose that puts columns in contiguous memory, and batches of 1-D transforms
//! spread over rayon's pool.

use num_complex::Complex;
use rayon::prelude::*;
use rustfft::{Fft, FftNum};

/// Columns gathered per transpose block: 16 samples of each source row per gather.
const BLOCK: usize = 16;
/// Lines per rayon task, so that short lines do not drown in scheduling.
const LINES: usize = 8;

/// True when `n >= 1` has no prime factor outside `primes`.
pub fn is_smooth(mut n: usize, primes: &[usize]) -> bool {
    if n == 0 {
        return false;
    }
    for &p in primes {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

/// The smallest size `>= n` with no prime factor outside `primes` (`None` on overflow).
pub fn next_smooth(n: usize, primes: &[usize]) -> Option<usize> {
    let mut m = n.max(1);
    while !is_smooth(m, primes) {
        m = m.checked_add(1)?;
    }
    Some(m)
}

/// `dst` (`w` rows of `h`) = transpose of `src` (`h` rows of `w`), [`BLOCK`] output rows per rayon task
/// (each task reads that many consecutive samples of every input row).
pub fn transpose<T: Copy + Send + Sync>(src: &[T], dst: &mut [T], w: usize, h: usize) {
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

/// Transforms every `plan.len()`-long line of `data` (a whole number of lines), [`LINES`] per rayon task,
/// each multiplied by `scale` afterwards where given.
pub fn lines<T: FftNum>(plan: &dyn Fft<T>, data: &mut [Complex<T>], scale: Option<T>) {
    let n = plan.len().max(1);
    let scratch_len = plan.get_inplace_scratch_len();
    data.par_chunks_mut(n * LINES).for_each_init(
        || vec![Complex::new(T::zero(), T::zero()); scratch_len],
        |scratch, chunk| {
            plan.process_with_scratch(chunk, scratch);
            if let Some(s) = scale {
                chunk.iter_mut().for_each(|v| *v = *v * s);
            }
        },
    );
}

/// Transforms every column of a `w x h` row-major grid with `plan` (length `h`) through a transpose into
/// `transposed` (resized to the grid), so that every 1-D FFT reads consecutive samples.
pub fn columns<T: FftNum>(
    plan: &dyn Fft<T>,
    data: &mut [Complex<T>],
    w: usize,
    transposed: &mut Vec<Complex<T>>,
    scale: Option<T>,
) {
    let h = plan.len();
    transposed.resize(w * h, Complex::new(T::zero(), T::zero()));
    transpose(data, transposed, w, h);
    lines(plan, transposed, scale);
    transpose(transposed, data, h, w);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sizes() {
        assert_eq!(next_smooth(1666, &[2, 3, 5]), Some(1728));
        assert_eq!(next_smooth(1368, &[2, 3, 5]), Some(1440));
        assert_eq!(next_smooth(1, &[2, 3, 5]), Some(1));
        assert!(is_smooth(1875, &[2, 3, 5]) && !is_smooth(1680, &[2, 3, 5]) && !is_smooth(0, &[2, 3, 5]));
        assert!(is_smooth(1680, &[2, 3, 5, 7]) && !is_smooth(11, &[2, 3, 5, 7]));
    }

    #[test]
    fn transpose_round_trips_odd_shapes() {
        let (w, h) = (37, 5);
        let src: Vec<usize> = (0..w * h).collect();
        let mut t = vec![0; w * h];
        transpose(&src, &mut t, w, h);
        assert_eq!(t[3 * h + 2], src[2 * w + 3]);
        let mut back = vec![0; w * h];
        transpose(&t, &mut back, h, w);
        assert_eq!(back, src);
    }
}
