//! 24 one-bit planes in one 24-bit image, and the byte order of a pixel in the image stream.
//!
//! A LUT entry (image k, bit position b) shows plane b of image k, and 1-bit pattern j sits at
//! k = j / 24, b = j % 24. Plane b is bit b of the pixel word `W`; in the stream a pixel is the
//! three bytes `[W >> 16, W >> 8, W]` (planes 16-23, 8-15, 0-7). Three hardware-tested community
//! drivers and a trace of TI's GUI code agree on that order (docs/HAL.md); it is UNVERIFIED by
//! us on hardware, so it lives here and nowhere else.

/// Planes per 24-bit image.
pub const PLANES: usize = 24;

/// The three stream bytes of pixel word `w` (only the low 24 bits are used).
#[inline]
pub fn pixel_to_stream(w: u32) -> [u8; 3] {
    [(w >> 16) as u8, (w >> 8) as u8, w as u8]
}

/// The pixel word of three stream bytes.
#[inline]
pub fn stream_to_pixel(b: [u8; 3]) -> u32 {
    ((b[0] as u32) << 16) | ((b[1] as u32) << 8) | b[2] as u32
}

/// The (red, green, blue) bytes of pixel word `w` on the video port in video-pattern mode: green carries
/// planes 0-7, red planes 8-15, blue planes 16-23 (TI's LightCrafter 6500 SDK names the bit planes that
/// way; the PLM labs' video LUTs agree). Which physical channel arrives where also depends on the
/// controller's port and channel-swap settings: UNVERIFIED on hardware, and kept here only.
#[inline]
pub fn pixel_to_video(w: u32) -> [u8; 3] {
    [(w >> 8) as u8, w as u8, (w >> 16) as u8]
}

/// The pixel word of (red, green, blue) video bytes (the inverse of [`pixel_to_video`]).
#[inline]
pub fn video_to_pixel(rgb: [u8; 3]) -> u32 {
    ((rgb[2] as u32) << 16) | ((rgb[0] as u32) << 8) | rgb[1] as u32
}

/// Set plane `plane` (0..24) of `w` to `bit`.
#[inline]
pub fn with_plane(w: u32, plane: usize, bit: bool) -> u32 {
    (w & !(1 << plane)) | ((bit as u32) << plane)
}

/// Plane `plane` of `w`.
#[inline]
pub fn plane(w: u32, plane: usize) -> bool {
    (w >> plane) & 1 != 0
}

/// Where 1-bit pattern `j` lives: (image index, bit position).
pub fn pattern_location(j: usize) -> (usize, u8) {
    (j / PLANES, (j % PLANES) as u8)
}

/// Pack up to 24 bits (`bits[i]` is plane i) into a pixel word.
pub fn pack(bits: &[bool]) -> u32 {
    bits.iter().take(PLANES).enumerate().fold(0, |w, (i, &b)| w | ((b as u32) << i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_order_puts_planes_0_to_7_last() {
        assert_eq!(pixel_to_stream(1), [0, 0, 1]);
        assert_eq!(pixel_to_stream(1 << 8), [0, 1, 0]);
        assert_eq!(pixel_to_stream(1 << 16), [1, 0, 0]);
        assert_eq!(stream_to_pixel([0xAB, 0xCD, 0xEF]), 0xABCDEF);
        assert_eq!(pattern_location(0), (0, 0));
        assert_eq!(pattern_location(47), (1, 23));
        // Video port: plane 0 in green bit 0, plane 8 in red bit 0, plane 16 in blue bit 0.
        assert_eq!(pixel_to_video(1), [0, 1, 0]);
        assert_eq!(pixel_to_video(1 << 8), [1, 0, 0]);
        assert_eq!(pixel_to_video(1 << 16), [0, 0, 1]);
        assert_eq!(pixel_to_video(0xABCDEF), [0xCD, 0xEF, 0xAB]);
        assert_eq!(video_to_pixel([0xCD, 0xEF, 0xAB]), 0xABCDEF);
    }

    #[test]
    fn pack_then_split_is_identity() {
        for seed in 0u32..200 {
            let w = seed.wrapping_mul(2654435761) & 0xFF_FFFF;
            let bits: [bool; 24] = core::array::from_fn(|i| plane(w, i));
            assert_eq!(pack(&bits), w);
            assert_eq!(with_plane(w, 5, !plane(w, 5)) ^ w, 1 << 5);
        }
    }
}
