//! 1-D FFTs and the 2-D row/column passes over a row-major buffer.

use core::ops::Range;

use crate::error::LengthError;
use num_complex::Complex32;

use super::LongHopError;

/// A 1-D complex FFT of one fixed length, in place. `inverse` divides by the length (microfft's
/// convention), so `inverse(forward(x)) = x`. The host can plug a faster FFT in through this trait.
pub trait Fft {
    /// The transform length.
    fn len(&self) -> usize;
    /// True for a zero-length transform (never for [`FftSize`]).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Forward transform (`exp(-i 2 pi k n / N)`), unnormalised; `data.len()` must be [`Fft::len`].
    fn forward(&self, data: &mut [Complex32]) -> Result<(), LongHopError>;
    /// Inverse transform, divided by N; `data.len()` must be [`Fft::len`].
    fn inverse(&self, data: &mut [Complex32]) -> Result<(), LongHopError>;

    /// Transforms the rows `rows` of a row-major grid [`Fft::len`] wide, forward or inverse. The default
    /// is one row after another; an implementation may spread them over threads (same transforms).
    fn rows(&self, data: &mut [Complex32], rows: Range<usize>, inverse: bool) -> Result<(), LongHopError> {
        let n = self.len().max(1);
        for row in data.chunks_exact_mut(n).take(rows.end).skip(rows.start) {
            if inverse { self.inverse(row)? } else { self.forward(row)? }
        }
        Ok(())
    }

    /// Transforms every column of a row-major grid `width` wide and [`Fft::len`] tall (`data.len()` is
    /// `width * len`), forward or inverse. The default gathers one column at a time into `column`
    /// ([`Fft::len`] samples); an implementation with more memory may transform blocks of columns at once
    /// (the same transforms, so the same results up to its own rounding).
    fn columns(
        &self,
        data: &mut [Complex32],
        width: usize,
        column: &mut [Complex32],
        inverse: bool,
    ) -> Result<(), LongHopError> {
        for x in 0..width {
            for (c, row) in column.iter_mut().zip(data.chunks_exact(width)) {
                *c = row[x];
            }
            if inverse {
                self.inverse(column)?
            } else {
                self.forward(column)?
            }
            for (c, row) in column.iter().zip(data.chunks_exact_mut(width)) {
                row[x] = *c;
            }
        }
        Ok(())
    }
}

/// microfft's fixed-size transforms, 16..=4096 points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[allow(missing_docs)] // the variant names are the sizes
pub enum FftSize {
    N16,
    N32,
    N64,
    N128,
    N256,
    N512,
    N1024,
    N2048,
    N4096,
}

impl FftSize {
    /// All sizes, smallest first.
    pub const ALL: [FftSize; 9] = [
        FftSize::N16,
        FftSize::N32,
        FftSize::N64,
        FftSize::N128,
        FftSize::N256,
        FftSize::N512,
        FftSize::N1024,
        FftSize::N2048,
        FftSize::N4096,
    ];

    /// The size of exactly `n` points.
    pub fn new(n: usize) -> Result<FftSize, LongHopError> {
        FftSize::ALL.into_iter().find(|s| s.points() == n).ok_or(LongHopError::UnsupportedFftSize(n))
    }

    /// The smallest size of at least `n` points.
    pub fn at_least(n: usize) -> Result<FftSize, LongHopError> {
        FftSize::ALL.into_iter().find(|s| s.points() >= n).ok_or(LongHopError::UnsupportedFftSize(n))
    }

    /// Points.
    pub const fn points(self) -> usize {
        16 << (self as usize)
    }
}

/// `data` as the fixed-size array microfft takes, or a length error.
fn line<const N: usize>(data: &mut [Complex32]) -> Result<&mut [Complex32; N], LongHopError> {
    let got = data.len();
    data.try_into().map_err(|_| LongHopError::BufferLength(LengthError::exact("FFT line", N, got)))
}

