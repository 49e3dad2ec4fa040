//! Uncompressed images (header compression 0): every pixel as its three stream bytes
//! ([`pixel_to_stream`]), rows top first, no row padding and no end code, so an image is exactly
//! `3 × width × height` bytes after its header. TI's tools fall back to this form when compression
//! does not pay; that the firmware takes unpadded rows (1358 × 3 = 4074 bytes is not a multiple of 4)
//! is our reading of TI's splash format, UNVERIFIED on hardware.

use super::erle::{EncodeError, Image24};
use super::planes::{pixel_to_stream, stream_to_pixel};

/// Bytes of an uncompressed `width × height` image (`None` past u32).
pub fn len(width: u16, height: u16) -> Option<u32> {
    (width as u32).checked_mul(height as u32)?.checked_mul(3)
}

/// Give the uncompressed bytes of `img` to `sink`, a row at a time; `scratch` holds at least one row.
/// Returns the number of bytes.
pub fn encode<I, F, E>(img: &I, scratch: &mut [u32], mut sink: F) -> Result<u32, EncodeError<E>>
where
    I: Image24 + ?Sized,
    F: FnMut(&[u8]) -> Result<(), E>,
{
    let w = img.width() as usize;
    let row = scratch.get_mut(..w).ok_or(EncodeError::ScratchTooSmall)?;
    let mut bytes = 0u32;
    for y in 0..img.height() {
        img.row(y, row);
        for &p in row.iter() {
            sink(&pixel_to_stream(p)).map_err(EncodeError::Sink)?;
            bytes = bytes.saturating_add(3);
        }
    }
    Ok(bytes)
}

/// Why an uncompressed stream was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RawError {
    /// Not exactly `3 × width × height` bytes.
    Length,
    /// The output buffer is smaller than `width × height`.
    OutputTooSmall,
}

/// Decode `stream` into `out` (row-major, `width × height` words). Untrusted input.
pub fn decode(stream: &[u8], width: u16, height: u16, out: &mut [u32]) -> Result<(), RawError> {
    let n = width as usize * height as usize;
    if Some(stream.len() as u64) != len(width, height).map(u64::from) {
        return Err(RawError::Length);
    }
    let out = out.get_mut(..n).ok_or(RawError::OutputTooSmall)?;
    for (o, b) in out.iter_mut().zip(stream.chunks_exact(3)) {
        *o = stream_to_pixel([b[0], b[1], b[2]]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dlpc900::erle::SliceImage;
    use std::vec::Vec;

    #[test]
    fn bytes_are_the_pixels_in_stream_order_and_decode_back() {
        let px = [0x0A0B0Cu32, 0x000001, 0xFF0000, 0x123456, 0x00FF00, 0xABCDEF];
        let img = SliceImage { width: 3, height: 2, pixels: &px };
        let mut out = Vec::new();
        let n = encode(&img, &mut [0u32; 3], |b: &[u8]| {
            out.extend_from_slice(b);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!(n, 18);
        assert_eq!(out, [0x0A, 0x0B, 0x0C, 0, 0, 1, 0xFF, 0, 0, 0x12, 0x34, 0x56, 0, 0xFF, 0, 0xAB, 0xCD, 0xEF]);
        let mut back = [0u32; 6];
        decode(&out, 3, 2, &mut back).unwrap();
        assert_eq!(back, px);
        assert_eq!(decode(&out[..17], 3, 2, &mut back), Err(RawError::Length));
        assert_eq!(decode(&out, 3, 2, &mut [0u32; 5]), Err(RawError::OutputTooSmall));
        assert_eq!(encode(&img, &mut [0u32; 2], |_: &[u8]| Ok::<(), ()>(())), Err(EncodeError::ScratchTooSmall));
        assert_eq!(len(2716, 1600), Some(13_036_800));
        assert_eq!(len(u16::MAX, u16::MAX), None);
    }
}
