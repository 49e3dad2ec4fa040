//! An emulated DLPC900 driving a TI PLM, behind [`Transport`] (feature `std`).
//!
//! It reassembles reports into messages, enforces the protocol rules we know from TI's guide
//! (512-byte command buffer, stop before reconfiguring, image indices 0..=17, a LUT that refers
//! only to loaded images, chunks of at most 504 bytes that add up to the announced size, a header
//! that matches the PLM), decodes uploaded images (header + ERLE) and can give the phase frames
//! back. A refused command sets the error code and description (0x0100/0x0101) and, if the host
//! asked for a reply, answers with the error bit set.
//!
//! What the real controller answers to a successful write with the reply bit set is not
//! documented; the emulator answers `[flags, seq, 0, 0]`. Every input is untrusted: nothing here
//! panics on any sequence of reports.
//!
//! Fault injection ([`Emulator::drop_write`], [`Emulator::fail_next_read`],
//! [`Emulator::fail_command`], [`Emulator::disconnect_after_writes`], and [`Emulator::inject`] for any
//! [`Fault`] at any write report) lets tests check that the driver reports clear errors, that the
//! lasers end dark and that a retry succeeds.

use super::Transport;
use crate::dlpc900::commands::{self as cmd, DisplayMode, LutEntry, code};
use crate::dlpc900::erle;
use crate::dlpc900::header::{COMPRESSION_ERLE, COMPRESSION_NONE, HEADER_LEN, ImageHeader};
use crate::dlpc900::info::{DmdType, FIRMWARE_TYPE, FirmwareType, GET_VERSION, TAG_LEN, Version, Versions};
use crate::dlpc900::packet::{self, FLAG_ERROR, FLAG_READ, FLAG_REPLY, Message, Reassembler, Report};
use crate::dlpc900::planes::{self, PLANES};
use crate::dlpc900::plm::{Controllers, ELECTRODE_LAYOUT, PlmConfig, STATE_OF_CODE};
use crate::dlpc900::raw;
use crate::error::{Error, ErrorKind};
use crate::slm::{Colour, FrameTiming};
use core::time::Duration;
use std::collections::{BTreeMap, VecDeque};
use std::string::String;
use std::vec::Vec;

/// Errors the emulated transport returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EmuError {
    /// The kind.
    pub kind: ErrorKind,
    /// What happened.
    pub what: &'static str,
}

impl Error for EmuError {
    fn kind(&self) -> ErrorKind {
        self.kind
    }
}

impl core::fmt::Display for EmuError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} ({})", self.what, self.kind)
    }
}

/// A fault for the next read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadFault {
    /// The reply is lost and the read times out.
    Timeout,
    /// The report arrives short (a protocol error; the reply is lost).
    Truncated,
}

/// A fault scheduled at one write report ([`Emulator::inject`]): the kinds a USB link to a DLPC900 has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// That report is lost on the way (the write itself succeeds).
    DropWrite,
    /// The first read after that report times out (its reply is lost).
    Timeout,
    /// The first read after that report comes back short (a protocol error; the reply is lost).
    Truncated,
    /// The first complete message from that report on is refused with this error code.
    DeviceError(u8),
    /// The device is unplugged at that report and stays away (until [`Emulator::reconnect`]).
    Disconnect,
    /// The device drops off the bus at that report (the write fails as disconnected) and comes straight
    /// back powered on, with nothing loaded (a brown-out or a USB re-enumeration).
    Reconnect,
}

impl Fault {
    /// Every kind, with error code 2 ("device failure") for the device error.
    pub const ALL: [Fault; 6] = [
        Fault::DropWrite,
        Fault::Timeout,
        Fault::Truncated,
        Fault::DeviceError(2),
        Fault::Disconnect,
        Fault::Reconnect,
    ];

    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Fault::DropWrite => "dropped write",
            Fault::Timeout => "timeout",
            Fault::Truncated => "truncated read",
            Fault::DeviceError(_) => "device error",
            Fault::Disconnect => "disconnect",
            Fault::Reconnect => "reconnect",
        }
    }

    /// Whether an error of `kind` is a fitting report of this fault: a lost report surfaces as the
    /// timeout of its reply, or as the device's refusal of the message it broke (read back as a protocol
    /// error when the driver asks for the error code); an unplug, or a re-enumeration, as disconnected.
    pub fn fits(self, kind: ErrorKind) -> bool {
        match self {
            Fault::DropWrite => matches!(kind, ErrorKind::Timeout | ErrorKind::Device | ErrorKind::Protocol),
            Fault::Timeout => kind == ErrorKind::Timeout,
            Fault::Truncated => kind == ErrorKind::Protocol,
            Fault::DeviceError(_) => matches!(kind, ErrorKind::Device | ErrorKind::Protocol),
            Fault::Disconnect | Fault::Reconnect => kind == ErrorKind::Disconnected,
        }
    }
}

