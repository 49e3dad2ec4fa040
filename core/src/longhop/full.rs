//! The full-frame long hop: one zero-padded power-of-two FFT grid.

use crate::error::LengthError;
use num_complex::Complex32;

use super::error::check_lengths;
use super::tiled::spread_px_ceil;
use super::{Fft, Fft2, FftSize, HopWork, LongHopError, Transfer};
use crate::optics::{Colour, Optics};

/// A full-frame long hop: the `W` x `H` field sits centred in a power-of-two grid of at least
/// `(W + pad) x (H + pad)` with a band-edge taper (`(W + 2 pad) x (H + 2 pad)` with the hard edge), `pad` the diffraction spread over the distance
/// ([`Optics::long_hop_padding_px`] for the long hop) plus, with a taper, the taper's tail margin for 1e-4
/// ([`super::halo_margin_px`]).
///
/// **Why `W + pad` and not `W + 2 pad` (with a taper).** The hop only returns the `W x H` window it was given. On a grid
/// of side `N` the circular convolution adds to output `x` the impulse response at `x - x' +- N`; for input
/// and output both in `[0, W)` that offset is at least `N - W + 1` in size, so `N >= W + pad` keeps every
/// wrapped term beyond the `pad` the response reaches. (The light that spreads outside the window, which
/// would need `W + 2 pad`, is discarded anyway.) Without a taper the response has no end (its tail falls
/// off like 1/x), and the grid keeps `pad` on both sides. With the spread alone and no margin, a 96 x 64 field at
/// 5 mm on a 128 x 128 grid was 1.4e-3 off a wider grid. 1280 x 800 at 100 mm: 2048 x 2048 for every
/// colour on microfft's powers of two; the host's 5-smooth grids are 1600 x 1125 and smaller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullFrame {
    width: usize,
    height: usize,
    pad: usize,
    grid_w: usize,
    grid_h: usize,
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
        let (mw, mh, pad) = Self::need(optics, colour, z, taper)?;
        let grid = (FftSize::at_least(mw)?.points(), FftSize::at_least(mh)?.points());
        Self::plan(optics, colour, z, taper, pad, grid)
    }

    /// [`FullFrame::with_distance`] on a grid of the caller's choice (any FFT sizes, e.g. 5-smooth ones
    /// for a mixed-radix FFT), at least [`FullFrame::min_grid`] on each side; the field sits centred as on
    /// the power-of-two grid, so only the grid's zero padding differs. [`FullFrame::microfft`] needs
    /// power-of-two sides; [`FullFrame::run`] takes any [`Fft`].
    pub fn with_grid(
        optics: &Optics,
        colour: Colour,
        z: f64,
        taper: f64,
        grid: (usize, usize),
    ) -> Result<FullFrame, LongHopError> {
        let (mw, mh, pad) = Self::need(optics, colour, z, taper)?;
        if grid.0 < mw {
            return Err(LongHopError::BufferLength(LengthError::exact("grid width", mw, grid.0)));
        }
        if grid.1 < mh {
            return Err(LongHopError::BufferLength(LengthError::exact("grid height", mh, grid.1)));
        }
        Self::plan(optics, colour, z, taper, pad, grid)
    }

    /// The smallest grid (width, height) a hop over `z` needs: `(W + pad, H + pad)` with a taper,
    /// `(W + 2 pad, H + 2 pad)` without (see the type's docs).
    pub fn min_grid(optics: &Optics, colour: Colour, z: f64, taper: f64) -> Result<(usize, usize), LongHopError> {
        Self::need(optics, colour, z, taper).map(|(w, h, _)| (w, h))
    }

    fn need(optics: &Optics, colour: Colour, z: f64, taper: f64) -> Result<(usize, usize, usize), LongHopError> {
        let spread = spread_px_ceil(optics, colour, z)?;
        let margin = if taper > 0.0 { super::halo_margin_px(taper, 1e-4)? } else { 0 };
        let pad = spread.saturating_add(margin);
        // A taper bounds the impulse response's tail beyond `pad` by the margin's 1e-4, so the window's
        // output needs `W + pad`; the hard edge's tail falls off like 1/x (at 1280 x 800, 100 mm, green:
        // 2.0e-2 relative L2 with `W + pad` against 9.2e-3 with `W + 2 pad`, both against an f64 hop
        // padded 2x the spread, measured with `cargo run --release -p rph-tests --example longhop_full`
        // while this rule was `W + pad` for both), so it keeps
        // `pad` on both sides of the window.
        let sides = if taper > 0.0 { 1 } else { 2 };
        let need = |n: usize| n.saturating_add(pad.saturating_mul(sides));
        Ok((need(optics.width() as usize), need(optics.height() as usize), pad))
    }

    fn plan(
        optics: &Optics,
        colour: Colour,
        z: f64,
        taper: f64,
        pad: usize,
        (gw, gh): (usize, usize),
    ) -> Result<FullFrame, LongHopError> {
        let (width, height) = (optics.width() as usize, optics.height() as usize);
        let transfer = Transfer::new(gw, gh, optics.propagation(colour, z, taper))?;
        let (left, top) = ((gw - width) / 2, (gh - height) / 2);
        Ok(FullFrame { width, height, pad, grid_w: gw, grid_h: gh, left, top, transfer })
    }

    /// Padding per side it was planned for, pixels.
    pub fn pad(&self) -> usize {
        self.pad
    }
    /// microfft's 2-D FFT of the grid; an error for a grid [`FullFrame::with_grid`] made with a side
    /// microfft does not have.
    pub fn microfft(&self) -> Result<Fft2<FftSize>, LongHopError> {
        Ok(Fft2 { x: FftSize::new(self.grid_w)?, y: FftSize::new(self.grid_h)? })
    }
    /// The FFT grid (width, height).
    pub fn grid(&self) -> (usize, usize) {
        (self.grid_w, self.grid_h)
    }
    /// Where the `W x H` window sits in the grid: (left, top), the grid samples before its first column
    /// and row (for a host that runs the hop's passes itself).
    pub fn offset(&self) -> (usize, usize) {
        (self.left, self.top)
    }
    /// Samples of the work buffer: grid width x grid height.
    pub fn work_len(&self) -> usize {
        self.grid_w * self.grid_h
    }
    /// Samples of the column scratch: the grid height.
    pub fn column_len(&self) -> usize {
        self.grid_h
    }
    /// The transfer function on the grid (for [`Transfer::fill`] of a reusable table).
    pub fn transfer(&self) -> &Transfer {
        &self.transfer
    }

    /// Propagates `input` (`W * H`, row-major) into `output` with `fft` (of the grid's sizes:
    /// [`FullFrame::microfft`], or any [`Fft`]); `work.grid` holds [`FullFrame::work_len`] samples.
    pub fn run(
        &self,
        fft: &Fft2<impl Fft>,
        input: &[Complex32],
        output: &mut [Complex32],
        work: HopWork<'_>,
    ) -> Result<(), LongHopError> {
        let HopWork { grid: work, column, table } = work;
        let (gw, gh) = self.grid();
        let n = self.width * self.height;
        check_lengths([
            ("long-hop input", input.len(), n),
            ("long-hop output", output.len(), n),
            ("row FFT", fft.x.len(), gw),
            ("column FFT", fft.y.len(), gh),
            ("work grid", work.len(), gw * gh),
        ])?;
        work.fill(Complex32::new(0.0, 0.0));
        for (src, dst) in input.chunks_exact(self.width).zip(work.chunks_exact_mut(gw).skip(self.top)) {
            dst[self.left..self.left + self.width].copy_from_slice(src);
        }
        let rows = self.top..self.top + self.height;
        fft.transform(work, rows.clone(), column, false)?;
        self.transfer.apply(work, table)?;
        fft.transform(work, rows, column, true)?;
        for (dst, src) in output.chunks_exact_mut(self.width).zip(work.chunks_exact(gw).skip(self.top)) {
            dst.copy_from_slice(&src[self.left..self.left + self.width]);
        }
        Ok(())
    }
}
