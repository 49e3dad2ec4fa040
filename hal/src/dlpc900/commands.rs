//! DLPC900 command codes and payloads for pattern-on-the-fly mode (TI DLPC900 Programmer's
//! Guide; payload layouts as summarised in docs/HAL.md). All fields are
//! little-endian. Payload builders return fixed arrays: no allocation.

/// Read error code (1 byte reply).
pub const READ_ERROR_CODE: u16 = 0x0100;
/// Read error description (C string, up to 128 bytes).
pub const READ_ERROR_DESCRIPTION: u16 = 0x0101;
/// Hardware status (1 byte).
pub const HW_STATUS: u16 = 0x1A0A;
/// System status (1 byte).
pub const SYSTEM_STATUS: u16 = 0x1A0B;
/// Main status (1 byte).
pub const MAIN_STATUS: u16 = 0x1A0C;
/// LED enable (1 byte: bit0 R, bit1 G, bit2 B, bit3 sequencer controls the enables).
pub const LED_ENABLE: u16 = 0x1A07;
/// Display mode selection (1 byte).
pub const DISPLAY_MODE: u16 = 0x1A1B;
/// Trigger out 1 (5 bytes).
pub const TRIGGER_OUT_1: u16 = 0x1A1D;
/// Trigger out 2 (5 bytes).
pub const TRIGGER_OUT_2: u16 = 0x1A1E;
/// Red LED enable delay (5 bytes, firmware 6 and later).
pub const RED_LED_DELAY: u16 = 0x1A1F;
/// Green LED enable delay.
pub const GREEN_LED_DELAY: u16 = 0x1A20;
/// Blue LED enable delay.
pub const BLUE_LED_DELAY: u16 = 0x1A21;
/// Pattern start/stop (1 byte).
pub const PATTERN_START_STOP: u16 = 0x1A24;
/// Initialise pattern BMP load, primary controller (6 bytes).
pub const INIT_BMP_LOAD: u16 = 0x1A2A;
/// Pattern BMP load data, primary controller.
pub const BMP_LOAD: u16 = 0x1A2B;
/// Initialise pattern BMP load, secondary controller.
pub const INIT_BMP_LOAD_SECONDARY: u16 = 0x1A2C;
/// Pattern BMP load data, secondary controller.
pub const BMP_LOAD_SECONDARY: u16 = 0x1A2D;
/// Pattern display LUT configuration (6 bytes).
pub const LUT_CONFIG: u16 = 0x1A31;
/// Pattern display LUT definition, one entry (12 bytes).
pub const LUT_DEFINITION: u16 = 0x1A34;
/// Trigger in 1 (3 bytes).
pub const TRIGGER_IN_1: u16 = 0x1A35;
/// Trigger in 2 (1 byte).
pub const TRIGGER_IN_2: u16 = 0x1A36;

/// Most image bytes in one 0x1A2B/0x1A2D command (512 − 4 header − 2 command − 2 count).
pub const MAX_IMAGE_CHUNK: usize = 504;
/// Most LUT entries (DLP6500/DLP9000-class controllers).
pub const MAX_LUT_ENTRIES: u16 = 400;
/// Highest image index for on-the-fly loads (the field is bits 4:0; the guide's text says 0-17).
pub const MAX_IMAGE_INDEX: u16 = 17;

byte_enum! {
    /// Display modes (0x1A1B).
    pub enum DisplayMode {
        /// Video.
        Video = 0,
        /// Pre-stored patterns from flash.
        PreStored = 1,
        /// Video-pattern.
        VideoPattern = 2,
        /// Patterns loaded over USB ("on the fly").
        OnTheFly = 3,
    }
}

impl DisplayMode {
    /// Decode the payload byte.
    pub fn from_u8(b: u8) -> Option<Self> {
        Self::from_repr(b)
    }
}

/// Start/stop values (0x1A24).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum StartStop {
    /// Stop.
    Stop = 0,
    /// Pause.
    Pause = 1,
    /// Start.
    Start = 2,
}

