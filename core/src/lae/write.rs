//! Writing the LAE format into a caller's buffer: [`start`], one [`put_tile`] per tile (and with a gain
//! map one [`put_gain`] per plane), [`finish`].
//!
//! Quantisation: per tile and plane, `step = max |v - v0| / max_code` (v0 = 1 for scale, 0 for bias) and
//! `code = round((v - v0) / step)`, so the decoded value is within `step / 2` of the input (plus f32
//! rounding): `max|s - 1| / 254` for i8 and `/ 65534` for i16. Identity tiles (s = 1, b = 0) are exact.

use super::format::TILE_PREFIX_LEN;
use super::{LaeError, LaeHeader, MAX_GAIN, Storage, TRAILER_LEN, crc32};
use crate::error::LengthError;

/// Total bytes of a file with this header.
pub fn file_len(header: &LaeHeader) -> Result<usize, LaeError> {
    Ok(header.geometry()?.1)
}

fn check_len(header: &LaeHeader, buf: &[u8]) -> Result<(), LaeError> {
    let n = file_len(header)?;
    if buf.len() != n {
        return Err(LaeError::BufferLength(LengthError::exact("LAE file buffer", n, buf.len())));
    }
    Ok(())
}

/// Writes the header and zeroes the rest of `buf` (exactly [`file_len`] bytes): every tile starts as the
/// identity (steps 0, codes 0), and every gain-map node as 1.
pub fn start(header: &LaeHeader, buf: &mut [u8]) -> Result<(), LaeError> {
    check_len(header, buf)?;
    buf.fill(0);
    let n = header.header_len();
    buf[..n].copy_from_slice(&header.encode()[..n]);
    let (maps, end) = (header.gain_map_offset(0), buf.len() - TRAILER_LEN);
    for node in buf[maps..end].chunks_exact_mut(4) {
        node.copy_from_slice(&1.0f32.to_le_bytes());
    }
    Ok(())
}

/// Writes plane (layer, frame, colour)'s gain map: `columns * rows` nodes, row-major
/// ([`super::gain_node`] places them), each finite and in `[0, MAX_GAIN]`; stored as f32, exactly.
pub fn put_gain(
    header: &LaeHeader,
    buf: &mut [u8],
    (layer, frame, colour): (u32, u32, u32),
    gains: &[f32],
) -> Result<(), LaeError> {
    check_len(header, buf)?;
    let plane = header.plane_index(layer, frame, colour)?;
    let n = header.gain_map_len();
    if header.gain_map.is_none() {
        return Err(LaeError::Header("this header has no gain map (version 4)"));
    }
    if gains.len() != n {
        return Err(LaeError::BufferLength(LengthError::exact("LAE gain map", n, gains.len())));
    }
    if let Some(node) = gains.iter().position(|g| !(g.is_finite() && (0.0..=MAX_GAIN).contains(g))) {
        return Err(LaeError::Gain { plane, node });
    }
    let at = header.gain_map_offset(plane);
    for (out, g) in buf[at..at + 4 * n].chunks_exact_mut(4).zip(gains) {
        out.copy_from_slice(&g.to_le_bytes());
    }
    Ok(())
}

fn quantise(storage: Storage, values: &[f32], offset: f32, out: &mut [u8], width: usize, tile_width: usize) -> f32 {
    let max = values.iter().fold(0.0f32, |m, &v| m.max(libm::fabsf(v - offset)));
    let q = storage.max_code() as f32;
    let step = max / q;
    for (i, &v) in values.iter().enumerate() {
        let code = if step > 0.0 { libm::roundf((v - offset) / step).clamp(-q, q) as i32 } else { 0 };
        let at = (i / width) * tile_width + i % width;
        match storage {
            Storage::I8 => out[at] = code as i8 as u8,
            Storage::I16 => out[2 * at..2 * at + 2].copy_from_slice(&(code as i16).to_le_bytes()),
        }
    }
    step
}

/// Encodes one tile: `scale` and `bias` cover the tile's in-frame part ([`super::LaeTile::size`],
/// row-major). Returns the (scale, bias) steps; the quantisation error is at most half of each.
#[allow(clippy::too_many_arguments)]
pub fn put_tile(
    header: &LaeHeader,
    buf: &mut [u8],
    (layer, frame, colour): (u32, u32, u32),
    (tx, ty): (u32, u32),
    scale: &[f32],
    bias: &[f32],
) -> Result<(f32, f32), LaeError> {
    check_len(header, buf)?;
    let index = header.tile_index(layer, frame, colour, tx, ty)?;
    let (_, _, w, h) = header.tile_rect(tx, ty);
    let (w, h) = (w as usize, h as usize);
    for (what, got) in [("LAE tile scale", scale.len()), ("LAE tile bias", bias.len())] {
        if got != w * h {
            return Err(LaeError::BufferLength(LengthError::exact(what, w * h, got)));
        }
    }
    if scale.iter().chain(bias).any(|v| !v.is_finite()) {
        return Err(LaeError::NotFinite);
    }
    let record = header.tile_record_len();
    let at = header.header_len() + index * record;
    let rec = &mut buf[at..at + record];
    rec.fill(0);
    let plane = header.tile_samples() * header.storage.bytes();
    let tw = header.tile_width as usize;
    let (prefix, codes) = rec.split_at_mut(TILE_PREFIX_LEN);
    let (sc, bc) = codes.split_at_mut(plane);
    let s_step = quantise(header.storage, scale, 1.0, sc, w.max(1), tw);
    let b_step = quantise(header.storage, bias, 0.0, bc, w.max(1), tw);
    if !(s_step.is_finite() && b_step.is_finite()) {
        return Err(LaeError::NotFinite);
    }
    prefix[..4].copy_from_slice(&s_step.to_le_bytes());
    prefix[4..].copy_from_slice(&b_step.to_le_bytes());
    Ok((s_step, b_step))
}

/// Writes the CRC-32 trailer; returns the file length.
pub fn finish(header: &LaeHeader, buf: &mut [u8]) -> Result<usize, LaeError> {
    check_len(header, buf)?;
    let body = buf.len() - TRAILER_LEN;
    let crc = crc32(&buf[..body]);
    buf[body..].copy_from_slice(&crc.to_le_bytes());
    Ok(buf.len())
}
