//! The validating, zero-copy reader.

use super::format::{MAX_GAIN, TILE_PREFIX_LEN};
use super::{LaeError, LaeHeader, Storage, TRAILER_LEN, crc32, gain_node};
use crate::error::LengthError;

/// The largest quantisation step a tile may store: codes reach 32768, so scales and biases stay below
/// 3.3e10, far beyond any useful encoder and far inside the f32 range.
pub const MAX_STEP: f32 = 1.0e6;

/// A validated LAE file borrowed from a byte slice: header, length, checksum and every tile's steps are
/// checked once in [`LaeFile::parse`]; tiles are then decoded on access, without copying.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaeFile<'a> {
    header: LaeHeader,
    data: &'a [u8],
}

/// One tile of one (layer, frame, colour) plane: scale and bias codes with their steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaeTile<'a> {
    storage: Storage,
    tile_width: usize,
    origin: (u32, u32),
    size: (u32, u32),
    scale_step: f32,
    bias_step: f32,
    scale: &'a [u8],
    bias: &'a [u8],
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    let mut v = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        v.copy_from_slice(s);
    }
    f32::from_le_bytes(v)
}

impl<'a> LaeFile<'a> {
    /// Validates `data` as a complete LAE file.
    pub fn parse(data: &'a [u8]) -> Result<LaeFile<'a>, LaeError> {
        let header = LaeHeader::decode(data)?;
        let (tiles, total) = header.geometry()?;
        if data.len() < total {
            return Err(LaeError::Truncated { got: data.len(), expected: total });
        }
        if data.len() > total {
            return Err(LaeError::TrailingBytes { got: data.len(), expected: total });
        }
        let body = total - TRAILER_LEN;
        let stored = u32::from_le_bytes([data[body], data[body + 1], data[body + 2], data[body + 3]]);
        let computed = crc32(&data[..body]);
        if stored != computed {
            return Err(LaeError::Checksum { stored, computed });
        }
        let record = header.tile_record_len();
        for tile in 0..tiles {
            let at = header.header_len() + tile * record;
            for step in [f32_at(data, at), f32_at(data, at + 4)] {
                // Bounded so that `1 + code * step` and `s * A + b` stay finite for any stored code
                // (found by fuzzing: steps near f32::MAX gave infinite scales and NaN outputs).
                if !(step.is_finite() && (0.0..=MAX_STEP).contains(&step)) {
                    return Err(LaeError::Step { tile });
                }
            }
        }
        let planes = header.layers as usize * header.frames as usize * header.colours as usize;
        let per_plane = header.gain_map_len();
        let maps = header.gain_map_offset(0);
        for node in 0..planes * per_plane {
            // Bounded like the steps, so that `g * s * A + g * b` stays finite.
            let g = f32_at(data, maps + 4 * node);
            if !(g.is_finite() && (0.0..=MAX_GAIN).contains(&g)) {
                return Err(LaeError::Gain { plane: node / per_plane, node: node % per_plane });
            }
        }
        Ok(LaeFile { header, data })
    }

    /// The header.
    pub fn header(&self) -> &LaeHeader {
        &self.header
    }

    /// Tile (tx, ty) of (layer, frame, colour index).
    pub fn tile(&self, layer: u32, frame: u32, colour: u32, tx: u32, ty: u32) -> Result<LaeTile<'a>, LaeError> {
        let h = &self.header;
        let index = h.tile_index(layer, frame, colour, tx, ty)?;
        let record = h.tile_record_len();
        let at = self.header.header_len() + index * record;
        let plane = h.tile_samples() * h.storage.bytes();
        let codes = self.data.get(at + TILE_PREFIX_LEN..at + record).ok_or(LaeError::OutOfRange)?;
        let (x0, y0, w, th) = h.tile_rect(tx, ty);
        Ok(LaeTile {
            storage: h.storage,
            tile_width: h.tile_width as usize,
            origin: (x0, y0),
            size: (w, th),
            scale_step: f32_at(self.data, at),
            bias_step: f32_at(self.data, at + 4),
            scale: &codes[..plane],
            bias: &codes[plane..],
        })
    }

    /// The gain of node (column `i`, row `j`) of plane (layer, frame, colour index)'s edge gain map
    /// (version 4); 1 for a file without a map.
    pub fn gain(&self, (layer, frame, colour): (u32, u32, u32), (i, j): (u32, u32)) -> Result<f32, LaeError> {
        let plane = self.header.plane_index(layer, frame, colour)?;
        match self.header.gain_map {
            None => Ok(1.0),
            Some((columns, rows)) if i < columns && j < rows => Ok(self.gain_at(plane, columns, i, j)),
            Some(_) => Err(LaeError::OutOfRange),
        }
    }

    fn gain_at(&self, plane: usize, columns: u32, i: u32, j: u32) -> f32 {
        let at = self.header.gain_map_offset(plane) + 4 * (j as usize * columns as usize + i as usize);
        f32_at(self.data, at)
    }

