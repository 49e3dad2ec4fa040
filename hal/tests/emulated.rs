//! The driver against the emulated DLPC900: phase frames in, decoded frames out, and the faults
//! a USB link has. Needs the `std` feature (the emulator allocates).
#![cfg(feature = "std")]

use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::commands::{self as cmd};
use rph_hal::dlpc900::driver::{DriverError, Options};
use rph_hal::dlpc900::plm::{Controllers, PlmConfig};
use rph_hal::laser::Permille;
use rph_hal::laser::mock::MockLasers;
use rph_hal::laser::sequencer::{show, stop_show};
use rph_hal::transport::Transport;
use rph_hal::transport::emulator::{Emulator, ReadFault};
use rph_hal::{Colour, Error, ErrorKind, FrameTiming, PhaseSequence, Slm, SlmStatus};

/// T frames per colour, red block first, levels from a cheap hash (incompressible, worst case).
struct Frames {
    w: u16,
    h: u16,
    per_colour: usize,
    salt: u64,
}

impl Frames {
    fn colour(&self, j: usize) -> Colour {
        Colour::ALL[(j / self.per_colour).min(2)]
    }
}

impl PhaseSequence for Frames {
    fn frame_count(&self) -> usize {
        self.per_colour * 3
    }
    fn timing(&self, j: usize) -> FrameTiming {
        FrameTiming { colour: self.colour(j), exposure_us: 1000 + j as u32, dark_us: 50 }
    }
    fn level(&self, j: usize, x: u16, y: u16) -> u8 {
        let mut v = (j as u64) << 40 ^ (x as u64) << 20 ^ y as u64 ^ self.salt;
        v = v.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (v >> 60) as u8
    }
}

fn driver(config: PlmConfig) -> Dlpc900<Emulator, Vec<u32>> {
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&config)];
    Dlpc900::new(Emulator::new(config), scratch, config, Options::default()).unwrap()
}

fn assert_frames_match(d: &mut Dlpc900<Emulator, Vec<u32>>, seq: &Frames) {
    let shown = d.transport().frames().expect("LUT and images complete");
    assert_eq!(shown.len(), seq.frame_count());
    for (j, f) in shown.iter().enumerate() {
        assert_eq!(f.timing, seq.timing(j), "timing of frame {j}");
        for y in 0..seq.h {
            for x in 0..seq.w {
                let got = f.levels[y as usize * seq.w as usize + x as usize];
                assert_eq!(got, seq.level(j, x, y), "frame {j} pixel ({x}, {y})");
            }
        }
    }
}

fn small() -> PlmConfig {
    PlmConfig { width: 40, height: 12, ..PlmConfig::P67 }
}

#[test]
fn end_to_end_small_24_frames_x_3_colours() {
    let cfg = small();
    let mut d = driver(cfg);
    let seq = Frames { w: 40, h: 12, per_colour: 24, salt: 1 };
    d.load(&seq).unwrap();
    assert_eq!(d.status().unwrap(), SlmStatus::Loaded { frames: 72 });
    d.start().unwrap();
    assert!(d.transport().is_running());
    assert_eq!(d.status().unwrap(), SlmStatus::Running { frames: 72 });
    assert_frames_match(&mut d, &seq);
    // TI's order: stop, mode 3, stop, LUT entries, LUT config, images highest index first, config.
    let seen = d.transport().commands_seen().to_vec();
    let core: Vec<u16> = seen.iter().copied().filter(|&c| c != cmd::READ_ERROR_CODE && c != cmd::BMP_LOAD).collect();
    let mut want = vec![cmd::PATTERN_START_STOP, cmd::DISPLAY_MODE, cmd::PATTERN_START_STOP];
    want.extend(std::iter::repeat_n(cmd::LUT_DEFINITION, 72));
    want.extend([cmd::LUT_CONFIG, cmd::INIT_BMP_LOAD, cmd::INIT_BMP_LOAD, cmd::INIT_BMP_LOAD, cmd::LUT_CONFIG]);
    want.extend([cmd::MAIN_STATUS, cmd::PATTERN_START_STOP, cmd::MAIN_STATUS]);
    assert_eq!(core, want);
    d.stop().unwrap();
    assert!(!d.transport().is_running());
}

