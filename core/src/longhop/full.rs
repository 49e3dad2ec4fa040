//! The full-frame long hop: one zero-padded power-of-two FFT grid.

use num_complex::Complex32;

use super::{Fft, FftSize, LongHopError, Transfer, fft2_forward, fft2_inverse};
use crate::optics::{Colour, Optics};

/// A full-frame long hop: the `W` x `H` field sits centred in a power-of-two grid of at least
/// `(W + 2 pad) x (H + 2 pad)`, `pad` the diffraction spread over the distance
/// ([`Optics::long_hop_padding_px`] for the long hop) plus, with a taper, the taper's tail margin for 1e-4
/// ([`super::halo_margin_px`]), so the circular convolution does not wrap within the impulse response.
/// (With the spread alone, a 96 x 64 field at 5 mm on a 128 x 128 grid was 1.4e-3 off a wider grid.)
/// 1280 x 800 at 100 mm: 2048 x 2048 for every colour (32 MiB of work buffer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullFrame {
    width: usize,
    height: usize,
    pad: usize,
    fft_x: FftSize,
    fft_y: FftSize,
    left: usize,
    top: usize,
    transfer: Transfer,
}

impl FullFrame {
    /// The hop from the last layer back to the SLM (`z = -`[`Optics::long_hop_distance`]) at a colour.
    pub fn new(optics: &Optics, colour: Colour, taper: f64) -> Result<FullFrame, LongHopError> {
        FullFrame::with_distance(optics, colour, -optics.long_hop_distance(), taper)
    }

    /// A hop over any distance `z` (metres, negative: towards the SLM) on the optics' frame, pitch and
    /// wavelength; padding `ceil(spread_px(colour, z))` per side.
    pub fn with_distance(optics: &Optics, colour: Colour, z: f64, taper: f64) -> Result<FullFrame, LongHopError> {
        if !z.is_finite() {
            return Err(LongHopError::Distance(z));
        }
        let (width, height) = (optics.width() as usize, optics.height() as usize);
        let spread = libm::ceil(optics.spread_px(colour, z)).min(u32::MAX as f64) as usize;
        let margin = if taper > 0.0 { super::halo_margin_px(taper, 1e-4)? } else { 0 };
        let pad = spread.saturating_add(margin);
        let need = |n: usize| n.saturating_add(pad.saturating_mul(2));
        let fft_x = FftSize::at_least(need(width))?;
        let fft_y = FftSize::at_least(need(height))?;
        let (gw, gh) = (fft_x.points(), fft_y.points());
        let transfer = Transfer::new(gw, gh, optics.pitch(), optics.wavelength(colour), z, taper)?;
        Ok(FullFrame { width, height, pad, fft_x, fft_y, left: (gw - width) / 2, top: (gh - height) / 2, transfer })
    }

    /// Padding per side it was planned for, pixels.
    pub fn pad(&self) -> usize {
        self.pad
    }
    /// The FFT sizes (x, y).
    pub fn fft_sizes(&self) -> (FftSize, FftSize) {
        (self.fft_x, self.fft_y)
    }
    /// The FFT grid (width, height).
    pub fn grid(&self) -> (usize, usize) {
        (self.fft_x.points(), self.fft_y.points())
    }
    /// Samples of the work buffer: grid width x grid height.
    pub fn work_len(&self) -> usize {
        self.fft_x.points() * self.fft_y.points()
    }
    /// Samples of the column scratch: the grid height.
    pub fn column_len(&self) -> usize {
        self.fft_y.points()
    }
    /// The transfer function on the grid (for [`Transfer::fill`] of a reusable table).
    pub fn transfer(&self) -> &Transfer {
        &self.transfer
    }

    /// Propagates `input` (`W * H`, row-major) into `output` with microfft.
    pub fn run(
        &self,
        input: &[Complex32],
        output: &mut [Complex32],
        work: &mut [Complex32],
        column: &mut [Complex32],
        table: Option<&[Complex32]>,
    ) -> Result<(), LongHopError> {
        self.run_with(&self.fft_x, &self.fft_y, input, output, work, column, table)
    }

    /// [`FullFrame::run`] with any FFT of the grid's sizes (`fft_x` along rows, `fft_y` along columns).
    #[allow(clippy::too_many_arguments)]
    pub fn run_with(
        &self,
        fft_x: &impl Fft,
        fft_y: &impl Fft,
        input: &[Complex32],
        output: &mut [Complex32],
        work: &mut [Complex32],
        column: &mut [Complex32],
        table: Option<&[Complex32]>,
    ) -> Result<(), LongHopError> {
        let (gw, gh) = self.grid();
        let n = self.width * self.height;
        for (what, got, expected) in [
            ("long-hop input", input.len(), n),
            ("long-hop output", output.len(), n),
            ("row FFT", fft_x.len(), gw),
            ("column FFT", fft_y.len(), gh),
        ] {
            if got != expected {
                return Err(LongHopError::BufferLength { what, got, expected });
            }
        }
        if work.len() != gw * gh {
            return Err(LongHopError::BufferLength { what: "work grid", got: work.len(), expected: gw * gh });
        }
        work.fill(Complex32::new(0.0, 0.0));
        for (src, dst) in input.chunks_exact(self.width).zip(work.chunks_exact_mut(gw).skip(self.top)) {
            dst[self.left..self.left + self.width].copy_from_slice(src);
        }
        let rows = self.top..self.top + self.height;
        fft2_forward(fft_x, fft_y, work, rows.clone(), column)?;
        self.transfer.apply(work, table)?;
        fft2_inverse(fft_x, fft_y, work, rows, column)?;
        for (dst, src) in output.chunks_exact_mut(self.width).zip(work.chunks_exact(gw).skip(self.top)) {
            dst.copy_from_slice(&src[self.left..self.left + self.width]);
        }
        Ok(())
    }
}
