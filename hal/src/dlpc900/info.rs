//! Typed replies of the identification reads: 0x0205 (version) and 0x0206 (firmware type).
//!
//! Layouts as summarised in docs/HAL.md (TI DLPC900 Programmer's Guide; type
//! codes as listed by mcSIM):
//! * 0x0205: 16 bytes, four u32 (little-endian like every field): application, API, software
//!   configuration, sequence configuration. Each u32 is patch (u16, bits 15:0), minor (u8,
//!   bits 23:16), major (u8, bits 31:24), so the bytes of one are `patch_lo patch_hi minor major`.
//! * 0x0206: 33 bytes, one type byte then a 32-byte tag. Types: 0 unknown, 1 DLP6500,
//!   2 DLP9000, 3 DLP670S, 4 DLP500YX, 5 DLP5500.
//!
//! Not published (in the notes): any captured reply bytes for either read, and the tag's
//! encoding. The tag is kept as raw bytes; [`FirmwareType::tag_text`] reads it as printable
//! ASCII up to the first NUL, an assumption. Parsers never panic: short replies and unknown type
//! codes are [`InfoError`]s; longer replies are accepted and the extra bytes ignored.

/// Get version (read).
pub const GET_VERSION: u16 = 0x0205;
/// Firmware type and tag (read).
pub const FIRMWARE_TYPE: u16 = 0x0206;
/// Bytes in a 0x0205 reply.
pub const VERSION_REPLY_LEN: usize = 16;
/// Bytes of the 0x0206 tag.
pub const TAG_LEN: usize = 32;
/// Bytes in a 0x0206 reply.
pub const FIRMWARE_TYPE_REPLY_LEN: usize = 1 + TAG_LEN;

/// A reply that cannot be one of these reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfoError {
    /// Fewer bytes than the layout has.
    Short {
        /// Bytes the layout needs.
        need: usize,
        /// Bytes received.
        got: usize,
    },
    /// A firmware type code outside the published table (0..=5).
    UnknownType(u8),
}

impl core::fmt::Display for InfoError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            InfoError::Short { need, got } => write!(f, "reply of {got} bytes, expected {need}"),
            InfoError::UnknownType(t) => write!(f, "unknown firmware type code {t}"),
        }
    }
}

impl crate::error::Error for InfoError {
    fn kind(&self) -> crate::error::ErrorKind {
        crate::error::ErrorKind::Protocol
    }
}

/// One version number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Version {
    /// Major (bits 31:24).
    pub major: u8,
    /// Minor (bits 23:16).
    pub minor: u8,
    /// Patch (bits 15:0).
    pub patch: u16,
}

impl Version {
    /// From the u32 as sent.
    pub fn from_u32(v: u32) -> Self {
        Self { major: (v >> 24) as u8, minor: (v >> 16) as u8, patch: v as u16 }
    }

    /// The u32 as sent.
    pub fn to_u32(self) -> u32 {
        (self.major as u32) << 24 | (self.minor as u32) << 16 | self.patch as u32
    }
}

impl core::fmt::Display for Version {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}

/// The 0x0205 reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Versions {
    /// Application (firmware) version.
    pub app: Version,
    /// API version.
    pub api: Version,
    /// Software configuration version.
    pub software_config: Version,
    /// Sequence configuration version.
    pub sequence_config: Version,
}

impl Versions {
    /// Parse a reply; at least [`VERSION_REPLY_LEN`] bytes.
    pub fn parse(reply: &[u8]) -> Result<Self, InfoError> {
        let Some(b) = reply.get(..VERSION_REPLY_LEN) else {
            return Err(InfoError::Short { need: VERSION_REPLY_LEN, got: reply.len() });
        };
        let v = |i: usize| Version::from_u32(u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]));
        Ok(Self { app: v(0), api: v(4), software_config: v(8), sequence_config: v(12) })
    }

    /// The reply bytes.
    pub fn to_bytes(&self) -> [u8; VERSION_REPLY_LEN] {
        let mut out = [0u8; VERSION_REPLY_LEN];
        for (i, v) in [self.app, self.api, self.software_config, self.sequence_config].iter().enumerate() {
            out[4 * i..4 * i + 4].copy_from_slice(&v.to_u32().to_le_bytes());
        }
        out
    }
}

byte_enum! {
    /// The DMD the firmware drives (0x0206 type byte).
    pub enum DmdType {
        /// 0: unknown.
        Unknown = 0,
        /// 1: DLP6500.
        Dlp6500 = 1,
        /// 2: DLP9000.
        Dlp9000 = 2,
        /// 3: DLP670S.
        Dlp670s = 3,
        /// 4: DLP500YX.
        Dlp500yx = 4,
        /// 5: DLP5500.
        Dlp5500 = 5,
    }
}

impl DmdType {
    /// Decode the type byte.
    pub fn from_u8(b: u8) -> Result<Self, InfoError> {
        Self::from_repr(b).ok_or(InfoError::UnknownType(b))
    }

    /// The name in the published table.
    pub fn name(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Dlp6500 => "DLP6500",
            Self::Dlp9000 => "DLP9000",
            Self::Dlp670s => "DLP670S",
            Self::Dlp500yx => "DLP500YX",
            Self::Dlp5500 => "DLP5500",
        }
    }
}