/// LED select bits of a LUT entry (byte 5 bits 6:4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Leds(pub u8);

impl Leds {
    /// No LED.
    pub const NONE: Leds = Leds(0b000);
    /// Red.
    pub const RED: Leds = Leds(0b001);
    /// Green.
    pub const GREEN: Leds = Leds(0b010);
    /// Blue.
    pub const BLUE: Leds = Leds(0b100);

    /// The LED for one colour.
    pub fn for_colour(c: crate::Colour) -> Leds {
        match c {
            crate::Colour::Red => Leds::RED,
            crate::Colour::Green => Leds::GREEN,
            crate::Colour::Blue => Leds::BLUE,
        }
    }
}

/// Byte 9 bit 0 of a LUT entry. TI's guide says 1 = *disable* trigger out 2; TI's own GUI code
/// (and the community drivers that ran on hardware) set it to *enable*. We follow the code.
/// UNVERIFIED on hardware: check with a scope on TRIG_OUT_2.
pub const LUT_TRIGGER_OUT_2_ENABLE_BIT: u8 = 0x01;

/// One entry of the pattern display LUT (0x1A34, 12 bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LutEntry {
    /// Entry index, 0..400.
    pub index: u16,
    /// Exposure, µs (24 bits).
    pub exposure_us: u32,
    /// Clear the pattern after the exposure.
    pub clear_after: bool,
    /// Bit depth, 1..=8.
    pub bit_depth: u8,
    /// Which LEDs are on.
    pub leds: Leds,
    /// Wait for TRIG_IN before this pattern.
    pub wait_for_trigger: bool,
    /// Dark time after the exposure, µs (24 bits).
    pub dark_us: u32,
    /// Emit trigger out 2 for this pattern (see [`LUT_TRIGGER_OUT_2_ENABLE_BIT`]).
    pub trigger_out_2: bool,
    /// Which 24-bit image (0..2048, 11 bits).
    pub image_index: u16,
    /// Bit position in that image, 0..24.
    pub bit_position: u8,
}

/// Largest value of a 24-bit field.
pub const MAX_U24: u32 = 0x00FF_FFFF;

impl LutEntry {
    /// A 1-bit entry showing `bit_position` of `image_index`.
    pub fn one_bit(index: u16, image_index: u16, bit_position: u8, leds: Leds, exposure_us: u32, dark_us: u32) -> Self {
        Self {
            index,
            exposure_us,
            clear_after: true,
            bit_depth: 1,
            leds,
            wait_for_trigger: false,
            dark_us,
            trigger_out_2: true,
            image_index,
            bit_position,
        }
    }

    /// True when every field fits its bits.
    pub fn is_valid(&self) -> bool {
        self.index < MAX_LUT_ENTRIES
            && self.exposure_us <= MAX_U24
            && self.dark_us <= MAX_U24
            && (1..=8).contains(&self.bit_depth)
            && self.leds.0 <= 7
            && self.image_index < 0x800
            && self.bit_position < 24
    }

    /// The 12 payload bytes. Fields are masked to their widths; check [`LutEntry::is_valid`].
    pub fn to_bytes(&self) -> [u8; 12] {
        let mut b = [0u8; 12];
        b[0..2].copy_from_slice(&self.index.to_le_bytes());
        b[2..5].copy_from_slice(&self.exposure_us.to_le_bytes()[..3]);
        b[5] = (self.clear_after as u8)
            | ((self.bit_depth.wrapping_sub(1) & 0x07) << 1)
            | ((self.leds.0 & 0x07) << 4)
            | ((self.wait_for_trigger as u8) << 7);
        b[6..9].copy_from_slice(&self.dark_us.to_le_bytes()[..3]);
        b[9] = if self.trigger_out_2 { LUT_TRIGGER_OUT_2_ENABLE_BIT } else { 0 };
        b[10] = (self.image_index & 0xFF) as u8;
        b[11] = ((self.image_index >> 8) as u8 & 0x07) | ((self.bit_position & 0x1F) << 3);
        b
    }