#[test]
fn end_to_end_1358_wide_and_unflipped() {
    for cfg in [
        PlmConfig { height: 4, ..PlmConfig::P67_1358 },
        PlmConfig { width: 7, height: 3, flip_horizontal: false, ..PlmConfig::P67 },
    ] {
        let mut d = driver(cfg);
        let seq = Frames { w: cfg.width, h: cfg.height, per_colour: 9, salt: 7 };
        d.load(&seq).unwrap();
        assert_frames_match(&mut d, &seq);
    }
}

/// The full TI 0.67" PLM size, 1280 × 800, 24 frames × 3 colours (three 2560 × 1600 images).
#[test]
fn end_to_end_full_size_1280x800() {
    let cfg = PlmConfig::P67;
    let mut d = driver(cfg);
    let seq = Frames { w: 1280, h: 800, per_colour: 24, salt: 3 };
    d.load(&seq).unwrap();
    d.start().unwrap();
    assert_frames_match(&mut d, &seq);
}

fn dual(cfg: PlmConfig) -> PlmConfig {
    PlmConfig { controllers: Controllers::Dual, ..cfg }
}

/// A dual-controller board: every image goes as a left half to the primary (0x1A2A/0x1A2B) and a right
/// half to the secondary (0x1A2C/0x1A2D); the emulator stitches them and shows the same frames.
#[test]
fn dual_controller_sends_both_halves_and_frames_match() {
    for cfg in [dual(small()), dual(PlmConfig { width: 7, height: 3, flip_horizontal: false, ..PlmConfig::P67 })] {
        let mut d = driver(cfg);
        let seq = Frames { w: cfg.width, h: cfg.height, per_colour: 9, salt: 11 };
        d.load(&seq).unwrap();
        d.start().unwrap();
        assert_frames_match(&mut d, &seq);
        let seen = d.transport().commands_seen().to_vec();
        let loads: Vec<u16> =
            seen.iter().copied().filter(|&c| c == cmd::INIT_BMP_LOAD || c == cmd::INIT_BMP_LOAD_SECONDARY).collect();
        // 27 frames = two images, each primary then secondary.
        assert_eq!(loads, [cmd::INIT_BMP_LOAD, cmd::INIT_BMP_LOAD_SECONDARY].repeat(2));
        assert!(seen.contains(&cmd::BMP_LOAD) && seen.contains(&cmd::BMP_LOAD_SECONDARY));
    }
}

#[test]
fn dual_controller_full_size_1280x800_24_frames_x_3_colours() {
    let cfg = dual(PlmConfig::P67);
    let mut d = driver(cfg);
    let seq = Frames { w: 1280, h: 800, per_colour: 24, salt: 12 };
    d.load(&seq).unwrap();
    d.start().unwrap();
    assert_frames_match(&mut d, &seq);
}

/// A driver configured for the wrong board gets a device error naming the upload, not wrong frames.
#[test]
fn controller_count_mismatch_is_a_device_error() {
    let seq = Frames { w: 40, h: 12, per_colour: 1, salt: 13 };
    // Single driver, dual board: the whole-width header does not fit one controller.
    let cfg = small();
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    let mut d = Dlpc900::new(Emulator::new(dual(cfg)), scratch, cfg, Options::default()).unwrap();
    let e = d.load(&seq).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Device);
    assert!(d.start().is_err());
    // Dual driver, single board: the half-width primary image is refused by its size.
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    let mut d = Dlpc900::new(Emulator::new(cfg), scratch, dual(cfg), Options::default()).unwrap();
    match d.load(&seq).unwrap_err() {
        DriverError::Device { command, code, description } => {
            assert_eq!((command, code), (cmd::BMP_LOAD, cmd::code::INVALID_PARAMETER));
            assert!(description.as_str().contains("size"), "{description:?}");
        }
        e => panic!("expected a device error, got {e:?}"),
    }
    // And a single board refuses the secondary's commands outright.
    let mut emu = Emulator::new(cfg);
    let mut report = [0u8; 64];
    report[..10].copy_from_slice(&[0x40, 1, 8, 0, 0x2C, 0x1A, 0, 0, 100, 0]);
    emu.write_report(&report, core::time::Duration::from_millis(1)).unwrap();
    assert_eq!(emu.error_code(), cmd::code::INVALID_COMMAND);
}