/// How each try of a fault sweep ended, counted per fault and phase: the table of outcomes in docs/HAL.md.
#[derive(Clone, Debug, Default)]
pub struct FaultTable {
    /// (index into [`Fault::ALL`], phase) -> outcome -> tries.
    outcomes: BTreeMap<(usize, usize), BTreeMap<String, usize>>,
}

impl FaultTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts one try of `Fault::ALL[fault]` injected in `phase` that ended as `outcome` (starting with
    /// "ok" when the fault was absorbed).
    pub fn record(&mut self, fault: usize, phase: usize, outcome: String) {
        *self.outcomes.entry((fault, phase)).or_default().entry(outcome).or_default() += 1;
    }

    /// Tries counted.
    pub fn tries(&self) -> usize {
        self.outcomes.values().flat_map(|o| o.values()).sum()
    }

    /// Panics if a disconnect was ever absorbed: the write it hits fails.
    pub fn assert_disconnect_never_absorbed(&self) {
        for (&(fault, _), outcomes) in &self.outcomes {
            if matches!(Fault::ALL[fault], Fault::Disconnect) {
                assert!(!outcomes.keys().any(|k| k.starts_with("ok")), "{outcomes:?}");
            }
        }
    }

    /// The table as Markdown, a row per fault and phase (named by `phases`): tries and how each ended.
    pub fn markdown(&self, phases: &[&str]) -> String {
        let mut out = String::from("| fault | phase | tried | how each ended |\n|---|---|---|---|\n");
        for (&(fault, phase), outcomes) in &self.outcomes {
            let n: usize = outcomes.values().sum();
            let how: Vec<String> = outcomes.iter().map(|(k, c)| std::format!("{c} {k}")).collect();
            out += &std::format!("| {} | {} | {n} | {} |\n", Fault::ALL[fault].name(), phases[phase], how.join("; "));
        }
        out
    }
}

/// What the emulated controller's video port is locked to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VideoSource {
    /// Pixels per line.
    pub width: u16,
    /// Lines.
    pub height: u16,
    /// Frame period, µs (16 666 at 60 Hz).
    pub period_us: u32,
}

/// A decoded phase frame as the device would show it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShownFrame {
    /// Colour, exposure and dark time from the LUT entry.
    pub timing: FrameTiming,
    /// Phase levels, row-major, width × height phase pixels.
    pub levels: Vec<u8>,
}

/// One image part the emulator accepted (decoded and stored).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Received {
    /// Image index.
    pub index: u16,
    /// 0 primary, 1 secondary.
    pub controller: u16,
    /// The header's compression byte (0 none, 2 enhanced RLE).
    pub compression: u8,
    /// Bytes announced by 0x1A2A/0x1A2C (header included).
    pub total: u32,
}

struct Upload {
    controller: u16,
    index: u16,
    total: u32,
    data: Vec<u8>,
}

/// Device state that a power cycle resets.
struct State {
    mode: DisplayMode,
    running: bool,
    lut: Vec<Option<LutEntry>>,
    lut_len: u16,
    images: Vec<Option<Vec<u32>>>,
    /// On a dual-controller board, the halves received so far per image index (left, right); an image
    /// is loaded once both are.
    halves: Vec<[Option<Vec<u32>>; 2]>,
    upload: Option<Upload>,
    error_code: u8,
    error_text: &'static str,
}

impl State {
    fn power_on() -> Self {
        Self {
            mode: DisplayMode::Video,
            running: false,
            lut: std::vec![None; cmd::MAX_LUT_ENTRIES as usize],
            lut_len: 0,
            images: (0..=cmd::MAX_IMAGE_INDEX).map(|_| None).collect(),
            halves: (0..=cmd::MAX_IMAGE_INDEX).map(|_| [None, None]).collect(),
            upload: None,
            error_code: 0,
            error_text: "no error",
        }
    }
}