    /// Parse 12 payload bytes (device side).
    pub fn from_bytes(b: &[u8]) -> Option<Self> {
        if b.len() != 12 {
            return None;
        }
        Some(Self {
            index: u16::from_le_bytes([b[0], b[1]]),
            exposure_us: u32::from_le_bytes([b[2], b[3], b[4], 0]),
            clear_after: b[5] & 1 != 0,
            bit_depth: ((b[5] >> 1) & 0x07) + 1,
            leds: Leds((b[5] >> 4) & 0x07),
            wait_for_trigger: b[5] & 0x80 != 0,
            dark_us: u32::from_le_bytes([b[6], b[7], b[8], 0]),
            trigger_out_2: b[9] & LUT_TRIGGER_OUT_2_ENABLE_BIT != 0,
            image_index: u16::from_le_bytes([b[10], b[11]]) & 0x07FF,
            bit_position: b[11] >> 3,
        })
    }
}

/// 0x1A31 payload: `entries` LUT entries (1 = one entry), shown `repeat` times (0 = forever).
pub fn lut_config(entries: u16, patterns_to_show: u32) -> [u8; 6] {
    let mut b = [0u8; 6];
    b[0..2].copy_from_slice(&(entries & 0x07FF).to_le_bytes());
    b[2..6].copy_from_slice(&patterns_to_show.to_le_bytes());
    b
}

/// 0x1A2A/0x1A2C payload: image `index`, `total_bytes` including the 48-byte header.
pub fn init_bmp_load(index: u16, total_bytes: u32) -> [u8; 6] {
    let mut b = [0u8; 6];
    b[0..2].copy_from_slice(&(index & 0x1F).to_le_bytes());
    b[2..6].copy_from_slice(&total_bytes.to_le_bytes());
    b
}

/// 0x1A35 payload: trigger in 1 delay (µs) and polarity (true = inverted / falling edge).
pub fn trigger_in_1(delay_us: u16, inverted: bool) -> [u8; 3] {
    let d = delay_us.to_le_bytes();
    [d[0], d[1], inverted as u8]
}

/// 0x1A1D/0x1A1E and 0x1A1F-21 (firmware 6+) payload: invert flag, rising and falling delays in µs
/// (the guide allows −20…20000).
pub fn edge_delays(inverted: bool, rising_us: i16, falling_us: i16) -> [u8; 5] {
    let r = rising_us.to_le_bytes();
    let f = falling_us.to_le_bytes();
    [inverted as u8, r[0], r[1], f[0], f[1]]
}

/// Valid range of trigger-out and LED delays, µs.
pub const EDGE_DELAY_RANGE_US: core::ops::RangeInclusive<i16> = -20..=20000;

/// Human-readable meaning of an error code from 0x0100 (as tabulated by the mcSIM driver).
pub fn error_code_text(code: u8) -> &'static str {
    match code {
        0 => "no error",
        1 => "batch file checksum error",
        2 => "device failure",
        3 => "invalid command number",
        4 => "incompatible controller/DMD",
        5 => "command not allowed in current mode",
        6 => "invalid command parameter",
        7 => "item referred by the parameter is not present",
        8 => "out of resource (RAM or flash)",
        9 => "invalid BMP compression type",
        10 => "pattern bit number out of range",
        11 => "pattern BMP not present in flash",
        12 => "pattern dark time is out of range",
        13 => "signal delay parameter is out of range",
        14 => "pattern exposure time is out of range",
        15 => "pattern number is out of range",
        16 => "invalid pattern definition",
        17 => "pattern image memory address is out of range",
        255 => "internal error",
        _ => "unknown error code",
    }
}

