//! A zero-padded 2-D FFT grid for a `w x h` frame centred in a `gw x gh` grid (the core long hop's layout),
//! pruned to the rows that hold data: the forward transform runs its row FFTs on the frame's `h` rows only,
//! the inverse its row FFTs on the rows it returns. Generic over the grid's float type: f64 for the
//! finite-difference tests, f32 for training speed (frames stay f64 outside the grid).

use std::sync::Arc;

use num_complex::{Complex, Complex64};
use rustfft::{Fft, FftNum, FftPlanner};

/// A float type of the FFT grid.
pub trait Real: FftNum + Into<f64> {
    /// From f64 (rounding).
    fn of(v: f64) -> Self;
}
impl Real for f64 {
    fn of(v: f64) -> Self {
        v
    }
}
impl Real for f32 {
    fn of(v: f64) -> Self {
        v as f32
    }
}

/// A complex f64 as a grid sample.
pub fn to_grid<T: Real>(v: Complex64) -> Complex<T> {
    Complex::new(T::of(v.re), T::of(v.im))
}

/// A grid sample as a complex f64.
pub fn from_grid<T: Real>(v: Complex<T>) -> Complex64 {
    Complex64::new(v.re.into(), v.im.into())
}

/// Plans and geometry of one padded grid.
#[derive(Clone)]
pub struct PaddedFft<T: Real> {
    /// Frame width and height.
    pub w: usize,
    /// Frame height.
    pub h: usize,
    /// Grid width (the engine's long-hop grid: 5-smooth).
    pub gw: usize,
    /// Grid height.
    pub gh: usize,
    left: usize,
    top: usize,
    row_f: Arc<dyn Fft<T>>,
    row_i: Arc<dyn Fft<T>>,
    col_f: Arc<dyn Fft<T>>,
    col_i: Arc<dyn Fft<T>>,
}

impl<T: Real> std::fmt::Debug for PaddedFft<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PaddedFft({}x{} in {}x{})", self.w, self.h, self.gw, self.gh)
    }
}

impl<T: Real> PaddedFft<T> {
    /// A `w x h` frame centred (offset `((gw - w) / 2, (gh - h) / 2)`, as `FullFrame`) in a `gw x gh` grid.
    pub fn new(w: usize, h: usize, gw: usize, gh: usize) -> Self {
        let mut p = FftPlanner::new();
        PaddedFft {
            w,
            h,
            gw,
            gh,
            left: (gw - w) / 2,
            top: (gh - h) / 2,
            row_f: p.plan_fft_forward(gw),
            row_i: p.plan_fft_inverse(gw),
            col_f: p.plan_fft_forward(gh),
            col_i: p.plan_fft_inverse(gh),
        }
    }

    /// Grid samples.
    pub fn len(&self) -> usize {
        self.gw * self.gh
    }

    /// Always false (a grid has at least one sample).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn columns(&self, work: &mut [Complex<T>], fft: &Arc<dyn Fft<T>>) {
        crate::fft::columns(&**fft, work, self.gw, &mut Vec::new(), None);
    }

    /// `work = FFT(pad(frame))` (unnormalised); `frame` is `w * h`, row-major.
    pub fn forward(&self, frame: &[Complex64], work: &mut [Complex<T>]) {
        work.fill(Complex::new(T::zero(), T::zero()));
        let mut scratch = vec![Complex::new(T::zero(), T::zero()); self.row_f.get_inplace_scratch_len()];
        for (y, src) in frame.chunks_exact(self.w).enumerate() {
            let row = &mut work[(self.top + y) * self.gw..(self.top + y + 1) * self.gw];
            row[self.left..self.left + self.w].iter_mut().zip(src).for_each(|(d, s)| *d = to_grid(*s));
            self.row_f.process_with_scratch(row, &mut scratch);
        }
        self.columns(work, &self.col_f);
    }

    /// `frame = crop(IFFT(work)) / (gw gh)`; `work` is destroyed.
    pub fn inverse(&self, work: &mut [Complex<T>], frame: &mut [Complex64]) {
        self.columns(work, &self.col_i);
        let mut scratch = vec![Complex::new(T::zero(), T::zero()); self.row_i.get_inplace_scratch_len()];
        let norm = 1.0 / (self.gw * self.gh) as f64;
        for (y, dst) in frame.chunks_exact_mut(self.w).enumerate() {
            let row = &mut work[(self.top + y) * self.gw..(self.top + y + 1) * self.gw];
            self.row_i.process_with_scratch(row, &mut scratch);
            for (d, s) in dst.iter_mut().zip(&row[self.left..self.left + self.w]) {
                *d = from_grid(*s) * norm;
            }
        }
    }

    /// `out = crop(IFFT(H . FFT(pad(frame))))`: a propagation with transfer table `h` (this grid).
    pub fn propagate(&self, frame: &[Complex64], h: &[Complex<T>], out: &mut [Complex64], work: &mut [Complex<T>]) {
        self.forward(frame, work);
        work.iter_mut().zip(h).for_each(|(v, h)| *v = *v * h);
        self.inverse(work, out);
    }

    /// The adjoint of [`PaddedFft::propagate`]: the same with `conj(H)` (the FFT pair is unitary up to a
    /// factor that cancels between forward and inverse).
    pub fn propagate_adjoint(
        &self,
        grad: &[Complex64],
        h: &[Complex<T>],
        out: &mut [Complex64],
        work: &mut [Complex<T>],
    ) {
        self.forward(grad, work);
        work.iter_mut().zip(h).for_each(|(v, h)| *v = *v * h.conj());
        self.inverse(work, out);
    }
}