/// The emulated controller.
pub struct Emulator {
    config: PlmConfig,
    reasm: Reassembler,
    replies: VecDeque<Report>,
    state: State,
    connected: bool,
    writes: u64,
    drop_at: Vec<u64>,
    disconnect_at: Option<u64>,
    read_faults: VecDeque<ReadFault>,
    fail_commands: Vec<(u16, u8)>,
    reply_overrides: Vec<(u16, Vec<u8>)>,
    commands_seen: Vec<u16>,
    received: Vec<Received>,
    scheduled: Vec<(u64, Fault)>,
    fail_next_message: Option<u8>,
    video_source: Option<VideoSource>,
    video_frames: u64,
}

/// What the emulator answers to 0x0205: fake values, not a real firmware's (app 0.0.1, the rest
/// 0.0.0). Serialised with the documented layout (four u32, patch/minor/major).
pub const FAKE_VERSIONS: Versions = Versions {
    app: Version { major: 0, minor: 0, patch: 1 },
    api: Version { major: 0, minor: 0, patch: 0 },
    software_config: Version { major: 0, minor: 0, patch: 0 },
    sequence_config: Version { major: 0, minor: 0, patch: 0 },
};

/// What the emulator answers to 0x0206: type 3 (DLP670S, the PLM's firmware per the notes) and
/// the tag "rph-emulator" padded with NULs to 32 bytes. Fake, not a real firmware's tag.
pub const FAKE_FIRMWARE_TYPE: FirmwareType = FirmwareType { dmd: DmdType::Dlp670s, tag: fake_tag() };

const fn fake_tag() -> [u8; TAG_LEN] {
    let name = b"rph-emulator";
    let mut t = [0u8; TAG_LEN];
    let mut i = 0;
    while i < name.len() {
        t[i] = name[i];
        i += 1;
    }
    t
}

