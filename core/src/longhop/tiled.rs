//! The tiled (overlap-save) long hop, for working sets smaller than a full frame.

use num_complex::Complex32;

use super::error::check_lengths;
use super::{Fft2, FftSize, HopWork, LongHopError, Transfer};
use crate::optics::{Colour, Optics};

/// Pixels of halo beyond the geometric spread that a raised-cosine band-edge taper of fraction `taper`
/// needs for a relative-L2 `tolerance` in [1e-4, 1e-2]: `ceil(K(tol) / taper)`, `K` = 0.8, 2.4, 6.4 at
/// 1e-2, 1e-3, 1e-4 (piecewise linear in log10 tol).
///
/// The rule bounds the overlap-save measurements of docs/DESIGN.md section 3 (1280 x 800 random-phase field, 1024
/// tiles, 100 mm): halos 208/238/298 px (450/520/660 nm) for 1e-3 at a 10 % taper, against spreads of
/// 193/223/284 px, give `K = 1.5`; 5 % needs up to 47 px (`K = 2.35`); 1e-4 needs 63 px at 10 % and
/// 127 px at 5 % (`K = 6.35`). Without a taper no practical halo reaches these tolerances.
pub fn halo_margin_px(taper: f64, tolerance: f64) -> Result<usize, LongHopError> {
    if !(0.0..=1.0).contains(&taper) {
        return Err(LongHopError::Taper(taper));
    }
    if !(1e-4..=1e-2).contains(&tolerance) {
        return Err(LongHopError::Tolerance(tolerance));
    }
    if taper == 0.0 {
        return Err(LongHopError::NoPracticalHalo);
    }
    let decades = -libm::log10(tolerance); // 2..=4
    let k = if decades <= 3.0 { 0.8 + 1.6 * (decades - 2.0) } else { 2.4 + 4.0 * (decades - 3.0) };
    // The slack keeps 2.4 / 0.1 = 24.000000000000004 at 24.
    Ok(libm::ceil(k / taper - 1e-9) as usize)
}

/// The diffraction spread over `z` at a colour, whole pixels rounded up (saturating): the part of the
/// full frame's padding and of the tile's halo that the geometry alone needs.
pub(super) fn spread_px_ceil(optics: &Optics, colour: Colour, z: f64) -> Result<usize, LongHopError> {
    if !z.is_finite() {
        return Err(LongHopError::Distance(z));
    }
    Ok(libm::ceil(optics.spread_px(colour, z)).min(u32::MAX as f64) as usize)
}

/// A tiled long hop: `tile` x `tile` FFTs, each producing a `block` x `block` output square from its
/// input square widened by `halo` on every side (overlap-save; H sampled on the tile grid, so all tiles
/// share one transfer function).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tiled {
    width: usize,
    height: usize,
    fft: FftSize,
    halo: usize,
    block: usize,
    transfer: Transfer,
}

impl Tiled {
    /// The hop from the last layer back to the SLM (`z = -`[`Optics::long_hop_distance`]), halo from
    /// [`halo_margin_px`] plus the spread ([`Optics::long_hop_padding_px`]).
    pub fn new(
        optics: &Optics,
        colour: Colour,
        taper: f64,
        tolerance: f64,
        tile: FftSize,
    ) -> Result<Tiled, LongHopError> {
        Tiled::with_distance(optics, colour, -optics.long_hop_distance(), taper, tolerance, tile)
    }

    /// A hop over any distance `z` (metres), halo `ceil(spread_px(colour, z)) + halo_margin_px(taper, tolerance)`.
    pub fn with_distance(
        optics: &Optics,
        colour: Colour,
        z: f64,
        taper: f64,
        tolerance: f64,
        tile: FftSize,
    ) -> Result<Tiled, LongHopError> {
        let halo = spread_px_ceil(optics, colour, z)?.saturating_add(halo_margin_px(taper, tolerance)?);
        Tiled::with_halo(optics, colour, z, taper, tile, halo)
    }