/// Unplugged while the secondary half is uploading: a clear error, lasers off, and a retry after
/// reconnecting shows the right frames.
#[test]
fn dual_controller_unplugged_in_the_secondary_half_then_retry() {
    let cfg = dual(small());
    let seq = Frames { w: 40, h: 12, per_colour: 8, salt: 14 };
    let mut probe = driver(cfg);
    probe.load(&seq).unwrap();
    let mut d = driver(cfg);
    let mut lasers = MockLasers::new();
    // Count the writes up to the first secondary load on a clean run, then unplug a few after it.
    let seen = probe.transport().commands_seen().to_vec();
    assert!(seen.contains(&cmd::INIT_BMP_LOAD_SECONDARY));
    let mut unplugged_in_secondary = false;
    for after in (20..400).step_by(7) {
        d.transport().reconnect();
        d.transport().disconnect_after_writes(after);
        let e = show(&mut d, &mut lasers, &seq, [Permille(400); 3]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Disconnected);
        assert!(lasers.all_dark());
        let seen = d.transport().commands_seen();
        if matches!(seen.last(), Some(&(cmd::INIT_BMP_LOAD_SECONDARY | cmd::BMP_LOAD_SECONDARY))) {
            unplugged_in_secondary = true;
            break;
        }
    }
    assert!(unplugged_in_secondary, "no unplug point fell inside a secondary upload");
    d.transport().reconnect();
    show(&mut d, &mut lasers, &seq, [Permille(400); 3]).unwrap();
    assert_frames_match(&mut d, &seq);
    stop_show(&mut d, &mut lasers).unwrap();
    assert!(lasers.all_dark());
}

fn retry_succeeds(d: &mut Dlpc900<Emulator, Vec<u32>>, seq: &Frames) {
    d.load(seq).unwrap();
    d.start().unwrap();
    assert_frames_match(d, seq);
}

#[test]
fn device_error_reply_is_reported_with_code_and_description() {
    let mut d = driver(small());
    let seq = Frames { w: 40, h: 12, per_colour: 2, salt: 2 };
    d.transport().fail_command(cmd::LUT_DEFINITION, 14);
    let e = d.load(&seq).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Device);
    match &e {
        DriverError::Device { command, code, description } => {
            assert_eq!((*command, *code), (cmd::LUT_DEFINITION, 14));
            assert_eq!(description.as_str(), "injected failure");
        }
        other => panic!("{other:?}"),
    }
    assert!(format!("{e}").contains("pattern exposure time is out of range"));
    retry_succeeds(&mut d, &seq);
}

#[test]
fn timeouts_and_short_reports_then_retry() {
    for (fault, kind) in [(ReadFault::Timeout, ErrorKind::Timeout), (ReadFault::Truncated, ErrorKind::Protocol)] {
        let mut d = driver(small());
        let seq = Frames { w: 40, h: 12, per_colour: 3, salt: 4 };
        d.transport().fail_next_read(fault);
        assert_eq!(d.main_status().unwrap_err().kind(), kind);
        retry_succeeds(&mut d, &seq);
        // In the middle of a load: the first lost reply is the stale-error read the driver
        // ignores; the second is the stop command's.
        d.transport().fail_next_read(fault);
        d.transport().fail_next_read(fault);
        assert_eq!(d.load(&seq).unwrap_err().kind(), kind);
        retry_succeeds(&mut d, &seq);
    }
}