type Refusal = (u8, &'static str);

impl Emulator {
    /// A controller with a PLM of `config`, powered on, in video mode.
    pub fn new(config: PlmConfig) -> Self {
        Self {
            config,
            reasm: Reassembler::new(),
            replies: VecDeque::new(),
            state: State::power_on(),
            connected: true,
            writes: 0,
            drop_at: Vec::new(),
            disconnect_at: None,
            read_faults: VecDeque::new(),
            fail_commands: Vec::new(),
            reply_overrides: Vec::new(),
            commands_seen: Vec::new(),
            received: Vec::new(),
            scheduled: Vec::new(),
            fail_next_message: None,
            video_source: None,
            video_frames: 0,
        }
    }

    /// Lose the `n`-th write report from now (0 = the next one).
    pub fn drop_write(&mut self, n: u64) {
        self.drop_at.push(self.writes + n);
    }

    /// Schedule `fault` at the `n`-th write report from now (0 = the next one).
    pub fn inject(&mut self, n: u64, fault: Fault) {
        match fault {
            Fault::DropWrite => self.drop_write(n),
            Fault::Disconnect => self.disconnect_after_writes(n),
            f => self.scheduled.push((self.writes + n, f)),
        }
    }

    /// Plug a video source into the video port (`None` unplugs it). The sync locks at once.
    pub fn set_video_source(&mut self, source: Option<VideoSource>) {
        self.video_source = source;
    }

    /// Video frames shown so far.
    pub fn video_frames(&self) -> u64 {
        self.video_frames
    }

    /// A 24-bit frame (`R, G, B` bytes, rows top first) arrives on the video port. In video-pattern mode,
    /// running, with a frame of the board's mirror size from the locked source, it is shown: the phase
    /// frames the LUT takes from its bit planes are returned, decoded back to levels. Anything else is an
    /// error (the real controller would show nothing or something else).
    pub fn present_video_frame(&mut self, width: u16, height: u16, rgb: &[u8]) -> Result<Vec<ShownFrame>, EmuError> {
        self.check_link()?;
        let refuse = |kind, what| Err(EmuError { kind, what });
        let (mw, mh) = (self.config.mirror_width(), self.config.mirror_height());
        match self.video_source {
            Some(s) if (s.width, s.height) == (width, height) => {}
            _ => return refuse(ErrorKind::InvalidArgument, "frame is not the locked video source's size"),
        }
        if (width, height) != (mw, mh) {
            return refuse(ErrorKind::InvalidArgument, "video frame is not the board's mirror size");
        }
        if rgb.len() != 3 * width as usize * height as usize {
            return refuse(ErrorKind::InvalidArgument, "video frame is not 3 bytes per pixel");
        }
        if self.state.mode != DisplayMode::VideoPattern || !self.state.running {
            return refuse(ErrorKind::InvalidState, "not running in video-pattern mode");
        }
        let words: Vec<u32> = rgb.chunks_exact(3).map(|c| planes::video_to_pixel([c[0], c[1], c[2]])).collect();
        let levels = self.decode_levels(&words);
        let mut out = Vec::with_capacity(self.state.lut_len as usize);
        for e in self.state.lut[..self.state.lut_len as usize].iter() {
            let e = e.ok_or(EmuError { kind: ErrorKind::InvalidState, what: "LUT entry undefined" })?;
            let colour = match e.leds {
                cmd::Leds::RED => Colour::Red,
                cmd::Leds::GREEN => Colour::Green,
                cmd::Leds::BLUE => Colour::Blue,
                _ => return refuse(ErrorKind::InvalidState, "LUT entry lights no single colour"),
            };
            let b = e.bit_position as usize;
            out.push(ShownFrame {
                timing: FrameTiming { colour, exposure_us: e.exposure_us, dark_us: e.dark_us },
                levels: levels.iter().map(|l| l[b.min(PLANES - 1)]).collect(),
            });
        }
        self.video_frames += 1;
        Ok(out)
    }

    /// Write reports received so far (lost ones included).
    pub fn writes(&self) -> u64 {
        self.writes
    }

    /// Unplug after `n` more write reports.
    pub fn disconnect_after_writes(&mut self, n: u64) {
        self.disconnect_at = Some(self.writes + n);
    }

    /// Fail the next read.
    pub fn fail_next_read(&mut self, f: ReadFault) {
        self.read_faults.push_back(f);
    }

    /// Refuse the next `command` with error `code`.
    pub fn fail_command(&mut self, command: u16, code: u8) {
        self.fail_commands.push((command, code));
    }

    /// Answer the next read of `command` with `bytes` (e.g. a short or garbage reply).
    pub fn override_next_reply(&mut self, command: u16, bytes: &[u8]) {
        self.reply_overrides.push((command, bytes.to_vec()));
    }

    /// Plug back in: the device powers up again, with nothing loaded.
    pub fn reconnect(&mut self) {
        self.connected = true;
        self.disconnect_at = None;
        self.reasm.reset();
        self.replies.clear();
        self.state = State::power_on();
    }

    /// Whether it is plugged in.
    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// Whether a sequence is being shown.
    pub fn is_running(&self) -> bool {
        self.state.running
    }

    /// Current display mode.
    pub fn mode(&self) -> DisplayMode {
        self.state.mode
    }

    /// Every command received (complete messages), in order.
    pub fn commands_seen(&self) -> &[u16] {
        &self.commands_seen
    }

    /// Every image part accepted since creation, in order (survives reconnects).
    pub fn received(&self) -> &[Received] {
        &self.received
    }

    /// The last error code (as 0x0100 would return it, without clearing it).
    pub fn error_code(&self) -> u8 {
        self.state.error_code
    }

    /// The image at `index`, decoded to pixel words.
    pub fn image(&self, index: usize) -> Option<&[u32]> {
        self.state.images.get(index)?.as_deref()
    }

    /// The frames the configured LUT would show, decoded back to phase levels.
    pub fn frames(&self) -> Option<Vec<ShownFrame>> {
        let mut cache: Vec<Option<Vec<[u8; PLANES]>>> = (0..self.state.images.len()).map(|_| None).collect();
        let mut out = Vec::new();
        for j in 0..self.state.lut_len as usize {
            let e = (*self.state.lut.get(j)?)?;
            let k = e.image_index as usize;
            if cache.get(k)?.is_none() {
                cache[k] = Some(self.decode_levels(self.image(k)?));
            }
            let levels_all = cache[k].as_ref()?;
            let b = e.bit_position as usize;
            let levels = levels_all.iter().map(|l| l[b.min(PLANES - 1)]).collect::<Vec<u8>>();
            let colour = match e.leds {
                cmd::Leds::RED => Colour::Red,
                cmd::Leds::GREEN => Colour::Green,
                cmd::Leds::BLUE => Colour::Blue,
                _ => return None,
            };
            out.push(ShownFrame {
                timing: FrameTiming { colour, exposure_us: e.exposure_us, dark_us: e.dark_us },
                levels,
            });
        }
        Some(out)
    }

    /// Levels of all 24 planes of one mirror image, per phase pixel.
    fn decode_levels(&self, px: &[u32]) -> Vec<[u8; PLANES]> {
        let c = &self.config;
        let (w, h, mw) = (c.width as usize, c.height as usize, c.mirror_width() as usize);
        let mut out = std::vec![[0u8; PLANES]; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut codes = [0u8; PLANES];
                for (sub, layout) in ELECTRODE_LAYOUT.iter().enumerate() {
                    for (cell, &bit) in layout.iter().enumerate() {
                        let col = 2 * x + cell;
                        let col = if c.flip_horizontal { mw - 1 - col } else { col };
                        let word = px.get((2 * y + sub) * mw + col).copied().unwrap_or(0);
                        for (p, code) in codes.iter_mut().enumerate() {
                            *code |= (((word >> p) & 1) as u8) << bit;
                        }
                    }
                }
                for (p, code) in codes.iter().enumerate() {
                    out[y * w + x][p] = STATE_OF_CODE[(*code & 0x0F) as usize];
                }
            }
        }
        out
    }

    fn reply(&mut self, flags: u8, seq: u8, data: &[u8]) {
        let q = &mut self.replies;
        let _ = packet::encode_reply::<()>(flags, seq, data, |r| {
            q.push_back(*r);
            Ok(())
        });
    }

    fn handle(&mut self, flags: u8, seq: u8, command: u16, data: &[u8]) {
        self.commands_seen.push(command);
        let wants_reply = flags & FLAG_REPLY != 0;
        let injected = self.fail_commands.iter().position(|&(c, _)| c == command);
        let result = match injected {
            _ if self.fail_next_message.is_some() => {
                let c = self.fail_next_message.take().unwrap_or(2);
                Err((c, "injected failure"))
            }
            Some(i) => {
                let (_, c) = self.fail_commands.remove(i);
                Err((c, "injected failure"))
            }
            None if flags & FLAG_READ != 0 => self.read(command, data),
            None => self.write(command, data).map(|()| Vec::new()),
        };
        match result {
            Ok(bytes) => {
                if wants_reply {
                    self.reply(flags & (FLAG_READ | FLAG_REPLY), seq, &bytes);
                }
            }
            Err((c, text)) => {
                self.state.error_code = c;
                self.state.error_text = text;
                if wants_reply {
                    self.reply((flags & (FLAG_READ | FLAG_REPLY)) | FLAG_ERROR, seq, &[]);
                }
            }
        }
    }

    fn read(&mut self, command: u16, _data: &[u8]) -> Result<Vec<u8>, Refusal> {
        if let Some(i) = self.reply_overrides.iter().position(|(c, _)| *c == command) {
            return Ok(self.reply_overrides.remove(i).1);
        }
        Ok(match command {
            cmd::READ_ERROR_CODE => {
                let c = self.state.error_code;
                self.state.error_code = 0;
                std::vec![c]
            }
            cmd::READ_ERROR_DESCRIPTION => {
                let mut v = self.state.error_text.as_bytes().to_vec();
                v.truncate(127);
                v.push(0);
                v
            }
            cmd::HW_STATUS => std::vec![0x01],
            cmd::SYSTEM_STATUS => std::vec![0x01],
            cmd::MAIN_STATUS => std::vec![(self.state.running as u8) << 2 | 0x01],
            cmd::DISPLAY_MODE => std::vec![self.state.mode as u8],
            GET_VERSION => FAKE_VERSIONS.to_bytes().to_vec(),
            FIRMWARE_TYPE => FAKE_FIRMWARE_TYPE.to_bytes().to_vec(),
            _ => return Err((code::INVALID_COMMAND, "invalid command number")),
        })
    }

    fn stopped(&self) -> Result<(), Refusal> {
        if self.state.running { Err((code::NOT_ALLOWED, "stop the sequence before reconfiguring")) } else { Ok(()) }
    }

    fn len(data: &[u8], n: usize) -> Result<(), Refusal> {
        if data.len() == n { Ok(()) } else { Err((code::INVALID_PARAMETER, "wrong payload length")) }
    }

    fn delays_ok(data: &[u8]) -> Result<(), Refusal> {
        Self::len(data, 5)?;
        let r = i16::from_le_bytes([data[1], data[2]]);
        let f = i16::from_le_bytes([data[3], data[4]]);
        if cmd::EDGE_DELAY_RANGE_US.contains(&r) && cmd::EDGE_DELAY_RANGE_US.contains(&f) {
            Ok(())
        } else {
            Err((13, "signal delay parameter is out of range"))
        }
    }

    fn write(&mut self, command: u16, data: &[u8]) -> Result<(), Refusal> {
        match command {
            cmd::DISPLAY_MODE => {
                Self::len(data, 1)?;
                self.stopped()?;
                let mode =
                    DisplayMode::from_u8(data[0]).ok_or((code::INVALID_PARAMETER, "display mode must be 0..=3"))?;
                if mode == DisplayMode::VideoPattern {
                    if self.state.mode != DisplayMode::Video {
                        return Err((code::NOT_ALLOWED, "video-pattern mode only from video mode"));
                    }
                    let (mw, mh) = (self.config.mirror_width(), self.config.mirror_height());
                    match self.video_source {
                        None => return Err((code::NOT_ALLOWED, "video-pattern mode needs a locked video source")),
                        Some(s) if (s.width, s.height) != (mw, mh) => {
                            return Err((code::INVALID_PARAMETER, "video source is not the board's mirror size"));
                        }
                        Some(_) => {}
                    }
                }
                self.state.mode = mode;
            }
            cmd::PATTERN_START_STOP => {
                Self::len(data, 1)?;
                match data[0] {
                    0 | 1 => self.state.running = false,
                    2 => {
                        self.check_lut_for_start()?;
                        self.state.running = true;
                    }
                    _ => return Err((code::INVALID_PARAMETER, "start/stop must be 0, 1 or 2")),
                }
            }
            cmd::LUT_DEFINITION => {
                Self::len(data, 12)?;
                self.stopped()?;
                if self.state.mode == DisplayMode::Video {
                    return Err((code::NOT_ALLOWED, "LUT definition in video mode"));
                }
                let e = LutEntry::from_bytes(data).ok_or((code::INVALID_PARAMETER, "LUT entry"))?;
                if e.index >= cmd::MAX_LUT_ENTRIES {
                    return Err((15, "pattern number is out of range"));
                }
                if e.exposure_us == 0 {
                    return Err((14, "pattern exposure time is out of range"));
                }
                if e.bit_position as usize + e.bit_depth as usize > PLANES {
                    return Err((10, "pattern bit number out of range"));
                }
                self.state.lut[e.index as usize] = Some(e);
            }
            cmd::LUT_CONFIG => {
                Self::len(data, 6)?;
                self.stopped()?;
                let n = u16::from_le_bytes([data[0], data[1]]) & 0x07FF;
                if n == 0 || n > cmd::MAX_LUT_ENTRIES {
                    return Err((code::INVALID_PARAMETER, "number of LUT entries must be 1..=400"));
                }
                if self.state.lut[..n as usize].iter().any(|e| e.is_none()) {
                    return Err((code::INVALID_PATTERN, "LUT configuration names undefined entries"));
                }
                self.state.lut_len = n;
            }
            cmd::INIT_BMP_LOAD | cmd::INIT_BMP_LOAD_SECONDARY => {
                let controller = self.controller_of(command)?;
                Self::len(data, 6)?;
                self.stopped()?;
                if self.state.mode != DisplayMode::OnTheFly {
                    return Err((code::NOT_ALLOWED, "image load outside on-the-fly mode"));
                }
                let index = u16::from_le_bytes([data[0], data[1]]);
                if index > cmd::MAX_IMAGE_INDEX {
                    return Err((17, "pattern image memory address is out of range"));
                }
                let total = u32::from_le_bytes([data[2], data[3], data[4], data[5]]);
                let (mw, mh) = (self.config.controller_width() as u64, self.config.mirror_height() as u64);
                // Worst case ERLE: 4 bytes per pixel plus codes; anything larger cannot be an image.
                let limit = HEADER_LEN as u64 + 3 + mh * (mw * 3 + 3 * mw.div_ceil(erle::MAX_COUNT as u64) + 3);
                if (total as usize) < HEADER_LEN + 3 || total as u64 > limit {
                    return Err((code::OUT_OF_RESOURCE, "image size out of range"));
                }
                self.state.images[index as usize] = None;
                self.state.halves[index as usize][controller as usize] = None;
                self.state.upload = Some(Upload { controller, index, total, data: Vec::with_capacity(total as usize) });
            }
            cmd::BMP_LOAD | cmd::BMP_LOAD_SECONDARY => {
                let controller = self.controller_of(command)?;
                if data.len() < 2 {
                    return Err((code::INVALID_PARAMETER, "image chunk without a count"));
                }
                let n = (u16::from_le_bytes([data[0], data[1]]) & 0x03FF) as usize;
                if n > cmd::MAX_IMAGE_CHUNK || n != data.len() - 2 {
                    return Err((code::INVALID_PARAMETER, "image chunk count does not match its length"));
                }
                let Some(up) = self.state.upload.as_mut() else {
                    return Err((code::NOT_ALLOWED, "image data without an image load initialisation"));
                };
                if up.controller != controller {
                    self.state.upload = None;
                    return Err((code::NOT_ALLOWED, "image data for the other controller"));
                }
                if up.data.len() + n > up.total as usize {
                    self.state.upload = None;
                    return Err((code::INVALID_PARAMETER, "more image data than announced"));
                }
                up.data.extend_from_slice(&data[2..]);
                if up.data.len() == up.total as usize {
                    let up = self.state.upload.take().ok_or((255, "internal error"))?;
                    let part = self.decode_upload(&up.data)?;
                    let compression = up.data.get(25).copied().unwrap_or(0xFF);
                    self.received.push(Received {
                        index: up.index,
                        controller: up.controller,
                        compression,
                        total: up.total,
                    });
                    self.store_part(up.index as usize, up.controller as usize, part);
                }
            }
            cmd::TRIGGER_IN_1 => Self::len(data, 3)?,
            cmd::TRIGGER_IN_2 | cmd::LED_ENABLE => Self::len(data, 1)?,
            cmd::TRIGGER_OUT_1
            | cmd::TRIGGER_OUT_2
            | cmd::RED_LED_DELAY
            | cmd::GREEN_LED_DELAY
            | cmd::BLUE_LED_DELAY => Self::delays_ok(data)?,
            _ => return Err((code::INVALID_COMMAND, "invalid command number")),
        }
        Ok(())
    }

    fn decode_upload(&self, bytes: &[u8]) -> Result<Vec<u32>, Refusal> {
        let h = ImageHeader::parse(bytes).map_err(|_| (code::INVALID_COMPRESSION, "bad image header"))?;
        if h.width != self.config.controller_width() || h.height != self.config.mirror_height() {
            return Err((code::INVALID_PARAMETER, "image size does not match the DMD"));
        }
        if h.byte_count as usize + HEADER_LEN != bytes.len() {
            return Err((code::INVALID_PARAMETER, "header byte count does not match the load size"));
        }
        let mut px = std::vec![0u32; h.width as usize * h.height as usize];
        match h.compression {
            COMPRESSION_ERLE => {
                let used = erle::decode(&bytes[HEADER_LEN..], h.width, h.height, &mut px)
                    .map_err(|_| (code::INVALID_COMPRESSION, "image data does not decode"))?;
                if used != h.byte_count as usize {
                    return Err((code::INVALID_COMPRESSION, "data after the end-of-image code"));
                }
            }
            COMPRESSION_NONE => raw::decode(&bytes[HEADER_LEN..], h.width, h.height, &mut px)
                .map_err(|_| (code::INVALID_PARAMETER, "uncompressed image is not 3 bytes per pixel"))?,
            _ => return Err((code::INVALID_COMPRESSION, "only uncompressed and enhanced RLE are emulated")),
        }
        Ok(px)
    }

    /// Which controller a load command addresses: 0 primary, 1 secondary (refused on a single board).
    fn controller_of(&self, command: u16) -> Result<u16, Refusal> {
        match command {
            cmd::INIT_BMP_LOAD_SECONDARY | cmd::BMP_LOAD_SECONDARY
                if self.config.controllers == Controllers::Single =>
            {
                Err((code::INVALID_COMMAND, "no secondary controller on this board"))
            }
            cmd::INIT_BMP_LOAD_SECONDARY | cmd::BMP_LOAD_SECONDARY => Ok(1),
            _ => Ok(0),
        }
    }

    /// Keep a decoded part; on a dual board stitch the halves into one image once both are in.
    fn store_part(&mut self, index: usize, controller: usize, part: Vec<u32>) {
        if self.config.controllers == Controllers::Single {
            self.state.images[index] = Some(part);
            return;
        }
        self.state.halves[index][controller] = Some(part);
        if let [Some(left), Some(right)] = &self.state.halves[index] {
            let half = self.config.controller_width() as usize;
            let mut img = Vec::with_capacity(2 * left.len());
            for (l, r) in left.chunks(half).zip(right.chunks(half)) {
                img.extend_from_slice(l);
                img.extend_from_slice(r);
            }
            self.state.images[index] = Some(img);
        }
    }

    fn check_lut_for_start(&self) -> Result<(), Refusal> {
        if self.state.mode == DisplayMode::Video {
            return Err((code::NOT_ALLOWED, "start in video mode"));
        }
        if self.state.lut_len == 0 {
            return Err((code::INVALID_PATTERN, "no LUT configured"));
        }
        if self.state.upload.is_some() {
            return Err((code::NOT_ALLOWED, "image upload in progress"));
        }
        let mut total_us = 0u64;
        for e in self.state.lut[..self.state.lut_len as usize].iter() {
            let e = e.ok_or((code::INVALID_PATTERN, "LUT entry undefined"))?;
            if self.state.mode == DisplayMode::OnTheFly && self.image(e.image_index as usize).is_none() {
                return Err((code::NOT_PRESENT, "LUT refers to an image that is not loaded"));
            }
            total_us += e.exposure_us as u64 + e.dark_us as u64;
        }
        if self.state.mode == DisplayMode::VideoPattern {
            let source = self.video_source.ok_or((code::NOT_ALLOWED, "no video source"))?;
            if total_us > source.period_us as u64 {
                return Err((14, "the LUT's exposures and dark times exceed one video frame"));
            }
        }
        Ok(())
    }

    fn check_link(&self) -> Result<(), EmuError> {
        if self.connected { Ok(()) } else { Err(EmuError { kind: ErrorKind::Disconnected, what: "device unplugged" }) }
    }
}

