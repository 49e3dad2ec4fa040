//! Video-pattern mode through the driver and the emulator: the LUT set once over USB, 24-bit frames on
//! the video port packed by the same function as the uploads, decoded back to the exact levels; and the
//! emulator's checks (mode, LUT entries against the frame's bit planes, the board's frame size, the LUT's
//! time against the frame period). Needs the `std` feature.
#![cfg(feature = "std")]

mod common;

use rph_hal::board::{DLP670S, P67_1280, Placed, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::commands::{self as cmd, DisplayMode, Leds, LutEntry};
use rph_hal::dlpc900::driver::{DriverError, Options, UploadForm};
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::dlpc900::video;
use rph_hal::transport::emulator::{Emulator, VideoSource};
use rph_hal::{Colour, Error, ErrorKind, FrameTiming, PhaseSequence, Slm, slm};

/// 24 frames (8 per colour) of levels from a cheap hash, each shown for `exposure_us`.
fn holo(exposure_us: u32) -> impl PhaseSequence {
    slm::from_fn(
        24,
        move |j| FrameTiming { colour: Colour::ALL[j / 8 % 3], exposure_us, dark_us: 0 },
        |j, x, y| common::hashed_level(j, x, y, 0x55),
    )
}

fn driver(cfg: PlmConfig, source: Option<VideoSource>) -> Dlpc900<Emulator, Vec<u32>> {
    let mut emu = Emulator::new(cfg);
    emu.set_video_source(source);
    common::driver_on(emu, cfg, Options::default())
}

fn source(cfg: &PlmConfig, hz: u32) -> VideoSource {
    VideoSource { width: cfg.mirror_width(), height: cfg.mirror_height(), period_us: 1_000_000 / hz }
}

fn rgb_frame<S: PhaseSequence>(cfg: PlmConfig, seq: &S, first: usize) -> Vec<u8> {
    let img = video::frame(cfg, seq, first, seq.frame_count() - first);
    let mut out = vec![0u8; 3 * cfg.mirror_width() as usize * cfg.mirror_height() as usize];
    video::write_rgb(&img, &mut vec![0u32; cfg.mirror_width() as usize], &mut out).unwrap();
    out
}

/// The paper's board at full size, DisplayPort timing (24 planes x 694 µs in a 60 Hz frame): 1280 x 800
/// holograms placed in the 1358 x 800 frame, one 2716 x 1600 video frame, decoded back exact.
#[test]
fn dlp670s_full_size_video_frame_decodes_to_the_placed_holograms() {
    let cfg = DLP670S.plm;
    let mut d = driver(cfg, Some(source(&cfg, 60)));
    let holo = holo(694);
    let p = Placement::centred((cfg.width, cfg.height), (1280, 800), 0).unwrap();
    let seq = Placed::new(&holo, p);
    let timings: Vec<_> = (0..24).map(|j| seq.timing(j)).collect();
    d.start_video_pattern(&timings, 16_666).unwrap();
    assert_eq!(d.transport().mode(), DisplayMode::VideoPattern);
    assert!(d.transport().is_running());
    // Set once over USB: stop, video, video-pattern, stop, 24 LUT entries, LUT configuration, start.
    let mut want = vec![cmd::PATTERN_START_STOP, cmd::DISPLAY_MODE, cmd::DISPLAY_MODE, cmd::PATTERN_START_STOP];
    want.extend([cmd::LUT_DEFINITION; 24]);
    want.extend([cmd::LUT_CONFIG, cmd::PATTERN_START_STOP]);
    assert_eq!(d.transport().commands_seen(), &want[..]);
    let rgb = rgb_frame(cfg, &seq, 0);
    let shown = d.transport().present_video_frame(2716, 1600, &rgb).unwrap();
    assert_eq!(shown.len(), 24);
    for (j, f) in shown.iter().enumerate() {
        assert_eq!(f.timing, holo.timing(j));
        for y in 0..cfg.height {
            for x in 0..cfg.width {
                let want = p.inner(x, y).map_or(0, |(ix, iy)| holo.level(j, ix, iy));
                assert_eq!(f.levels[y as usize * cfg.width as usize + x as usize], want, "frame {j} ({x}, {y})");
            }
        }
    }
    assert_eq!(d.transport().video_frames(), 1);
}

/// One packing for both paths: the uploaded image (decoded by the emulator) and the video frame hold the
/// same pixel words, on both boards; only the byte order of a pixel differs.
#[test]
fn upload_and_video_frame_share_one_bit_plane_packing() {
    for b in [DLP670S, P67_1280] {
        let cfg = PlmConfig { width: 40, height: 10, ..b.plm };
        let holo = holo(100);
        let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
        let opts = Options { upload: UploadForm::Uncompressed, ..Options::default() };
        let mut d = Dlpc900::new(Emulator::new(cfg), scratch, cfg, opts).unwrap();
        d.load(&holo).unwrap();
        let uploaded = d.transport().image(0).unwrap().to_vec();
        let rgb = rgb_frame(cfg, &holo, 0);
        let words: Vec<u32> =
            rgb.chunks(3).map(|c| rph_hal::dlpc900::planes::video_to_pixel([c[0], c[1], c[2]])).collect();
        assert_eq!(words, uploaded, "{}", b.name);
        // The upload bytes of the first pixel are [planes 16-23, 8-15, 0-7]; the video bytes are R, G, B =
        // [planes 8-15, 0-7, 16-23].
        let w = uploaded[0];
        assert_eq!(rph_hal::dlpc900::planes::pixel_to_stream(w), [(w >> 16) as u8, (w >> 8) as u8, w as u8]);
        assert_eq!(&rgb[..3], &[(w >> 8) as u8, w as u8, (w >> 16) as u8]);
    }
}

#[test]
fn emulator_checks_mode_lut_planes_frame_size_and_time() {
    let cfg = PlmConfig { width: 8, height: 4, ..DLP670S.plm };
    let holo = holo(694);
    let timings: Vec<_> = (0..24).map(|j| holo.timing(j)).collect();
    // No video source: video-pattern mode is refused (error 5), lasers' business aside.
    let mut d = driver(cfg, None);
    match d.start_video_pattern(&timings, 16_666).unwrap_err() {
        DriverError::Device { command, code, description } => {
            assert_eq!((command, code), (cmd::DISPLAY_MODE, cmd::code::NOT_ALLOWED));
            assert!(description.contains("locked video source"), "{description}");
        }
        e => panic!("{e:?}"),
    }
    // A source that is not the board's mirror size.
    let mut d = driver(cfg, Some(VideoSource { width: 1920, height: 1080, period_us: 16_666 }));
    assert_eq!(d.start_video_pattern(&timings, 16_666).unwrap_err().kind(), ErrorKind::Device);
    // Video-pattern mode only from video mode.
    let mut d = driver(cfg, Some(source(&cfg, 60)));
    d.write(cmd::DISPLAY_MODE, &[3]).unwrap();
    assert!(matches!(d.write(cmd::DISPLAY_MODE, &[2]), Err(DriverError::Device { code: 5, .. })));
    // The driver refuses a LUT longer than one frame or than 24 planes before sending anything.
    assert_eq!(d.start_video_pattern(&timings, 16_000).unwrap_err().kind(), ErrorKind::InvalidArgument);
    assert_eq!(d.start_video_pattern(&[timings[0]; 25], 1 << 30).unwrap_err().kind(), ErrorKind::InvalidArgument);
    assert_eq!(d.start_video_pattern(&[], 16_666).unwrap_err().kind(), ErrorKind::InvalidArgument);
    // The device refuses it too (at 30 Hz, HDMI timing is 1388 µs a plane; 1389 is too long).
    d.write(cmd::DISPLAY_MODE, &[0]).unwrap();
    d.write(cmd::DISPLAY_MODE, &[2]).unwrap();
    for j in 0..24u8 {
        let e = video::lut_entry(j, FrameTiming { exposure_us: 1389, ..timings[0] }, true, false);
        d.write(cmd::LUT_DEFINITION, &e.to_bytes()).unwrap();
    }
    d.write(cmd::LUT_CONFIG, &cmd::lut_config(24, 0)).unwrap();
    d.transport().set_video_source(Some(source(&cfg, 30)));
    assert!(matches!(d.write(cmd::PATTERN_START_STOP, &[2]), Err(DriverError::Device { code: 14, .. })));
    // A LUT entry whose planes run past bit 23 of the frame.
    let mut e = LutEntry::one_bit(0, 0, 23, Leds::RED, 100, 0);
    e.bit_depth = 2;
    assert!(matches!(d.write(cmd::LUT_DEFINITION, &e.to_bytes()), Err(DriverError::Device { code: 10, .. })));
    // Frames: not before running, not of another size, not short.
    let rgb = rgb_frame(cfg, &holo, 0);
    assert_eq!(d.transport().present_video_frame(16, 8, &rgb).unwrap_err().kind, ErrorKind::InvalidState);
    let mut d = driver(cfg, Some(source(&cfg, 60)));
    d.start_video_pattern(&timings, 16_666).unwrap();
    assert!(d.transport().present_video_frame(16, 8, &rgb).is_ok());
    assert_eq!(d.transport().present_video_frame(16, 8, &rgb[1..]).unwrap_err().kind, ErrorKind::InvalidArgument);
    assert_eq!(d.transport().present_video_frame(8, 16, &rgb).unwrap_err().kind, ErrorKind::InvalidArgument);
    // Stopped, the frames are not shown; an on-the-fly load afterwards works as before.
    d.stop().unwrap();
    assert_eq!(d.transport().present_video_frame(16, 8, &rgb).unwrap_err().kind, ErrorKind::InvalidState);
    d.load(&holo).unwrap();
    d.start().unwrap();
    assert_eq!(d.transport().frames().unwrap().len(), 24);
}
