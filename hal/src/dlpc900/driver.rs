//! The DLPC900 driver: the [`Slm`] trait over any [`Transport`].
//!
//! Loading follows TI's on-the-fly sequence, with the extra stops the mcSIM driver found
//! necessary on hardware: stop, mode 3, stop, one 0x1A34 per frame, 0x1A31, the images highest
//! index first (0x1A2A then 0x1A2B chunks of at most 504 bytes, which the device does not
//! acknowledge), 0x1A31 again. Every other write asks for a reply so failures surface at once;
//! after each image the driver reads the error code, since the data chunks have no replies.
//!
//! After any failure the driver marks itself for recovery: the next call first pushes out a
//! half-sent message with all-zero reports and drains stale replies, so a plain retry works.

#![allow(
    clippy::result_large_err,
    reason = "no_std without alloc: the device's 128-byte error description travels inline, not boxed"
)]

use super::commands::{self as cmd, LutEntry, StartStop};
use super::erle::{self, EncodeError};
use super::header::{COMPRESSION_NONE, HEADER_LEN, ImageHeader};
use super::info::{self, FirmwareType, InfoError, Versions};
use super::packet::{self, FLAG_READ, FLAG_REPLY, REPORT_LEN, ReplyHeader};
use super::planes::{PLANES, pattern_location};
use super::plm::{PlmConfig, PlmImage};
use super::raw;
use super::video;
use crate::error::{Error, ErrorKind};
use crate::slm::{FrameTiming, Geometry, PhaseLevels, PhaseSequence, Slm, SlmStatus};
use crate::transport::Transport;
use core::time::Duration;

/// Most frames one load can hold: 18 images × 24 planes, and at most 400 LUT entries.
pub const MAX_FRAMES: usize = 400;

/// What went wrong in the driver.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DriverError<TE> {
    /// The transport failed.
    Transport(TE),
    /// The device set the error bit; `code` and `description` are what it said when asked.
    Device {
        /// The command that failed.
        command: u16,
        /// From 0x0100 (0 when reading it failed too).
        code: u8,
        /// From 0x0101 (may be empty).
        description: heapless::String<128>,
    },
    /// A reply that does not fit the protocol.
    Protocol(&'static str),
    /// A read's reply that does not parse as its documented layout (too short, unknown code).
    Reply {
        /// The command read.
        command: u16,
        /// What was wrong with the reply.
        error: InfoError,
    },
    /// An argument the device would refuse.
    InvalidArgument(&'static str),
    /// A call in the wrong state.
    InvalidState(&'static str),
    /// The scratch buffer is smaller than two mirror rows.
    ScratchTooSmall,
}

impl<TE: Error> Error for DriverError<TE> {
    fn kind(&self) -> ErrorKind {
        match self {
            DriverError::Transport(e) => e.kind(),
            DriverError::Device { .. } => ErrorKind::Device,
            DriverError::Protocol(_) => ErrorKind::Protocol,
            DriverError::Reply { .. } => ErrorKind::Protocol,
            DriverError::InvalidArgument(_) => ErrorKind::InvalidArgument,
            DriverError::InvalidState(_) => ErrorKind::InvalidState,
            DriverError::ScratchTooSmall => ErrorKind::BufferTooSmall,
        }
    }
}

impl<TE: core::fmt::Display> core::fmt::Display for DriverError<TE> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DriverError::Transport(e) => write!(f, "DLPC900 transport: {e}"),
            DriverError::Device { command, code, description } => write!(
                f,
                "DLPC900 refused command {command:#06x}: error {code} ({}){}{}",
                cmd::error_code_text(*code),
                if description.is_empty() { "" } else { ": " },
                description
            ),
            DriverError::Protocol(s) => write!(f, "DLPC900 protocol: {s}"),
            DriverError::Reply { command, error } => write!(f, "DLPC900 reply to {command:#06x}: {error}"),
            DriverError::InvalidArgument(s) => write!(f, "invalid argument: {s}"),
            DriverError::InvalidState(s) => write!(f, "invalid state: {s}"),
            DriverError::ScratchTooSmall => f.write_str("scratch buffer smaller than two mirror rows"),
        }
    }
}

