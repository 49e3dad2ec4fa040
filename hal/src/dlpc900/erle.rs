//! Enhanced run-length encoding (DLPC900 compression 2; TI DLPC900 Programmer's Guide §2.4.3.2).
//!
//! Control bytes, as documented:
//! * `n` (n > 0), pixel: repeat the pixel n times;
//! * `00 n` (n > 1), n pixels: n uncompressed pixels;
//! * `00 01 n`: copy n pixels from the same positions in the previous line;
//! * `00 01 00`: end of image; `00 00`: end of line (we never emit it).
//!
//! Counts below 128 take one byte, larger ones two: `(n & 0x7F) | 0x80, n >> 7` (at most 32767).
//! Lines follow each other with no alignment; images are stored top row first.
//!
//! The encoder never allocates: it reads rows through [`Image24::row`] into caller scratch (two
//! rows) and hands bytes to a sink closure, so it can count first and send second.

use super::planes::{pixel_to_stream, stream_to_pixel};

/// Largest count the two-byte form can hold.
pub const MAX_COUNT: usize = 0x7FFF;

/// A 24-bit image, produced row by row.
pub trait Image24 {
    /// Pixels per row.
    fn width(&self) -> u16;
    /// Rows.
    fn height(&self) -> u16;
    /// Write row `y` (`out.len() == width`) as pixel words (low 24 bits).
    fn row(&self, y: u16, out: &mut [u32]);
}

/// Why encoding stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError<E> {
    /// The scratch buffer holds fewer than 2 × width words.
    ScratchTooSmall,
    /// The sink failed.
    Sink(E),
}

/// Why a stream could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The stream ended before the end-of-image code.
    Truncated,
    /// A run would write past the last pixel.
    Overflow,
    /// A copy from the previous line in the first line.
    CopyOnFirstLine,
    /// The end-of-image code came before every pixel was written.
    Incomplete,
    /// The output buffer is smaller than width × height.
    OutputTooSmall,
}

fn count_bytes(n: usize) -> ([u8; 2], usize) {
    if n < 128 { ([n as u8, 0], 1) } else { ([((n & 0x7F) | 0x80) as u8, (n >> 7) as u8], 2) }
}

struct Out<F> {
    sink: F,
    bytes: u32,
}

impl<F, E> Out<F>
where
    F: FnMut(&[u8]) -> Result<(), E>,
{
    fn put(&mut self, b: &[u8]) -> Result<(), EncodeError<E>> {
        self.bytes = self.bytes.saturating_add(b.len() as u32);
        (self.sink)(b).map_err(EncodeError::Sink)
    }
    fn count(&mut self, n: usize) -> Result<(), EncodeError<E>> {
        let (b, len) = count_bytes(n);
        self.put(&b[..len])
    }
    fn repeat(&mut self, n: usize, px: u32) -> Result<(), EncodeError<E>> {
        self.count(n)?;
        self.put(&pixel_to_stream(px))
    }
    fn copy(&mut self, n: usize) -> Result<(), EncodeError<E>> {
        self.put(&[0, 1])?;
        self.count(n)
    }
    fn raw(&mut self, px: &[u32]) -> Result<(), EncodeError<E>> {
        if px.len() == 1 {
            return self.repeat(1, px[0]);
        }
        self.put(&[0])?;
        self.count(px.len())?;
        for &p in px {
            self.put(&pixel_to_stream(p))?;
        }
        Ok(())
    }
}

fn run_len(row: &[u32], x: usize) -> usize {
    let p = row[x];
    row[x..].iter().take(MAX_COUNT).take_while(|&&q| q == p).count()
}

fn copy_len(row: &[u32], prev: Option<&[u32]>, x: usize) -> usize {
    match prev {
        Some(prev) => row[x..].iter().zip(&prev[x..]).take(MAX_COUNT).take_while(|(a, b)| a == b).count(),
        None => 0,
    }
}

/// Copies shorter than this are not worth a 3-byte code.
const MIN_COPY: usize = 2;

/// Encode `img` and give the bytes to `sink`; returns the number of bytes (end code included).
/// `scratch` must hold at least 2 × width words.
pub fn encode<I, F, E>(img: &I, scratch: &mut [u32], sink: F) -> Result<u32, EncodeError<E>>
where
    I: Image24 + ?Sized,
    F: FnMut(&[u8]) -> Result<(), E>,
{
    let w = img.width() as usize;
    if scratch.len() < 2 * w {
        return Err(EncodeError::ScratchTooSmall);
    }
    let (mut cur, mut prev) = scratch[..2 * w].split_at_mut(w);
    let mut out = Out { sink, bytes: 0 };
    for y in 0..img.height() {
        img.row(y, cur);
        let p = if y > 0 { Some(&*prev) } else { None };
        let mut x = 0;
        let mut raw_start = 0;
        while x < w {
            let c = copy_len(cur, p, x);
            let r = run_len(cur, x);
            if c >= MIN_COPY.max(r) || r >= 2 {
                if raw_start < x {
                    for chunk in cur[raw_start..x].chunks(MAX_COUNT) {
                        out.raw(chunk)?;
                    }
                }
                if c >= MIN_COPY && c >= r {
                    out.copy(c)?;
                    x += c;
                } else {
                    out.repeat(r, cur[x])?;
                    x += r;
                }
                raw_start = x;
            } else {
                x += 1;
            }
        }
        if raw_start < w {
            for chunk in cur[raw_start..w].chunks(MAX_COUNT) {
                out.raw(chunk)?;
            }
        }
        core::mem::swap(&mut cur, &mut prev);
    }
    out.put(&[0, 1, 0])?;
    Ok(out.bytes)
}

