//! The focal sweep as an animated PNG (APNG): the simulated focal planes far to near, looping, so a
//! viewer sees focus travel through the scene. Encoded with the `png` crate's APNG support; browsers
//! play it from disk like any PNG (a viewer without APNG shows the first frame).

use std::path::Path;

use crate::io::atomic;
use crate::io::image::{ImageError, read_png};

/// Why a focal sweep could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// No frames.
    #[error("an animation needs at least one frame")]
    Empty,
    /// A frame of another byte length than the size says.
    #[error("frame {index} has {got} bytes, expected {width} x {height} x 3 = {expected}")]
    FrameBytes {
        /// The frame.
        index: usize,
        /// Its bytes.
        got: usize,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// `width * height * 3`.
        expected: usize,
    },
    /// The PNG encoder refused.
    #[error(transparent)]
    Encode(#[from] png::EncodingError),
    /// A picture could not be read (the cause is the source).
    #[error("focal sweep frame {path}")]
    Frame {
        /// The picture.
        path: String,
        /// Why.
        #[source]
        error: ImageError,
    },
    /// A picture of another size than the first.
    #[error("{path}: {width} x {height} differs from the other frames")]
    Shape {
        /// The picture.
        path: String,
        /// Its width.
        width: usize,
        /// Its height.
        height: usize,
    },
    /// The animation could not be written (the cause is the source).
    #[error("writing {path}")]
    Write {
        /// The output file.
        path: String,
        /// Why.
        #[source]
        error: std::io::Error,
    },
}

/// Frames wider than this are halved (2 x 2 box average), so a full-size sweep stays a few MB.
pub const MAX_WIDTH: usize = 640;

/// Encodes 8-bit RGB frames (`width * height * 3` bytes each) as an endlessly looping APNG, each frame
/// shown `delay_ms` milliseconds.
pub fn encode_apng(frames: &[Vec<u8>], width: u32, height: u32, delay_ms: u16) -> Result<Vec<u8>, SweepError> {
    if frames.is_empty() {
        return Err(SweepError::Empty);
    }
    let n = width as usize * height as usize * 3;
    if let Some(index) = frames.iter().position(|f| f.len() != n) {
        return Err(SweepError::FrameBytes { index, got: frames[index].len(), width, height, expected: n });
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0)?;
        enc.set_frame_delay(delay_ms, 1000)?;
        let mut w = enc.write_header()?;
        for f in frames {
            w.write_image_data(f)?;
        }
        w.finish()?;
    }
    Ok(out)
}

/// RGB8 bytes of a PNG on disk, halved while wider than [`MAX_WIDTH`]; returns (bytes, width, height).
fn frame(path: &Path) -> Result<(Vec<u8>, usize, usize), ImageError> {
    let png = read_png(path)?;
    let (mut w, mut h) = png.rgba.shape();
    let mut px: Vec<[f32; 3]> = png.rgba.data().iter().map(|p| [p[0], p[1], p[2]]).collect();
    while w > MAX_WIDTH && h >= 2 {
        let (w2, h2) = (w / 2, h / 2);
        let mut half = vec![[0.0f32; 3]; w2 * h2];
        for y in 0..h2 {
            for x in 0..w2 {
                for c in 0..3 {
                    let s = px[2 * y * w + 2 * x][c]
                        + px[2 * y * w + 2 * x + 1][c]
                        + px[(2 * y + 1) * w + 2 * x][c]
                        + px[(2 * y + 1) * w + 2 * x + 1][c];
                    half[y * w2 + x][c] = s / 4.0;
                }
            }
        }
        (px, w, h) = (half, w2, h2);
    }
    let bytes = px.iter().flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).collect();
    Ok((bytes, w, h))
}

/// Writes `out` (an APNG) from the PNGs `pictures` in order (they share one size), `delay_ms` per frame.
pub fn write_sweep(pictures: &[&Path], out: &Path, delay_ms: u16) -> Result<(), SweepError> {
    let mut frames = Vec::with_capacity(pictures.len());
    let mut shape = None;
    for p in pictures {
        let path = || p.display().to_string();
        let (bytes, w, h) = frame(p).map_err(|error| SweepError::Frame { path: path(), error })?;
        if shape.is_some_and(|s| s != (w, h)) {
            return Err(SweepError::Shape { path: path(), width: w, height: h });
        }
        shape = Some((w, h));
        frames.push(bytes);
    }
    let (w, h) = shape.unwrap_or((1, 1));
    let bytes = encode_apng(&frames, w as u32, h as u32, delay_ms)?;
    atomic::write_file(out, &bytes).map_err(|error| SweepError::Write { path: out.display().to_string(), error })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three 4 x 3 frames go in; the decoder reports an animation of three frames, looping forever, and
    /// gives back each frame's pixels exactly.
    #[test]
    fn frames_round_trip_through_a_decoder() {
        let frames: Vec<Vec<u8>> =
            (0..3u8).map(|k| (0..36u8).map(|i| i.wrapping_mul(7).wrapping_add(k * 50)).collect()).collect();
        let bytes = encode_apng(&frames, 4, 3, 120).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes)).read_info().unwrap();
        let actl = reader.info().animation_control().copied().unwrap();
        assert_eq!((actl.num_frames, actl.num_plays), (3, 0));
        for f in &frames {
            let mut buf = vec![0u8; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            assert_eq!(&buf[..info.buffer_size()], &f[..]);
        }
        assert!(encode_apng(&[vec![0u8; 5]], 4, 3, 100).is_err());
        assert!(encode_apng(&[], 4, 3, 100).is_err());
    }
}