/// Which form an image upload takes (the header's compression field).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UploadForm {
    /// Enhanced RLE when it is strictly smaller than the uncompressed image, otherwise uncompressed
    /// (what TI's tools do: random phases do not compress, and an ERLE stream larger than the image is
    /// something TI's encoder never produces).
    #[default]
    Smallest,
    /// Always enhanced RLE.
    Erle,
    /// Always uncompressed.
    Uncompressed,
}

/// Driver options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Timeout for each report.
    pub timeout: Duration,
    /// Emit trigger out 2 with every pattern.
    pub trigger_out_2: bool,
    /// Wait for TRIG_IN before the first pattern.
    pub wait_for_trigger: bool,
    /// Compressed or not.
    pub upload: UploadForm,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            timeout: Duration::from_millis(500),
            trigger_out_2: true,
            wait_for_trigger: false,
            upload: UploadForm::Smallest,
        }
    }
}

/// What one image upload (one controller's part of one image) sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UploadRecord {
    /// Image index.
    pub image: u8,
    /// 0 primary, 1 secondary.
    pub controller: u8,
    /// Header compression byte sent (0 none, 2 enhanced RLE).
    pub compression: u8,
    /// Bytes after the header (the header's byte count).
    pub bytes: u32,
    /// What the ERLE stream would have been.
    pub erle_bytes: u32,
    /// What the uncompressed image would have been.
    pub raw_bytes: u32,
}

/// Most upload records one load keeps (18 images × 2 controllers).
pub const MAX_UPLOADS: usize = 2 * (cmd::MAX_IMAGE_INDEX as usize + 1);

/// A DLPC900 driving a TI PLM over `T`. `B` is scratch for two mirror rows
/// (`2 × 2 × width` words), e.g. a `Vec<u32>` on a host or a static array on a microcontroller.
pub struct Dlpc900<T, B> {
    transport: T,
    scratch: B,
    config: PlmConfig,
    options: Options,
    seq: u8,
    status: SlmStatus,
    needs_recovery: bool,
    uploads: heapless::Vec<UploadRecord, MAX_UPLOADS>,
}

type Res<T, TE> = Result<T, DriverError<TE>>;

impl<T: Transport, B: AsMut<[u32]>> Dlpc900<T, B> {
    /// Words of scratch needed for `config`.
    pub fn scratch_len(config: &PlmConfig) -> usize {
        2 * config.mirror_width() as usize
    }

    /// A driver; nothing is sent until the first call.
    pub fn new(transport: T, mut scratch: B, config: PlmConfig, options: Options) -> Res<Self, T::Error> {
        if scratch.as_mut().len() < Self::scratch_len(&config) {
            return Err(DriverError::ScratchTooSmall);
        }
        Ok(Self {
            transport,
            scratch,
            config,
            options,
            seq: 0,
            status: SlmStatus::Idle,
            needs_recovery: false,
            uploads: heapless::Vec::new(),
        })
    }