/// Bytes `encode` would produce.
pub fn encoded_len<I: Image24 + ?Sized>(
    img: &I,
    scratch: &mut [u32],
) -> Result<u32, EncodeError<core::convert::Infallible>> {
    encode(img, scratch, |_| Ok(()))
}

struct Reader<'a> {
    s: &'a [u8],
    i: usize,
}

impl Reader<'_> {
    fn byte(&mut self) -> Result<u8, DecodeError> {
        let b = *self.s.get(self.i).ok_or(DecodeError::Truncated)?;
        self.i += 1;
        Ok(b)
    }
    fn count_from(&mut self, first: u8) -> Result<usize, DecodeError> {
        if first < 0x80 {
            Ok(first as usize)
        } else {
            let hi = self.byte()? as usize;
            Ok((first as usize & 0x7F) | (hi << 7))
        }
    }
    fn pixel(&mut self) -> Result<u32, DecodeError> {
        Ok(stream_to_pixel([self.byte()?, self.byte()?, self.byte()?]))
    }
}

/// Decode `stream` into `out` (row-major, `width × height` words). Returns the bytes consumed
/// (up to and including the end-of-image code). Untrusted input: every error is reported.
pub fn decode(stream: &[u8], width: u16, height: u16, out: &mut [u32]) -> Result<usize, DecodeError> {
    let w = width as usize;
    let total = w * height as usize;
    let out = out.get_mut(..total).ok_or(DecodeError::OutputTooSmall)?;
    out.fill(0);
    let mut r = Reader { s: stream, i: 0 };
    let mut pos = 0usize;
    loop {
        let c1 = r.byte()?;
        if c1 != 0 {
            let n = r.count_from(c1)?;
            let px = r.pixel()?;
            let dst = out.get_mut(pos..pos + n).ok_or(DecodeError::Overflow)?;
            dst.fill(px);
            pos += n;
            continue;
        }
        let c2 = r.byte()?;
        match c2 {
            0 => {
                // End of line: a no-op at a line start, otherwise skip to the next line.
                if w > 0 && !pos.is_multiple_of(w) {
                    pos += w - pos % w;
                }
            }
            1 => {
                let c3 = r.byte()?;
                let n = r.count_from(c3)?;
                if n == 0 {
                    return if pos == total { Ok(r.i) } else { Err(DecodeError::Incomplete) };
                }
                if pos < w {
                    return Err(DecodeError::CopyOnFirstLine);
                }
                if pos + n > total {
                    return Err(DecodeError::Overflow);
                }
                out.copy_within(pos - w..pos - w + n, pos);
                pos += n;
            }
            _ => {
                let n = r.count_from(c2)?;
                if pos + n > total {
                    return Err(DecodeError::Overflow);
                }
                for slot in &mut out[pos..pos + n] {
                    *slot = r.pixel()?;
                }
                pos += n;
            }
        }
    }
}

/// An image held in a slice (row-major), for tests and the host.
#[derive(Clone, Copy, Debug)]
pub struct SliceImage<'a> {
    /// Pixels per row.
    pub width: u16,
    /// Rows.
    pub height: u16,
    /// `width × height` pixel words.
    pub pixels: &'a [u32],
}