impl Transport for Emulator {
    type Error = EmuError;

    fn write_report(&mut self, report: &Report, _timeout: Duration) -> Result<(), EmuError> {
        if self.disconnect_at == Some(self.writes) {
            self.connected = false;
        }
        self.check_link()?;
        let n = self.writes;
        self.writes += 1;
        while let Some(i) = self.scheduled.iter().position(|&(at, _)| at == n) {
            match self.scheduled.remove(i).1 {
                Fault::Timeout => self.read_faults.push_back(ReadFault::Timeout),
                Fault::Truncated => self.read_faults.push_back(ReadFault::Truncated),
                Fault::DeviceError(c) => self.fail_next_message = Some(c),
                Fault::Reconnect => {
                    self.reasm.reset();
                    self.replies.clear();
                    self.read_faults.clear();
                    self.state = State::power_on();
                    return Err(EmuError {
                        kind: ErrorKind::Disconnected,
                        what: "device dropped off the bus (re-enumerated)",
                    });
                }
                Fault::DropWrite | Fault::Disconnect => {}
            }
        }
        if let Some(i) = self.drop_at.iter().position(|&d| d == n) {
            self.drop_at.remove(i);
            return Ok(());
        }
        if !self.reasm.in_progress() && report.iter().any(|&b| b != 0) {
            // One command buffer for requests and replies: a new command overwrites an unread reply.
            self.replies.clear();
        }
        let (flags, seq) = (report[0], report[1]);
        match self.reasm.push(report) {
            Ok(Some(Message { flags, seq, command, data })) => {
                let data: Vec<u8> = data.to_vec();
                self.handle(flags, seq, command, &data);
            }
            Ok(None) => {}
            Err(_) => {
                self.state.error_code = code::INVALID_PARAMETER;
                self.state.error_text = "message does not fit the 512-byte command buffer";
                if flags & FLAG_REPLY != 0 {
                    self.reply((flags & (FLAG_READ | FLAG_REPLY)) | FLAG_ERROR, seq, &[]);
                }
            }
        }
        Ok(())
    }

    fn read_report(&mut self, _timeout: Duration) -> Result<Report, EmuError> {
        self.check_link()?;
        match self.read_faults.pop_front() {
            Some(ReadFault::Timeout) => {
                self.replies.pop_front();
                Err(EmuError { kind: ErrorKind::Timeout, what: "no report in time (injected)" })
            }
            Some(ReadFault::Truncated) => {
                self.replies.pop_front();
                Err(EmuError { kind: ErrorKind::Protocol, what: "short report (injected)" })
            }
            None => self.replies.pop_front().ok_or(EmuError { kind: ErrorKind::Timeout, what: "no report in time" }),
        }
    }
}

/// A description of the emulator's last refusal, for logs.
pub fn describe(code: u8) -> String {
    std::format!("{code}: {}", cmd::error_code_text(code))
}