    /// Row `y` of the scale and bias of plane (layer, frame, colour index) over the whole frame, into
    /// `scale` and `bias` (each the frame's width long): what a row source hands the pipeline. With a
    /// phase period (version 3) the period cell's row `y mod P_y` is decoded once into the first `P_x`
    /// samples and copied along the row, so the row costs one division and no per-pixel index arithmetic.
    /// With a gain map (version 4) both are then multiplied by the map's bilinear gain at `(x, y)`,
    /// stepped along the row with one multiply-add per pixel and no division.
    pub fn row(
        &self,
        (layer, frame, colour): (u32, u32, u32),
        y: u32,
        scale: &mut [f32],
        bias: &mut [f32],
    ) -> Result<(), LaeError> {
        let h = &self.header;
        let w = h.width as usize;
        for (what, got) in [("LAE scale row", scale.len()), ("LAE bias row", bias.len())] {
            if got != w {
                return Err(LaeError::BufferLength(LengthError::exact(what, w, got)));
            }
        }
        if y >= h.height {
            return Err(LaeError::OutOfRange);
        }
        let (cw, ch) = h.cell();
        let cy = y % ch;
        let (ty, ly) = (cy / h.tile_height, cy % h.tile_height);
        for tx in 0..h.tiles_across() {
            let tile = self.tile(layer, frame, colour, tx, ty)?;
            let x0 = tile.origin().0 as usize;
            let n = tile.size().0 as usize;
            for (x, (s, b)) in scale[x0..x0 + n].iter_mut().zip(&mut bias[x0..x0 + n]).enumerate() {
                (*s, *b) = (tile.scale(x as u32, ly), tile.bias(x as u32, ly));
            }
        }
        let cw = cw as usize;
        for start in (cw..w).step_by(cw.max(1)) {
            let n = cw.min(w - start);
            scale.copy_within(..n, start);
            bias.copy_within(..n, start);
        }
        if let Some((columns, rows)) = h.gain_map {
            let plane = h.plane_index(layer, frame, colour)?;
            let (j, ry, dy) = gain_node(y, h.height, rows);
            let ty = ry as f32 / dy as f32;
            // The map's row at y, node by node (two nodes live at a time: no buffer).
            let node = |i: u32| {
                let (a, b) = (self.gain_at(plane, columns, i, j), self.gain_at(plane, columns, i, j + 1));
                a + (b - a) * ty
            };
            // Interval i holds the pixels from ceil(i den / (columns - 1)) (one division per interval);
            // pixel x lies rem / den of the way from node i to i + 1, rem growing by columns - 1 per pixel
            // and at most den = W - 1 < 2^24 (MAX_MAP_SIDE), so every count below is exact in f32.
            let (den, step) = (w as u64 - 1, u64::from(columns - 1));
            let inv = 1.0 / den as f32;
            let (mut x, mut g1) = (0usize, node(0));
            for i in 0..columns - 1 {
                let end = if i + 2 == columns { w } else { ((u64::from(i) + 1) * den).div_ceil(step) as usize };
                let g0 = g1;
                g1 = node(i + 1);
                let slope = (g1 - g0) * inv;
                // g = g0 + slope (rem0 + k step) at the interval's k-th pixel, as base + k d: an i32
                // counter (exact in f32) and a multiply-add per pixel, which vectorises.
                let rem0 = (x as u64 * step - u64::from(i) * den) as f32;
                let (base, d) = (g0 + slope * rem0, slope * step as f32);
                for ((s, b), k) in scale[x..end].iter_mut().zip(&mut bias[x..end]).zip(0i32..) {
                    let g = base + d * k as f32;
                    (*s, *b) = (*s * g, *b * g);
                }
                x = end;
            }
        }
        Ok(())
    }
}

impl LaeTile<'_> {
    /// Frame coordinates of the tile's first pixel.
    pub fn origin(&self) -> (u32, u32) {
        self.origin
    }
    /// Width and height of the tile's part inside the frame (edge tiles are smaller).
    pub fn size(&self) -> (u32, u32) {
        self.size
    }
    /// The (scale step, bias step) of this tile.
    pub fn steps(&self) -> (f32, f32) {
        (self.scale_step, self.bias_step)
    }

    fn code(&self, plane: &[u8], x: u32, y: u32) -> f32 {
        let i = y as usize * self.tile_width + x as usize;
        match self.storage {
            Storage::I8 => plane.get(i).map_or(0.0, |&b| b as i8 as f32),
            Storage::I16 => plane.get(2 * i..2 * i + 2).map_or(0.0, |b| i16::from_le_bytes([b[0], b[1]]) as f32),
        }
    }

    /// Scale s at tile-local (x, y): `1 + code * scale_step`; 1 outside the tile.
    pub fn scale(&self, x: u32, y: u32) -> f32 {
        if x >= self.size.0 || y >= self.size.1 {
            return 1.0;
        }
        1.0 + self.code(self.scale, x, y) * self.scale_step
    }

    /// Bias b at tile-local (x, y): `code * bias_step`; 0 outside the tile.
    pub fn bias(&self, x: u32, y: u32) -> f32 {
        if x >= self.size.0 || y >= self.size.1 {
            return 0.0;
        }
        self.code(self.bias, x, y) * self.bias_step
    }

    /// `out = s * amplitude + b` over the tile's in-frame part (`size().0 * size().1` samples, row-major).
    pub fn apply(&self, amplitude: &[f32], out: &mut [f32]) -> Result<(), LaeError> {
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let n = w * h;
        for (what, got) in [("tile amplitude", amplitude.len()), ("tile output", out.len())] {
            if got != n {
                return Err(LaeError::BufferLength(LengthError::exact(what, n, got)));
            }
        }
        for (i, (o, &a)) in out.iter_mut().zip(amplitude).enumerate() {
            let (x, y) = ((i % w.max(1)) as u32, (i / w.max(1)) as u32);
            *o = self.scale(x, y) * a + self.bias(x, y);
        }
        Ok(())
    }
}
