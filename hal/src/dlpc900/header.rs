//! The 48-byte image ("splash") header that precedes every image loaded with 0x1A2A/0x1A2B.
//! Layout from TI's splash code as matched by a TI GUI USB capture (docs/HAL.md).

/// Header length.
pub const HEADER_LEN: usize = 48;
/// The signature "Spld".
pub const SIGNATURE: [u8; 4] = *b"Spld";
/// Compression byte for an uncompressed image (3 bytes per pixel, rows top first, no padding).
pub const COMPRESSION_NONE: u8 = 0;
/// Compression byte for enhanced RLE.
pub const COMPRESSION_ERLE: u8 = 2;

/// The fields of the header that vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageHeader {
    /// Image width (per controller on dual-controller DMDs).
    pub width: u16,
    /// Image height.
    pub height: u16,
    /// Compressed bytes after the header.
    pub byte_count: u32,
    /// 0 none, 1 RLE, 2 enhanced RLE.
    pub compression: u8,
}

/// Why a header was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeaderError {
    /// Fewer than 48 bytes.
    Short,
    /// Not "Spld".
    Signature,
    /// Pixel format is not 24-bit packed.
    PixelFormat,
}

impl ImageHeader {
    /// An enhanced-RLE header.
    pub fn erle(width: u16, height: u16, byte_count: u32) -> Self {
        Self { width, height, byte_count, compression: COMPRESSION_ERLE }
    }

    /// An uncompressed header: `byte_count = 3 × width × height` (`None` if that overflows a u32).
    pub fn uncompressed(width: u16, height: u16) -> Option<Self> {
        let byte_count = super::raw::len(width, height)?;
        Some(Self { width, height, byte_count, compression: COMPRESSION_NONE })
    }

    /// The 48 bytes, with TI's constant fields: sub-image offset and end 0xFFFFFFFF, background
    /// 0, pixel format 1 (24-bit), byte order 1, chroma order 0, not 3D, "left image" 1.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[0..4].copy_from_slice(&SIGNATURE);
        b[4..6].copy_from_slice(&self.width.to_le_bytes());
        b[6..8].copy_from_slice(&self.height.to_le_bytes());
        b[8..12].copy_from_slice(&self.byte_count.to_le_bytes());
        b[12..20].fill(0xFF);
        b[24] = 1;
        b[25] = self.compression;
        b[26] = 1;
        b[29] = 1;
        b
    }

    /// Parse (device side). Only the fields the emulator needs are checked.
    pub fn parse(b: &[u8]) -> Result<Self, HeaderError> {
        if b.len() < HEADER_LEN {
            return Err(HeaderError::Short);
        }
        if b[0..4] != SIGNATURE {
            return Err(HeaderError::Signature);
        }
        if b[24] != 1 {
            return Err(HeaderError::PixelFormat);
        }
        Ok(Self {
            width: u16::from_le_bytes([b[4], b[5]]),
            height: u16::from_le_bytes([b[6], b[7]]),
            byte_count: u32::from_le_bytes([b[8], b[9], b[10], b[11]]),
            compression: b[25],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The TI GUI capture posted on TI's e2e forum (thread 599044): a 1920×1080 ERLE header with
    /// 0x10F0 compressed bytes.
    #[test]
    fn golden_e2e_capture() {
        let mut want = [0u8; 48];
        want[..31].copy_from_slice(&[
            0x53, 0x70, 0x6c, 0x64, 0x80, 0x07, 0x38, 0x04, 0xf0, 0x10, 0x00, 0x00, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
            0xff, 0xff, 0x00, 0x00, 0x00, 0x00, 0x01, 0x02, 0x01, 0x00, 0x00, 0x01, 0x00,
        ]);
        let h = ImageHeader::erle(1920, 1080, 0x10F0);
        assert_eq!(h.to_bytes(), want);
        assert_eq!(ImageHeader::parse(&want), Ok(h));
        // The same image uncompressed: only the byte count and the compression byte change.
        let raw = ImageHeader::uncompressed(1920, 1080).unwrap();
        let mut want_raw = want;
        want_raw[8..12].copy_from_slice(&(1920u32 * 1080 * 3).to_le_bytes());
        want_raw[25] = COMPRESSION_NONE;
        assert_eq!(raw.to_bytes(), want_raw);
        assert_eq!(ImageHeader::parse(&want_raw), Ok(raw));
    }

    #[test]
    fn parse_rejects() {
        assert_eq!(ImageHeader::parse(&[0; 47]), Err(HeaderError::Short));
        assert_eq!(ImageHeader::parse(&[0; 48]), Err(HeaderError::Signature));
        let mut b = ImageHeader::erle(1, 1, 0).to_bytes();
        b[24] = 0;
        assert_eq!(ImageHeader::parse(&b), Err(HeaderError::PixelFormat));
    }
}