    /// A hop with an explicit halo (pixels per side).
    pub fn with_halo(
        optics: &Optics,
        colour: Colour,
        z: f64,
        taper: f64,
        tile: FftSize,
        halo: usize,
    ) -> Result<Tiled, LongHopError> {
        let f = tile.points();
        let transfer = Transfer::new(f, f, optics.propagation(colour, z, taper))?;
        if halo >= f / 2 || transfer.band_limit_binds() {
            return Err(LongHopError::TileTooSmall { tile: f, halo });
        }
        Ok(Tiled {
            width: optics.width() as usize,
            height: optics.height() as usize,
            fft: tile,
            halo,
            block: f - 2 * halo,
            transfer,
        })
    }

    /// Halo per side, pixels.
    pub fn halo(&self) -> usize {
        self.halo
    }
    /// Tile (FFT) side, pixels.
    pub fn tile(&self) -> usize {
        self.fft.points()
    }
    /// The tile's FFT size.
    pub fn fft_size(&self) -> FftSize {
        self.fft
    }
    /// Output block side per tile, pixels: tile - 2 halo.
    pub fn block(&self) -> usize {
        self.block
    }
    /// Tiles across and down.
    pub fn tiles(&self) -> (usize, usize) {
        (self.width.div_ceil(self.block), self.height.div_ceil(self.block))
    }
    /// Samples of the tile buffer: tile x tile.
    pub fn tile_len(&self) -> usize {
        self.tile() * self.tile()
    }
    /// The transfer function on the tile grid (for [`Transfer::fill`] of a table shared by all tiles).
    pub fn transfer(&self) -> &Transfer {
        &self.transfer
    }

    /// Propagates `input` (`W * H`, row-major) into `output` with microfft; `work.grid` holds
    /// [`Tiled::tile_len`] samples, `work.column` [`Tiled::tile`] and a table the tile's transfer function.
    pub fn run(
        &self,
        input: &[Complex32],
        output: &mut [Complex32],
        mut work: HopWork<'_>,
    ) -> Result<(), LongHopError> {
        let fft = Fft2 { x: self.fft, y: self.fft };
        let (f, n) = (self.tile(), self.width * self.height);
        check_lengths([
            ("long-hop input", input.len(), n),
            ("long-hop output", output.len(), n),
            ("tile buffer", work.grid.len(), f * f),
        ])?;
        let (tx, ty) = self.tiles();
        for j in 0..ty {
            for i in 0..tx {
                self.one_tile(&fft, (i * self.block, j * self.block), input, output, &mut work)?;
            }
        }
        Ok(())
    }

    /// The output block at (`bx`, `by`) from its tile.
    fn one_tile(
        &self,
        fft: &Fft2<FftSize>,
        (bx, by): (usize, usize),
        input: &[Complex32],
        output: &mut [Complex32],
        work: &mut HopWork<'_>,
    ) -> Result<(), LongHopError> {
        let HopWork { grid: buf, column, table } = work;
        let table = *table;
        let (f, h, w) = (self.tile(), self.halo, self.width);
        // The tile's input square starts at (bx - halo, by - halo) in field coordinates (may be negative).
        let x0 = bx as isize - h as isize;
        let y0 = by as isize - h as isize;
        let (mut first_row, mut end_row) = (f, 0);
        buf.fill(Complex32::new(0.0, 0.0));
        for (r, row) in buf.chunks_exact_mut(f).enumerate() {
            let y = y0 + r as isize;
            if y < 0 || y >= self.height as isize {
                continue;
            }
            first_row = first_row.min(r);
            end_row = r + 1;
            let src = &input[y as usize * w..(y as usize + 1) * w];
            let xs = x0.max(0) as usize;
            let xe = ((x0 + f as isize).min(w as isize)).max(0) as usize;
            if xs < xe {
                let d = (xs as isize - x0) as usize;
                row[d..d + (xe - xs)].copy_from_slice(&src[xs..xe]);
            }
        }
        fft.transform(buf, first_row..end_row.max(first_row), column, false)?;
        self.transfer.apply(buf, table)?;
        let out_w = self.block.min(w - bx);
        let out_h = self.block.min(self.height - by);
        fft.transform(buf, h..h + out_h, column, true)?;
        for r in 0..out_h {
            let src = &buf[(h + r) * f + h..(h + r) * f + h + out_w];
            let dst = (by + r) * w + bx;
            output[dst..dst + out_w].copy_from_slice(src);
        }
        Ok(())
    }
}