impl Image24 for SliceImage<'_> {
    fn width(&self) -> u16 {
        self.width
    }
    fn height(&self) -> u16 {
        self.height
    }
    fn row(&self, y: u16, out: &mut [u32]) {
        let w = self.width as usize;
        let start = y as usize * w;
        match self.pixels.get(start..start + w) {
            Some(src) => out.copy_from_slice(src),
            None => out.fill(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn enc(width: u16, height: u16, px: &[u32]) -> Vec<u8> {
        let img = SliceImage { width, height, pixels: px };
        let mut scratch = std::vec![0u32; 2 * width as usize];
        let mut bytes = Vec::new();
        let n = encode::<_, _, ()>(&img, &mut scratch, |b| {
            bytes.extend_from_slice(b);
            Ok(())
        })
        .unwrap();
        assert_eq!(n as usize, bytes.len());
        assert_eq!(encoded_len(&img, &mut scratch).unwrap(), n);
        bytes
    }

    fn round_trip(width: u16, height: u16, px: &[u32]) {
        let bytes = enc(width, height, px);
        let mut out = std::vec![0u32; px.len()];
        let used = decode(&bytes, width, height, &mut out).unwrap();
        assert_eq!(used, bytes.len());
        assert_eq!(out, px);
    }

    /// Hand-checked codes: repeat, raw, copy, two-byte counts, end of image.
    #[test]
    fn known_codes() {
        // Row 0: 3 × A then B C (raw); row 1 = row 0 (copy 5).
        let (a, b, c) = (0x010203, 0x0A0B0C, 0x112233);
        let bytes = enc(5, 2, &[a, a, a, b, c, a, a, a, b, c]);
        assert_eq!(bytes, [3, 1, 2, 3, 0, 2, 0x0A, 0x0B, 0x0C, 0x11, 0x22, 0x33, 0, 1, 5, 0, 1, 0]);
        // A run of 200: count 200 = C8 01; one pixel is `01 p`.
        let mut px = std::vec![7u32; 200];
        px.push(9);
        let bytes = enc(201, 1, &px);
        assert_eq!(bytes, [0xC8, 0x01, 0, 0, 7, 1, 0, 0, 9, 0, 1, 0]);
        assert_eq!(count_bytes(128), ([0x80, 0x01], 2));
        assert_eq!(count_bytes(32767), ([0xFF, 0xFF], 2));
    }

    #[test]
    fn decode_rejects_bad_streams() {
        let mut out = [0u32; 4];
        assert_eq!(decode(&[], 2, 2, &mut out), Err(DecodeError::Truncated));
        assert_eq!(decode(&[5, 0, 0, 0], 2, 2, &mut out), Err(DecodeError::Overflow));
        assert_eq!(decode(&[0, 1, 2], 2, 2, &mut out), Err(DecodeError::CopyOnFirstLine));
        assert_eq!(decode(&[0, 1, 0], 2, 2, &mut out), Err(DecodeError::Incomplete));
        assert_eq!(decode(&[0, 1, 0], 2, 3, &mut out), Err(DecodeError::OutputTooSmall));
        assert_eq!(decode(&[0, 9, 1, 2, 3], 2, 2, &mut out), Err(DecodeError::Overflow));
        assert_eq!(decode(&[4, 1, 2, 3, 0, 1, 0, 7], 2, 2, &mut out), Ok(7));
        // End of line in the middle of a line skips to the next line.
        assert_eq!(decode(&[1, 0, 0, 9, 0, 0, 2, 0, 0, 8, 0, 1, 0], 2, 2, &mut out), Ok(13));
        assert_eq!(out, [9, 0, 8, 8]);
    }

    #[test]
    fn structured_images_round_trip() {
        for &w in &[1u16, 1280, 1358, 1920, 2560] {
            let h = 6u16;
            let n = w as usize * h as usize;
            round_trip(w, h, &std::vec![0; n]);
            round_trip(w, h, &std::vec![0xFF_FFFF; n]);
            let checker: Vec<u32> = (0..n)
                .map(|i| if (i % w as usize + i / w as usize).is_multiple_of(2) { 0xFF_FFFF } else { 0 })
                .collect();
            round_trip(w, h, &checker);
            let stripes: Vec<u32> = (0..n).map(|i| ((i % w as usize) / 130) as u32).collect();
            round_trip(w, h, &stripes);
        }
        // A run longer than the largest count.
        round_trip(40000, 1, &std::vec![3; 40000]);
        let noisy: Vec<u32> = (0..40000u32).map(|i| i.wrapping_mul(2654435761) >> 8).collect();
        round_trip(40000, 1, &noisy);
    }

    fn image() -> impl Strategy<Value = (u16, u16, Vec<u32>)> {
        (prop_oneof![1u16..40, Just(1280u16), Just(1358), Just(1920), Just(2560)], 1u16..5).prop_flat_map(|(w, h)| {
            let n = w as usize * h as usize;
            // A small palette makes runs and repeated rows likely; some rows are copies.
            (Just(w), Just(h), proptest::collection::vec(prop_oneof![0u32..3, 0u32..0x100_0000], n), any::<u64>())
                .prop_map(|(w, h, mut px, seed)| {
                    let w_ = w as usize;
                    for y in 1..h as usize {
                        if (seed >> (y % 64)) & 1 == 1 {
                            px.copy_within((y - 1) * w_..y * w_, y * w_);
                        }
                    }
                    if seed % 5 == 0 {
                        let run = (seed as usize >> 8) % (w_ + 1);
                        px[..run].fill(1);
                    }
                    (w, h, px)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn prop_round_trip((w, h, px) in image()) {
            round_trip(w, h, &px);
        }

        #[test]
        fn prop_decode_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..200), w in 0u16..20, h in 0u16..20) {
            let mut out = std::vec![0u32; w as usize * h as usize];
            let _ = decode(&bytes, w, h, &mut out);
        }
    }
}