    /// The transport (e.g. to inspect an emulator in tests).
    pub fn transport(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Give the transport and scratch back.
    pub fn release(self) -> (T, B) {
        (self.transport, self.scratch)
    }

    /// The PLM configuration.
    pub fn config(&self) -> &PlmConfig {
        &self.config
    }

    /// The uploads of the last load, in the order sent (the form chosen and both sizes).
    pub fn uploads(&self) -> &[UploadRecord] {
        &self.uploads
    }

    fn next_seq(&mut self) -> u8 {
        self.seq = self.seq.wrapping_add(1);
        self.seq
    }

    fn send(&mut self, flags: u8, command: u16, data: &[u8]) -> Res<u8, T::Error> {
        let seq = self.next_seq();
        let timeout = self.options.timeout;
        let t = &mut self.transport;
        packet::encode(flags, seq, command, data, |r| t.write_report(r, timeout)).map_err(|e| match e {
            Ok(_) => DriverError::InvalidArgument("message longer than the 512-byte command buffer"),
            Err(e) => DriverError::Transport(e),
        })?;
        Ok(seq)
    }

    /// Read one reply for `seq` into `out`; returns (header, bytes copied). Replies with another
    /// sequence number (stale, after a timeout) are skipped a few times.
    fn reply(&mut self, seq: u8, out: &mut [u8]) -> Res<(ReplyHeader, usize), T::Error> {
        for _ in 0..4 {
            let first = self.transport.read_report(self.options.timeout).map_err(DriverError::Transport)?;
            let h = ReplyHeader::parse(&first);
            if packet::HEADER_LEN + h.len as usize > packet::BUFFER_LEN {
                return Err(DriverError::Protocol("reply longer than the command buffer"));
            }
            let mut copied = 0;
            // `copied` counts reply bytes seen; only those that fit `out` are kept.
            let mut copy = |src: &[u8], copied: &mut usize| {
                let want = (h.len as usize).saturating_sub(*copied).min(src.len());
                let start = (*copied).min(out.len());
                let n = want.min(out.len() - start);
                out[start..start + n].copy_from_slice(&src[..n]);
                *copied += want;
            };
            copy(&first[packet::HEADER_LEN..], &mut copied);
            for _ in 1..h.report_count() {
                let r = self.transport.read_report(self.options.timeout).map_err(DriverError::Transport)?;
                copy(&r[..], &mut copied);
            }
            if h.seq == seq {
                return Ok((h, copied.min(out.len())));
            }
        }
        Err(DriverError::Protocol("no reply with the expected sequence number"))
    }

    fn device_error(&mut self, command: u16) -> DriverError<T::Error> {
        let code = self.raw_read(cmd::READ_ERROR_CODE, &[], &mut [0u8; 1]).ok().map(|(_, b)| b[0]).unwrap_or(0);
        let mut buf = [0u8; 128];
        let mut description = heapless::String::new();
        if let Ok((n, _)) = self.raw_read_into(cmd::READ_ERROR_DESCRIPTION, &mut buf) {
            for &b in buf[..n].iter().take_while(|&&b| b != 0) {
                let c = if b.is_ascii_graphic() || b == b' ' { b as char } else { '?' };
                let _ = description.push(c);
            }
        }
        DriverError::Device { command, code, description }
    }

    fn raw_read(&mut self, command: u16, data: &[u8], out: &mut [u8; 1]) -> Res<(usize, [u8; 1]), T::Error> {
        let seq = self.send(FLAG_READ | FLAG_REPLY, command, data)?;
        let (h, n) = self.reply(seq, out)?;
        if h.is_error() || n == 0 {
            return Err(DriverError::Protocol("error reading the error code"));
        }
        Ok((n, *out))
    }

    fn raw_read_into(&mut self, command: u16, out: &mut [u8]) -> Res<(usize, ()), T::Error> {
        let seq = self.send(FLAG_READ | FLAG_REPLY, command, &[])?;
        let (h, n) = self.reply(seq, out)?;
        if h.is_error() {
            return Err(DriverError::Protocol("error reading the error description"));
        }
        Ok((n, ()))
    }

    fn guard<R>(&mut self, f: impl FnOnce(&mut Self) -> Res<R, T::Error>) -> Res<R, T::Error> {
        if self.needs_recovery {
            self.recover();
        }
        let r = f(self);
        if r.is_err() {
            self.needs_recovery = true;
        }
        r
    }

    /// Push out any half-sent message (eight all-zero reports complete any message of at most
    /// 512 bytes; at a message start the device skips them) and drop stale replies.
    pub fn recover(&mut self) {
        let t = self.options.timeout;
        for _ in 0..packet::BUFFER_LEN / REPORT_LEN {
            if self.transport.write_report(&[0; REPORT_LEN], t).is_err() {
                break;
            }
        }
        for _ in 0..64 {
            if self.transport.read_report(Duration::from_millis(1).min(t)).is_err() {
                break;
            }
        }
        self.needs_recovery = false;
    }

    /// Write `data` to `command` and check the reply's error bit.
    pub fn write(&mut self, command: u16, data: &[u8]) -> Res<(), T::Error> {
        self.guard(|d| d.write_inner(command, data))
    }

    fn write_inner(&mut self, command: u16, data: &[u8]) -> Res<(), T::Error> {
        let seq = self.send(FLAG_REPLY, command, data)?;
        let (h, _) = self.reply(seq, &mut [])?;
        if h.is_error() { Err(self.device_error(command)) } else { Ok(()) }
    }

    /// Read `command` (with request `data`) into `out`; returns the reply length copied.
    pub fn read(&mut self, command: u16, data: &[u8], out: &mut [u8]) -> Res<usize, T::Error> {
        self.guard(|d| {
            if data.len() > packet::MAX_READ_DATA {
                return Err(DriverError::InvalidArgument("read request longer than one report"));
            }
            let seq = d.send(FLAG_READ | FLAG_REPLY, command, data)?;
            let (h, n) = d.reply(seq, out)?;
            if h.is_error() { Err(d.device_error(command)) } else { Ok(n) }
        })
    }

    /// Error code register (0x0100).
    pub fn error_code(&mut self) -> Res<u8, T::Error> {
        let mut b = [0u8; 1];
        let n = self.read(cmd::READ_ERROR_CODE, &[], &mut b)?;
        if n == 0 { Err(DriverError::Protocol("empty error-code reply")) } else { Ok(b[0]) }
    }

    /// Main status byte (0x1A0C).
    pub fn main_status(&mut self) -> Res<u8, T::Error> {
        let mut b = [0u8; 1];
        let n = self.read(cmd::MAIN_STATUS, &[], &mut b)?;
        if n == 0 { Err(DriverError::Protocol("empty status reply")) } else { Ok(b[0]) }
    }

    /// Versions (0x0205): application, API, software and sequence configuration.
    pub fn version(&mut self) -> Res<Versions, T::Error> {
        let mut b = [0u8; info::VERSION_REPLY_LEN];
        let n = self.read(info::GET_VERSION, &[], &mut b)?;
        Versions::parse(&b[..n]).map_err(|error| DriverError::Reply { command: info::GET_VERSION, error })
    }

    /// Firmware type and tag (0x0206).
    pub fn firmware_type(&mut self) -> Res<FirmwareType, T::Error> {
        let mut b = [0u8; info::FIRMWARE_TYPE_REPLY_LEN];
        let n = self.read(info::FIRMWARE_TYPE, &[], &mut b)?;
        FirmwareType::parse(&b[..n]).map_err(|error| DriverError::Reply { command: info::FIRMWARE_TYPE, error })
    }

    /// Trigger in 1 delay and polarity (0x1A35).
    pub fn set_trigger_in_1(&mut self, delay_us: u16, inverted: bool) -> Res<(), T::Error> {
        self.write(cmd::TRIGGER_IN_1, &cmd::trigger_in_1(delay_us, inverted))
    }

    /// Trigger in 2 polarity (0x1A36).
    pub fn set_trigger_in_2(&mut self, inverted: bool) -> Res<(), T::Error> {
        self.write(cmd::TRIGGER_IN_2, &[inverted as u8])
    }

    /// Trigger out 1 or 2 (0x1A1D / 0x1A1E).
    pub fn set_trigger_out(&mut self, which: u8, inverted: bool, rising_us: i16, falling_us: i16) -> Res<(), T::Error> {
        let command = match which {
            1 => cmd::TRIGGER_OUT_1,
            2 => cmd::TRIGGER_OUT_2,
            _ => return Err(DriverError::InvalidArgument("trigger out is 1 or 2")),
        };
        if !cmd::EDGE_DELAY_RANGE_US.contains(&rising_us) || !cmd::EDGE_DELAY_RANGE_US.contains(&falling_us) {
            return Err(DriverError::InvalidArgument("delay outside -20..=20000 us"));
        }
        self.write(command, &cmd::edge_delays(inverted, rising_us, falling_us))
    }

    /// Let the sequencer drive the LED enables (0x1A07 bit 3) so the lasers are gated in hardware.
    pub fn set_led_enable(
        &mut self,
        sequencer_controlled: bool,
        red: bool,
        green: bool,
        blue: bool,
    ) -> Res<(), T::Error> {
        let b = red as u8 | (green as u8) << 1 | (blue as u8) << 2 | (sequencer_controlled as u8) << 3;
        self.write(cmd::LED_ENABLE, &[b])
    }

    /// LED enable delays for one colour (0x1A1F-21, firmware 6 format).
    pub fn set_led_delay(
        &mut self,
        colour: crate::Colour,
        inverted: bool,
        rising_us: i16,
        falling_us: i16,
    ) -> Res<(), T::Error> {
        if !cmd::EDGE_DELAY_RANGE_US.contains(&rising_us) || !cmd::EDGE_DELAY_RANGE_US.contains(&falling_us) {
            return Err(DriverError::InvalidArgument("delay outside -20..=20000 us"));
        }
        let command = match colour {
            crate::Colour::Red => cmd::RED_LED_DELAY,
            crate::Colour::Green => cmd::GREEN_LED_DELAY,
            crate::Colour::Blue => cmd::BLUE_LED_DELAY,
        };
        self.write(command, &cmd::edge_delays(inverted, rising_us, falling_us))
    }

    /// The LUT entry the driver uses for frame `j`.
    pub fn lut_entry<S: PhaseSequence + ?Sized>(&self, seq: &S, j: usize) -> LutEntry {
        let t = seq.timing(j);
        let (img, bit) = pattern_location(j);
        let mut e =
            LutEntry::one_bit(j as u16, img as u16, bit, cmd::Leds::for_colour(t.colour), t.exposure_us, t.dark_us);
        e.trigger_out_2 = self.options.trigger_out_2;
        e.wait_for_trigger = self.options.wait_for_trigger && j == 0;
        e
    }

    fn check_sequence<S: PhaseSequence + ?Sized>(&self, seq: &S) -> Res<usize, T::Error> {
        let n = seq.frame_count();
        if n == 0 || n > MAX_FRAMES {
            return Err(DriverError::InvalidArgument("frame count must be 1..=400"));
        }
        if n.div_ceil(PLANES) > cmd::MAX_IMAGE_INDEX as usize + 1 {
            return Err(DriverError::InvalidArgument("more images than the controller holds"));
        }
        for j in 0..n {
            let t = seq.timing(j);
            if t.exposure_us == 0 || t.exposure_us > cmd::MAX_U24 || t.dark_us > cmd::MAX_U24 {
                return Err(DriverError::InvalidArgument("exposure must be 1..2^24 us, dark time < 2^24 us"));
            }
        }
        Ok(n)
    }

    /// Upload image `k` (frames `24 k ..`) to every controller: the whole image, or the left half to
    /// the primary and the right half to the secondary.
    fn upload_image<S: PhaseSequence + ?Sized>(&mut self, seq: &S, k: usize, n: usize) -> Res<(), T::Error> {
        for controller in 0..self.config.controllers.count() {
            self.upload_part(seq, k, n, controller)?;
        }
        Ok(())
    }

    fn upload_part<S: PhaseSequence + ?Sized>(
        &mut self,
        seq: &S,
        k: usize,
        n: usize,
        controller: u16,
    ) -> Res<(), T::Error> {
        let (init, data) = if controller == 0 {
            (cmd::INIT_BMP_LOAD, cmd::BMP_LOAD)
        } else {
            (cmd::INIT_BMP_LOAD_SECONDARY, cmd::BMP_LOAD_SECONDARY)
        };
        let first = k * PLANES;
        let img = PlmImage::for_controller(self.config, seq, first, (n - first).min(PLANES), controller);
        let scratch = self.scratch.as_mut();
        let erle_len = erle::encoded_len(&img, scratch).map_err(|_| DriverError::ScratchTooSmall)?;
        let raw_len =
            raw::len(img.columns, img.config.mirror_height()).ok_or(DriverError::InvalidArgument("image too large"))?;
        let compressed = match self.options.upload {
            UploadForm::Smallest => erle_len < raw_len,
            UploadForm::Erle => true,
            UploadForm::Uncompressed => false,
        };
        let (len, header) = if compressed {
            (erle_len, ImageHeader::erle(img.columns, img.config.mirror_height(), erle_len))
        } else {
            (
                raw_len,
                ImageHeader {
                    width: img.columns,
                    height: img.config.mirror_height(),
                    byte_count: raw_len,
                    compression: COMPRESSION_NONE,
                },
            )
        };
        let total = len.checked_add(HEADER_LEN as u32).ok_or(DriverError::InvalidArgument("image too large"))?;
        self.write_inner(init, &cmd::init_bmp_load(k as u16, total))?;
        let _ = self.uploads.push(UploadRecord {
            image: k as u8,
            controller: controller as u8,
            compression: header.compression,
            bytes: len,
            erle_bytes: erle_len,
            raw_bytes: raw_len,
        });

        // Stream header + data in chunks of 504, each a 0x1A2B without reply.
        let timeout = self.options.timeout;
        let Self { transport, scratch, seq: seqno, .. } = self;
        let mut chunk = [0u8; 2 + cmd::MAX_IMAGE_CHUNK];
        let mut fill = 0usize;
        let mut flush = |chunk: &mut [u8; 2 + cmd::MAX_IMAGE_CHUNK], fill: usize| -> Res<(), T::Error> {
            chunk[..2].copy_from_slice(&(fill as u16).to_le_bytes());
            *seqno = seqno.wrapping_add(1);
            packet::encode(0, *seqno, data, &chunk[..2 + fill], |r| transport.write_report(r, timeout))
                .map(|_| ())
                .map_err(|e| match e {
                    Ok(_) => DriverError::InvalidArgument("image chunk longer than the command buffer"),
                    Err(e) => DriverError::Transport(e),
                })
        };
        let mut put = |bytes: &[u8]| -> Res<(), T::Error> {
            let mut rest = bytes;
            while !rest.is_empty() {
                let n = rest.len().min(cmd::MAX_IMAGE_CHUNK - fill);
                chunk[2 + fill..2 + fill + n].copy_from_slice(&rest[..n]);
                fill += n;
                rest = &rest[n..];
                if fill == cmd::MAX_IMAGE_CHUNK {
                    flush(&mut chunk, fill)?;
                    fill = 0;
                }
            }
            Ok(())
        };
        put(&header.to_bytes())?;
        let sent = if compressed {
            erle::encode(&img, scratch.as_mut(), &mut put)
        } else {
            raw::encode(&img, scratch.as_mut(), &mut put)
        };
        sent.map_err(|e| match e {
            EncodeError::ScratchTooSmall => DriverError::ScratchTooSmall,
            EncodeError::Sink(e) => e,
        })?;
        if fill > 0 {
            flush(&mut chunk, fill)?;
        }
        // The data chunks have no replies: ask whether the image was accepted.
        let mut b = [0u8; 1];
        let s = self.send(FLAG_READ | FLAG_REPLY, cmd::READ_ERROR_CODE, &[])?;
        let (h, got) = self.reply(s, &mut b)?;
        if h.is_error() || got == 0 {
            return Err(DriverError::Protocol("no error code after an image upload"));
        }
        if b[0] != 0 {
            return Err(self.device_error_with_code(data, b[0]));
        }
        Ok(())
    }

    fn device_error_with_code(&mut self, command: u16, code: u8) -> DriverError<T::Error> {
        match self.device_error(command) {
            DriverError::Device { description, .. } => DriverError::Device { command, code, description },
            e => e,
        }
    }

    /// Video-pattern mode, set once over USB: stop, video mode (0x1A1B = 0; the video source must then be
    /// locked), video-pattern mode (2), stop, one 0x1A34 per phase frame of a video frame (entry j shows bit
    /// plane j of the incoming 24-bit frame, [`video::lut_entry`]), 0x1A31 (repeat), start. `timings` holds
    /// 1..=24 frames whose exposures and dark times together fit `frame_period_us` (one video frame).
    /// From then on the frames arrive on the video port, packed by [`video::frame`].
    pub fn start_video_pattern(&mut self, timings: &[FrameTiming], frame_period_us: u32) -> Res<(), T::Error> {
        let n = timings.len();
        if n == 0 || n > PLANES {
            return Err(DriverError::InvalidArgument("a video frame carries 1..=24 phase frames"));
        }
        if timings.iter().any(|t| t.exposure_us == 0 || t.exposure_us > cmd::MAX_U24 || t.dark_us > cmd::MAX_U24) {
            return Err(DriverError::InvalidArgument("exposure must be 1..2^24 us, dark time < 2^24 us"));
        }
        if video::sequence_us(timings.iter().copied()) > frame_period_us as u64 {
            return Err(DriverError::InvalidArgument("the LUT's exposures and dark times exceed one video frame"));
        }
        self.guard(|d| {
            d.status = SlmStatus::Idle;
            d.write_inner(cmd::PATTERN_START_STOP, &[StartStop::Stop as u8])?;
            d.write_inner(cmd::DISPLAY_MODE, &[cmd::DisplayMode::Video as u8])?;
            d.write_inner(cmd::DISPLAY_MODE, &[cmd::DisplayMode::VideoPattern as u8])?;
            d.write_inner(cmd::PATTERN_START_STOP, &[StartStop::Stop as u8])?;
            for (j, t) in timings.iter().enumerate() {
                let e = video::lut_entry(j as u8, *t, d.options.trigger_out_2, d.options.wait_for_trigger && j == 0);
                d.write_inner(cmd::LUT_DEFINITION, &e.to_bytes())?;
            }
            d.write_inner(cmd::LUT_CONFIG, &cmd::lut_config(n as u16, 0))?;
            d.write_inner(cmd::PATTERN_START_STOP, &[StartStop::Start as u8])?;
            d.status = SlmStatus::Running { frames: n as u16 };
            Ok(())
        })
    }

    fn load_inner<S: PhaseSequence + ?Sized>(&mut self, seq: &S) -> Res<(), T::Error> {
        let n = self.check_sequence(seq)?;
        self.status = SlmStatus::Idle;
        self.uploads.clear();
        // Clear any stale error code before we rely on it after each upload.
        let _ = self.raw_read(cmd::READ_ERROR_CODE, &[], &mut [0u8; 1]);
        self.write_inner(cmd::PATTERN_START_STOP, &[StartStop::Stop as u8])?;
        self.write_inner(cmd::DISPLAY_MODE, &[cmd::DisplayMode::OnTheFly as u8])?;
        self.write_inner(cmd::PATTERN_START_STOP, &[StartStop::Stop as u8])?;
        for j in 0..n {
            let e = self.lut_entry(seq, j);
            self.write_inner(cmd::LUT_DEFINITION, &e.to_bytes())?;
        }
        self.write_inner(cmd::LUT_CONFIG, &cmd::lut_config(n as u16, 0))?;
        for k in (0..n.div_ceil(PLANES)).rev() {
            self.upload_image(seq, k, n)?;
        }
        self.write_inner(cmd::LUT_CONFIG, &cmd::lut_config(n as u16, 0))?;
        self.status = SlmStatus::Loaded { frames: n as u16 };
        Ok(())
    }
}

impl<T: Transport, B: AsMut<[u32]>> Slm for Dlpc900<T, B> {
    type Error = DriverError<T::Error>;