#[test]
fn dropped_reports_anywhere_in_an_upload_fail_cleanly_and_a_retry_succeeds() {
    let seq = Frames { w: 40, h: 12, per_colour: 8, salt: 5 };
    // Count the reports of a clean load, then drop each of a spread of them in turn.
    let mut clean = driver(small());
    let mut counting = Counting { inner: Emulator::new(small()), writes: 0 };
    {
        let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&small())];
        let mut d2 = Dlpc900::new(&mut counting, scratch, small(), Options::default()).unwrap();
        d2.load(&seq).unwrap();
    }
    clean.load(&seq).unwrap();
    let total = counting.writes;
    assert!(total > 40);
    for n in (0..total).step_by(7) {
        let mut d = driver(small());
        d.transport().drop_write(n);
        // A lost all-zero padding report would change nothing, so Ok is allowed.
        if let Err(e) = d.load(&seq) {
            assert!(matches!(e.kind(), ErrorKind::Timeout | ErrorKind::Device | ErrorKind::Protocol), "{e:?}");
        }
        retry_succeeds(&mut d, &seq);
    }
}

struct Counting {
    inner: Emulator,
    writes: u64,
}

impl Transport for Counting {
    type Error = <Emulator as Transport>::Error;
    fn write_report(&mut self, r: &[u8; 64], t: core::time::Duration) -> Result<(), Self::Error> {
        self.writes += 1;
        self.inner.write_report(r, t)
    }
    fn read_report(&mut self, t: core::time::Duration) -> Result<[u8; 64], Self::Error> {
        self.inner.read_report(t)
    }
}

#[test]
fn unplugged_mid_upload_leaves_lasers_off_and_reconnect_retry_works() {
    let cfg = small();
    let mut d = driver(cfg);
    let mut lasers = MockLasers::new();
    let seq = Frames { w: 40, h: 12, per_colour: 24, salt: 6 };
    d.transport().disconnect_after_writes(120);
    let e = show(&mut d, &mut lasers, &seq, [Permille(500); 3]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Disconnected);
    assert!(lasers.all_dark());
    assert!(!d.transport().is_connected());
    assert!(d.transport().commands_seen().contains(&cmd::INIT_BMP_LOAD), "the unplug came during the upload");
    assert!(format!("{e:?}").contains("unplugged"));
    d.transport().reconnect();
    show(&mut d, &mut lasers, &seq, [Permille(500); 3]).unwrap();
    assert_eq!(lasers.power(0), Permille(500));
    assert_frames_match(&mut d, &seq);
    stop_show(&mut d, &mut lasers).unwrap();
    assert!(lasers.all_dark());
}

#[test]
fn laser_failure_stops_the_slm_and_switches_all_off() {
    let mut d = driver(small());
    let mut lasers = MockLasers::new();
    let seq = Frames { w: 40, h: 12, per_colour: 1, salt: 8 };
    lasers.fail_next = true;
    let e = show(&mut d, &mut lasers, &seq, [Permille(300); 3]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Hardware);
    assert!(lasers.all_dark());
    assert!(!d.transport().is_running());
}