/// The 0x0206 reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FirmwareType {
    /// The DMD type.
    pub dmd: DmdType,
    /// The tag, raw (encoding not published).
    pub tag: [u8; TAG_LEN],
}

impl FirmwareType {
    /// Parse a reply; at least [`FIRMWARE_TYPE_REPLY_LEN`] bytes.
    pub fn parse(reply: &[u8]) -> Result<Self, InfoError> {
        let Some(b) = reply.get(..FIRMWARE_TYPE_REPLY_LEN) else {
            return Err(InfoError::Short { need: FIRMWARE_TYPE_REPLY_LEN, got: reply.len() });
        };
        let dmd = DmdType::from_u8(b[0])?;
        let mut tag = [0u8; TAG_LEN];
        tag.copy_from_slice(&b[1..]);
        Ok(Self { dmd, tag })
    }

    /// The reply bytes.
    pub fn to_bytes(&self) -> [u8; FIRMWARE_TYPE_REPLY_LEN] {
        let mut out = [0u8; FIRMWARE_TYPE_REPLY_LEN];
        out[0] = self.dmd as u8;
        out[1..].copy_from_slice(&self.tag);
        out
    }

    /// The tag up to its first NUL, if that is printable ASCII (an assumption: the tag's encoding
    /// is not published). `None` for anything else.
    pub fn tag_text(&self) -> Option<&str> {
        let end = self.tag.iter().position(|&b| b == 0).unwrap_or(TAG_LEN);
        let t = &self.tag[..end];
        if t.iter().all(|&b| b.is_ascii_graphic() || b == b' ') { core::str::from_utf8(t).ok() } else { None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // No captured reply bytes for 0x0205 / 0x0206 are published in the notes, so these tests
    // pin the documented layout with hand-built bytes, not golden vectors.

    #[test]
    fn version_layout() {
        let b = [
            0x03, 0x00, 0x02, 0x05, // app 5.2.3
            0x01, 0x01, 0x00, 0x01, // api 1.0.257
            0, 0, 0, 0, // sw config 0.0.0
            0xFF, 0xFF, 0xFF, 0xFF, // seq config 255.255.65535
        ];
        let v = Versions::parse(&b).unwrap();
        assert_eq!(v.app, Version { major: 5, minor: 2, patch: 3 });
        assert_eq!(v.api, Version { major: 1, minor: 0, patch: 257 });
        assert_eq!(v.software_config, Version::default());
        assert_eq!(v.sequence_config, Version { major: 255, minor: 255, patch: 65535 });
        assert_eq!(v.to_bytes(), b);
        let mut long = [0xAAu8; 64];
        long[..16].copy_from_slice(&b);
        assert_eq!(Versions::parse(&long), Ok(v));
        assert_eq!(std::format!("{}", v.app), "5.2.3");
    }

    #[test]
    fn firmware_type_layout() {
        let mut b = [0u8; 33];
        b[0] = 3;
        b[1..5].copy_from_slice(b"TAG1");
        let f = FirmwareType::parse(&b).unwrap();
        assert_eq!(f.dmd, DmdType::Dlp670s);
        assert_eq!(f.dmd.name(), "DLP670S");
        assert_eq!(f.tag_text(), Some("TAG1"));
        assert_eq!(f.to_bytes(), b);
        for t in 0..=5u8 {
            assert_eq!(DmdType::from_u8(t).unwrap() as u8, t);
        }
    }

    #[test]
    fn short_and_garbage_replies_are_typed_errors() {
        for n in 0..VERSION_REPLY_LEN {
            assert_eq!(Versions::parse(&[0u8; 64][..n]), Err(InfoError::Short { need: 16, got: n }));
        }
        for n in 0..FIRMWARE_TYPE_REPLY_LEN {
            assert_eq!(FirmwareType::parse(&[1u8; 64][..n]), Err(InfoError::Short { need: 33, got: n }));
        }
        for t in 6..=255u8 {
            let mut b = [0u8; 33];
            b[0] = t;
            assert_eq!(FirmwareType::parse(&b), Err(InfoError::UnknownType(t)));
        }
        let mut b = [0xFFu8; 33];
        b[0] = 1;
        let f = FirmwareType::parse(&b).unwrap();
        assert_eq!(f.tag_text(), None, "non-ASCII tag is not text");
        let full = [b'A'; 33];
        assert_eq!(FirmwareType::parse(&full), Err(InfoError::UnknownType(b'A')));
        let mut full = [b'A'; 33];
        full[0] = 2;
        assert_eq!(FirmwareType::parse(&full).unwrap().tag_text().map(str::len), Some(32));
    }

    /// Every byte string, any length: no panic.
    #[test]
    fn parsers_never_panic() {
        let mut x = 0x1234_5678u32;
        for len in 0..80 {
            for _ in 0..50 {
                let mut b = [0u8; 80];
                for v in b.iter_mut() {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    *v = x as u8;
                }
                let _ = Versions::parse(&b[..len]);
                if let Ok(f) = FirmwareType::parse(&b[..len]) {
                    let _ = f.tag_text();
                }
            }
        }
    }
}
