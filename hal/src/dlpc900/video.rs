//! Video-pattern mode (0x1A1B = 2): the controller shows the bit planes of each incoming 24-bit video
//! frame as 1-bit patterns, one LUT entry (0x1A34, set once over USB) per plane. So 24 phase frames travel
//! as one video frame at the display rate, where USB (about 64 kB/s) needs minutes per 24-plane image.
//!
//! A video frame is packed by the same function as an uploaded image: [`PlmImage`]'s rows of 24-plane pixel
//! words (frame `first + b` in plane b), at the board's whole mirror size (both controllers' halves side by
//! side). Only the last step differs: an upload writes [`super::planes::pixel_to_stream`] bytes, the video
//! port gets [`super::planes::pixel_to_video`] (R, G, B) bytes. `no_std`, no allocation.

use super::commands::{Leds, LutEntry};
use super::erle::Image24;
use super::planes::{PLANES, pixel_to_video};
use super::plm::{PlmConfig, PlmImage};
use crate::slm::{FrameTiming, PhaseSequence};

/// The LUT entry of phase frame `j` (0..24) of a video frame: 1 bit, bit position `j` of the incoming
/// frame, the LED of its colour, its exposure and dark time. The image index is "not applicable in video
/// pattern mode" (TI's guide) and sent as 0.
pub fn lut_entry(j: u8, t: FrameTiming, trigger_out_2: bool, wait_for_trigger: bool) -> LutEntry {
    let mut e = LutEntry::one_bit(j as u16, 0, j, Leds::for_colour(t.colour), t.exposure_us, t.dark_us);
    e.trigger_out_2 = trigger_out_2;
    e.wait_for_trigger = wait_for_trigger;
    e
}

/// Time one pass through `timings` takes, µs (what must fit one video frame period).
pub fn sequence_us(timings: impl IntoIterator<Item = FrameTiming>) -> u64 {
    timings.into_iter().map(|t| t.exposure_us as u64 + t.dark_us as u64).sum()
}

/// The video frame carrying frames `first .. first + count` (at most 24) of `seq`: the whole mirror image.
pub fn frame<S: PhaseSequence + ?Sized>(config: PlmConfig, seq: &S, first: usize, count: usize) -> PlmImage<'_, S> {
    PlmImage::whole(config, seq, first, count.min(PLANES))
}

/// Why a frame could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PackError {
    /// `row` holds fewer words than one image row.
    ScratchTooSmall,
    /// `out` is not exactly `stride × height` bytes, or `stride` is smaller than `bytes_per_pixel × width`.
    OutputSize,
}

/// Write `img` as rows of `stride` bytes into `out`, each pixel as `bytes_per_pixel` bytes made by `put`
/// from its pixel word: R, G, B bytes for a 24-bit frame ([`write_rgb`]), or the 32-bit words of a window
/// system. `row` is scratch for one row.
pub fn write_with<I: Image24 + ?Sized>(
    img: &I,
    row: &mut [u32],
    out: &mut [u8],
    stride: usize,
    bytes_per_pixel: usize,
    mut put: impl FnMut(u32, &mut [u8]),
) -> Result<(), PackError> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let row = row.get_mut(..w).ok_or(PackError::ScratchTooSmall)?;
    if stride < w * bytes_per_pixel || out.len() != stride * h {
        return Err(PackError::OutputSize);
    }
    for (y, line) in out.chunks_exact_mut(stride).enumerate() {
        img.row(y as u16, row);
        for (px, &word) in line.chunks_exact_mut(bytes_per_pixel).zip(row.iter()) {
            put(word, px);
        }
    }
    Ok(())
}

/// Write `img` as a packed 24-bit R, G, B frame (`3 × width × height` bytes, rows top first).
pub fn write_rgb<I: Image24 + ?Sized>(img: &I, row: &mut [u32], out: &mut [u8]) -> Result<(), PackError> {
    let stride = 3 * img.width() as usize;
    write_with(img, row, out, stride, 3, |w, px| px.copy_from_slice(&pixel_to_video(w)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dlpc900::erle::SliceImage;
    use crate::dlpc900::planes::video_to_pixel;
    use crate::slm::Colour;

    #[test]
    fn rgb_frame_is_the_pixel_words_in_video_order() {
        let px = [0x000001u32, 0x000100, 0x010000, 0xABCDEF];
        let img = SliceImage { width: 2, height: 2, pixels: &px };
        let mut out = [0u8; 12];
        write_rgb(&img, &mut [0u32; 2], &mut out).unwrap();
        assert_eq!(out, [0, 1, 0, 1, 0, 0, 0, 0, 1, 0xCD, 0xEF, 0xAB]);
        let back: std::vec::Vec<u32> = out.chunks(3).map(|c| video_to_pixel([c[0], c[1], c[2]])).collect();
        assert_eq!(back, px);
        assert_eq!(write_rgb(&img, &mut [0u32; 1], &mut out), Err(PackError::ScratchTooSmall));
        assert_eq!(write_rgb(&img, &mut [0u32; 2], &mut out[..11]), Err(PackError::OutputSize));
        // A padded 32-bit layout through the same function.
        let mut padded = [0u8; 2 * 12];
        write_with(&img, &mut [0u32; 2], &mut padded, 12, 4, |w, p| p.copy_from_slice(&w.to_le_bytes())).unwrap();
        assert_eq!(&padded[..8], &[1, 0, 0, 0, 0, 1, 0, 0]);
        assert_eq!(&padded[12..20], &[0, 0, 1, 0, 0xEF, 0xCD, 0xAB, 0]);
    }

    #[test]
    fn lut_entry_points_at_the_plane_of_the_incoming_frame() {
        let t = FrameTiming { colour: Colour::Blue, exposure_us: 694, dark_us: 0 };
        let e = lut_entry(17, t, true, false);
        assert_eq!((e.index, e.image_index, e.bit_position, e.bit_depth, e.leds), (17, 0, 17, 1, Leds::BLUE));
        // Bytes: index 17, 694 µs, blue 1-bit clear, no dark, trigger out 2, image 0, bit 17.
        assert_eq!(e.to_bytes(), [17, 0, 0xB6, 0x02, 0, 0x41, 0, 0, 0, 1, 0, 17 << 3]);
        assert_eq!(sequence_us([t; 24]), 24 * 694);
    }
}