#[test]
fn emulator_enforces_protocol_rules() {
    let mut d = driver(small());
    // Start with nothing loaded: the driver refuses; the device refuses too.
    assert_eq!(d.start().unwrap_err().kind(), ErrorKind::InvalidState);
    let e = d.write(cmd::PATTERN_START_STOP, &[2]).unwrap_err();
    assert!(matches!(e, DriverError::Device { code: 5, .. }), "{e:?}");
    // LUT entries in video mode are not allowed; image load outside OTF neither.
    let entry = cmd::LutEntry::one_bit(0, 0, 0, cmd::Leds::RED, 100, 0).to_bytes();
    assert!(matches!(d.write(cmd::LUT_DEFINITION, &entry), Err(DriverError::Device { code: 5, .. })));
    d.write(cmd::DISPLAY_MODE, &[3]).unwrap();
    assert!(matches!(
        d.write(cmd::INIT_BMP_LOAD, &cmd::init_bmp_load(18, 100)),
        Err(DriverError::Device { code: 17, .. })
    ));
    d.write(cmd::LUT_DEFINITION, &entry).unwrap();
    assert!(matches!(d.write(cmd::LUT_CONFIG, &cmd::lut_config(2, 0)), Err(DriverError::Device { code: 16, .. })));
    d.write(cmd::LUT_CONFIG, &cmd::lut_config(1, 0)).unwrap();
    // The LUT refers to image 0, which is not loaded.
    assert!(matches!(d.write(cmd::PATTERN_START_STOP, &[2]), Err(DriverError::Device { code: 7, .. })));
    // Data without an initialised load; a chunk whose count lies.
    assert!(matches!(d.write(cmd::BMP_LOAD, &[1, 0, 9]), Err(DriverError::Device { code: 5, .. })));
    d.write(cmd::INIT_BMP_LOAD, &cmd::init_bmp_load(0, 60)).unwrap();
    assert!(matches!(d.write(cmd::BMP_LOAD, &[5, 0, 9]), Err(DriverError::Device { code: 6, .. })));
    // An unknown command and a message too long for the 512-byte buffer.
    assert!(matches!(d.write(0x7777, &[]), Err(DriverError::Device { code: 3, .. })));
    assert_eq!(d.write(cmd::BMP_LOAD, &[0; 507]).unwrap_err().kind(), ErrorKind::InvalidArgument);
    let mut r = [0u8; 64];
    r[..6].copy_from_slice(&[0x40, 9, 0x00, 0x03, 0x2B, 0x1A]);
    d.transport().write_report(&r, core::time::Duration::ZERO).unwrap();
    let reply = d.transport().read_report(core::time::Duration::ZERO).unwrap();
    assert_eq!(reply[0] & 0x20, 0x20);
    // After a load, changing the mode while running is refused.
    let seq = Frames { w: 40, h: 12, per_colour: 1, salt: 9 };
    d.load(&seq).unwrap();
    d.start().unwrap();
    assert!(matches!(d.write(cmd::DISPLAY_MODE, &[2]), Err(DriverError::Device { code: 5, .. })));
    assert!(d.set_trigger_out(2, false, -21, 0).is_err());
    d.set_trigger_out(1, false, -20, 20000).unwrap();
    d.set_trigger_in_1(105, false).unwrap();
    d.set_trigger_in_2(false).unwrap();
    d.set_led_enable(true, false, false, false).unwrap();
    d.set_led_delay(Colour::Blue, false, 0, 0).unwrap();
}

#[test]
fn emulator_never_panics_on_random_reports() {
    use proptest::prelude::*;
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config::with_cases(64));
    runner
        .run(&proptest::collection::vec(proptest::array::uniform32(any::<u8>()), 1..40), |reports| {
            let mut e = Emulator::new(small());
            e.write_report(&with_header([0x40, 1, 3, 0, 0x1B, 0x1A, 3]), core::time::Duration::ZERO).unwrap();
            for half in reports {
                let mut r = [0u8; 64];
                r[..32].copy_from_slice(&half);
                r[32..].copy_from_slice(&half);
                let _ = e.write_report(&r, core::time::Duration::ZERO);
                let _ = e.read_report(core::time::Duration::ZERO);
            }
            let _ = e.frames();
            Ok(())
        })
        .unwrap();
}

fn with_header(b: [u8; 7]) -> [u8; 64] {
    let mut r = [0u8; 64];
    r[..7].copy_from_slice(&b);
    r
}

/// A device that answers with random bytes: the driver reports errors and never panics.
struct Junk {
    reports: Vec<[u8; 64]>,
}

impl Transport for Junk {
    type Error = ErrorKind;
    fn write_report(&mut self, _: &[u8; 64], _: core::time::Duration) -> Result<(), ErrorKind> {
        Ok(())
    }
    fn read_report(&mut self, _: core::time::Duration) -> Result<[u8; 64], ErrorKind> {
        self.reports.pop().ok_or(ErrorKind::Timeout)
    }
}