/// Error codes the emulator uses (same numbers as [`error_code_text`]).
pub mod code {
    /// Invalid command number.
    pub const INVALID_COMMAND: u8 = 3;
    /// Command not allowed in the current mode.
    pub const NOT_ALLOWED: u8 = 5;
    /// Invalid parameter.
    pub const INVALID_PARAMETER: u8 = 6;
    /// Item not present.
    pub const NOT_PRESENT: u8 = 7;
    /// Out of resource.
    pub const OUT_OF_RESOURCE: u8 = 8;
    /// Invalid BMP compression type.
    pub const INVALID_COMPRESSION: u8 = 9;
    /// Invalid pattern definition.
    pub const INVALID_PATTERN: u8 = 16;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TI guide OTF example, LUT entries 0 and 1 (trigger out 2 flag 0), with their published bytes:
    /// 200 µs, red, 1 bit, clear after exposure, image 0 bit 0: `00 00 C8 00 00 11 00 00 00 00 00 00`;
    /// 400 µs, green, 2 bit, clear, image 0 bit position 1: `01 00 90 01 00 23 00 00 00 00 00 08`.
    #[test]
    fn golden_lut_entries() {
        let golden = [
            (0, 0, Leds::RED, 200, 1, [0x00, 0x00, 0xC8, 0x00, 0x00, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00]),
            (1, 1, Leds::GREEN, 400, 2, [0x01, 0x00, 0x90, 0x01, 0x00, 0x23, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08]),
        ];
        for (index, bit_position, leds, exposure_us, bit_depth, bytes) in golden {
            let e = LutEntry {
                bit_depth,
                trigger_out_2: false,
                ..LutEntry::one_bit(index, 0, bit_position, leds, exposure_us, 0)
            };
            assert_eq!(e.to_bytes(), bytes, "entry {index}");
            assert_eq!(LutEntry::from_bytes(&bytes), Some(e), "entry {index}");
        }
    }

    /// TI pre-stored example: byte 5 is 0x10 for the red entry when clear-after is 0. (The same
    /// example's 0x21 for the second entry does not match "green, 2 bit, no clear" = 0x22; it
    /// reads as green, 1 bit, clear. Left untested as a discrepancy.)
    #[test]
    fn golden_lut_byte5_without_clear() {
        let mut e = LutEntry::one_bit(0, 0, 0, Leds::RED, 200, 0);
        e.clear_after = false;
        assert_eq!(e.to_bytes()[5], 0x10);
        let g = LutEntry::one_bit(1, 0, 1, Leds::GREEN, 400, 0);
        assert_eq!(g.to_bytes()[5], 0x21);
    }

    /// The byte-9 discrepancy (doc vs TI code) lives in one constant; this pins our choice.
    #[test]
    fn trigger_out_2_follows_ti_code() {
        let e = LutEntry::one_bit(0, 0, 0, Leds::RED, 200, 0);
        assert_eq!(e.to_bytes()[9], 0x01);
    }

    /// TI examples: LUT config `02 00 00 00 00 00`; init BMP load `00 00 A9 17 00 00` (6057 bytes).
    #[test]
    fn golden_config_and_init_load() {
        assert_eq!(lut_config(2, 0), [0x02, 0, 0, 0, 0, 0]);
        assert_eq!(lut_config(24, 0), [0x18, 0, 0, 0, 0, 0]);
        assert_eq!(init_bmp_load(0, 6057), [0x00, 0x00, 0xA9, 0x17, 0x00, 0x00]);
    }

    #[test]
    fn high_bits_of_image_index_and_bit_position() {
        let e = LutEntry::one_bit(399, 0x123, 23, Leds(7), MAX_U24, MAX_U24);
        assert!(e.is_valid());
        let b = e.to_bytes();
        assert_eq!(b[10], 0x23);
        assert_eq!(b[11], 0x01 | (23 << 3));
        assert_eq!(LutEntry::from_bytes(&b), Some(e));
        assert_eq!(LutEntry::from_bytes(&b[..11]), None);
        assert_eq!(edge_delays(true, -20, 20000), [1, 0xEC, 0xFF, 0x20, 0x4E]);
        assert_eq!(trigger_in_1(105, false), [105, 0, 0]);
    }
}