    fn geometry(&self) -> Geometry {
        self.config.geometry()
    }

    fn phase_levels(&self, wavelength_nm: u32) -> Result<PhaseLevels, ErrorKind> {
        self.config.phase_levels(wavelength_nm)
    }

    fn load<S: PhaseSequence>(&mut self, seq: &S) -> Result<(), Self::Error> {
        self.guard(|d| d.load_inner(seq))
    }

    fn start(&mut self) -> Result<(), Self::Error> {
        let frames = match self.status {
            SlmStatus::Loaded { frames } | SlmStatus::Running { frames } => frames,
            SlmStatus::Idle => return Err(DriverError::InvalidState("nothing loaded")),
        };
        self.write(cmd::PATTERN_START_STOP, &[StartStop::Start as u8])?;
        self.status = SlmStatus::Running { frames };
        Ok(())
    }

    fn stop(&mut self) -> Result<(), Self::Error> {
        self.write(cmd::PATTERN_START_STOP, &[StartStop::Stop as u8])?;
        if let SlmStatus::Running { frames } = self.status {
            self.status = SlmStatus::Loaded { frames };
        }
        Ok(())
    }

    fn status(&mut self) -> Result<SlmStatus, Self::Error> {
        self.main_status()?;
        Ok(self.status)
    }
}