#[test]
fn driver_never_panics_on_random_replies() {
    use proptest::prelude::*;
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config::with_cases(128));
    runner
        .run(&proptest::collection::vec((any::<[u8; 32]>(), any::<u8>(), 0u8..4), 0..30), |raw| {
            let reports: Vec<[u8; 64]> = raw
                .into_iter()
                .map(|(half, seq, len_hi)| {
                    let mut r = [0u8; 64];
                    r[..32].copy_from_slice(&half);
                    r[1] = seq % 4;
                    r[3] = len_hi;
                    r
                })
                .collect();
            let cfg = PlmConfig { width: 3, height: 2, ..PlmConfig::P67 };
            let mut d = Dlpc900::new(Junk { reports }, vec![0u32; 12], cfg, Options::default()).unwrap();
            let _ = d.main_status();
            let _ = d.error_code();
            let mut big = [0u8; 3];
            let _ = d.read(0x0101, &[], &mut big);
            let _ = d.load(&Frames { w: 3, h: 2, per_colour: 1, salt: 0 });
            Ok(())
        })
        .unwrap();
}

/// 0x0205 / 0x0206 through the driver: the emulator's documented fake values come back typed.
#[test]
fn identification_round_trip() {
    use rph_hal::dlpc900::info::DmdType;
    use rph_hal::transport::emulator::{FAKE_FIRMWARE_TYPE, FAKE_VERSIONS};
    let mut d = driver(PlmConfig::P67);
    let v = d.version().unwrap();
    assert_eq!(v, FAKE_VERSIONS);
    assert_eq!(v.app.to_string(), "0.0.1");
    let f = d.firmware_type().unwrap();
    assert_eq!(f, FAKE_FIRMWARE_TYPE);
    assert_eq!(f.dmd, DmdType::Dlp670s);
    assert_eq!(f.tag_text(), Some("rph-emulator"));
    // The reads leave the device usable.
    assert_eq!(d.error_code().unwrap(), 0);
}

/// Short, empty and out-of-table replies are typed errors, and the next call works again.
#[test]
fn identification_garbage_replies_are_typed_errors() {
    use rph_hal::dlpc900::info::{FIRMWARE_TYPE, GET_VERSION, InfoError};
    let mut d = driver(PlmConfig::P67);
    d.transport().override_next_reply(GET_VERSION, &[1, 2, 3]);
    let e = d.version().unwrap_err();
    assert_eq!(e, DriverError::Reply { command: GET_VERSION, error: InfoError::Short { need: 16, got: 3 } });
    assert_eq!(e.kind(), ErrorKind::Protocol);
    d.transport().override_next_reply(FIRMWARE_TYPE, &[]);
    assert!(matches!(
        d.firmware_type(),
        Err(DriverError::Reply { command: FIRMWARE_TYPE, error: InfoError::Short { need: 33, got: 0 } })
    ));
    d.transport().override_next_reply(FIRMWARE_TYPE, &[0xEE; 33]);
    let e = d.firmware_type().unwrap_err();
    assert!(matches!(e, DriverError::Reply { error: InfoError::UnknownType(0xEE), .. }), "{e:?}");
    assert!(e.to_string().contains("0x0206"), "{e}");
    // A refused read is a device error, not a parse error.
    d.transport().fail_command(GET_VERSION, 3);
    assert!(matches!(d.version(), Err(DriverError::Device { command: GET_VERSION, code: 3, .. })));
    // A timeout is the transport's (after a good call: recovery drains reads, faults included).
    assert!(d.version().is_ok());
    d.transport().fail_next_read(ReadFault::Timeout);
    assert_eq!(d.version().unwrap_err().kind(), ErrorKind::Timeout);
    assert!(d.version().is_ok());
    assert!(d.firmware_type().is_ok());
}