/// [`Fft`]'s two transforms for microfft's sizes, each size named once: `variant => points, forward
/// function, inverse function`.
macro_rules! microfft_sizes {
    ($($variant:ident => $n:literal, $forward:ident, $inverse:ident;)*) => {
        fn forward(&self, data: &mut [Complex32]) -> Result<(), LongHopError> {
            match self {
                $(FftSize::$variant => { let _ = microfft::complex::$forward(line::<$n>(data)?); })*
            }
            Ok(())
        }

        fn inverse(&self, data: &mut [Complex32]) -> Result<(), LongHopError> {
            match self {
                $(FftSize::$variant => { let _ = microfft::inverse::$inverse(line::<$n>(data)?); })*
            }
            Ok(())
        }
    };
}

impl Fft for FftSize {
    fn len(&self) -> usize {
        self.points()
    }

    microfft_sizes! {
        N16 => 16, cfft_16, ifft_16; N32 => 32, cfft_32, ifft_32; N64 => 64, cfft_64, ifft_64;
        N128 => 128, cfft_128, ifft_128; N256 => 256, cfft_256, ifft_256; N512 => 512, cfft_512, ifft_512;
        N1024 => 1024, cfft_1024, ifft_1024; N2048 => 2048, cfft_2048, ifft_2048;
        N4096 => 4096, cfft_4096, ifft_4096;
    }
}

/// A 2-D FFT of a row-major grid: `x` along the rows (the grid's width long) and `y` along the columns (its
/// height long). Both passes go through [`Fft::rows`] and [`Fft::columns`], so a faster FFT plugged in
/// there serves the whole grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fft2<F> {
    /// The FFT along rows.
    pub x: F,
    /// The FFT along columns.
    pub y: F,
}

impl<F: Fft> Fft2<F> {
    /// The 2-D FFT of the `x.len()` x `y.len()` grid `data`, through `column` (`y.len()` samples of
    /// scratch), forward or `inverse` (divided by the grid size, as [`Fft::inverse`]). Row FFTs run on
    /// `rows` only: forward, the caller promises the other rows are zero (whose transform is zero), and
    /// the rows go first; inverse, they are the rows the caller will read (the others are left
    /// half-transformed), and the columns go first.
    pub fn transform(
        &self,
        data: &mut [Complex32],
        rows: Range<usize>,
        column: &mut [Complex32],
        inverse: bool,
    ) -> Result<(), LongHopError> {
        self.check(data, column)?;
        let rows = rows.start..rows.end.min(self.y.len());
        if inverse {
            self.y.columns(data, self.x.len(), column, true)?;
            self.x.rows(data, rows, true)
        } else {
            self.x.rows(data, rows, false)?;
            self.y.columns(data, self.x.len(), column, false)
        }
    }

    fn check(&self, data: &[Complex32], column: &[Complex32]) -> Result<(), LongHopError> {
        let (fx, fy) = (self.x.len(), self.y.len());
        if data.len() != fx * fy {
            return Err(LongHopError::BufferLength(LengthError::exact("2-D FFT grid", fx * fy, data.len())));
        }
        if column.len() != fy {
            return Err(LongHopError::BufferLength(LengthError::exact("column scratch", fy, column.len())));
        }
        Ok(())
    }
}

/// The caller's buffers of one long hop: the FFT grid (or tile), one column of scratch and, optionally, the
/// transfer function evaluated once on that grid ([`super::Transfer::fill`]; `None`: evaluated on the fly).
#[derive(Debug)]
pub struct HopWork<'a> {
    /// The FFT grid (the full frame's grid, or one tile).
    pub grid: &'a mut [Complex32],
    /// One column of the grid.
    pub column: &'a mut [Complex32],
    /// The transfer function on the grid, or `None`.
    pub table: Option<&'a [Complex32]>,
}

impl<'a> HopWork<'a> {
    /// The grid and column scratch, without a table.
    pub fn new(grid: &'a mut [Complex32], column: &'a mut [Complex32]) -> Self {
        HopWork { grid, column, table: None }
    }

    /// The same buffers with the transfer function's table (or none).
    pub fn with_table(self, table: Option<&'a [Complex32]>) -> Self {
        HopWork { table, ..self }
    }
}
