//! `rph show --device video` under Xvfb: the window's pixels, read back from the X server, must equal bit
//! for bit the expected 24-bit frame (the holograms quantised to the PLM's levels, centred in the DLP670S
//! board's frame, packed as 24 bit planes with the video port's channel mapping), and decode back through
//! the emulated controller in video-pattern mode to the exact levels. Needs `Xvfb` on the PATH (Debian:
//! `apt-get install -y xvfb`); without it the test says so and passes.

#[path = "common/x11.rs"]
mod x11;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rph_core::optics::{Colour, OpticsParams};
use rph_hal::board::{DLP670S, Placed, Placement};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::transport::emulator::{Emulator, VideoSource};
use rph_hal::{FrameTiming, PhaseSequence};
use rph_host::grid::Plane;
use rph_host::io::atomic::Existing;
use rph_host::io::holo_dir::{HoloSet, save_holo};
use x11::{Killed, screenshot, xvfb};

#[test]
fn video_window_shows_the_expected_frame_bit_for_bit() {
    let cfg = DLP670S.plm;
    let (w, h) = (cfg.mirror_width(), cfg.mirror_height());
    let Some((_x, display)) = xvfb(w, h) else {
        eprintln!("Xvfb not found: video_window test skipped (apt-get install -y xvfb)");
        return;
    };
    // 8 frames per colour (24 phase frames: one video frame) of 64 x 40 holograms.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("holo");
    let optics = OpticsParams { width: 64, height: 40, ..OpticsParams::default() }.validate().unwrap();
    let phases: Vec<Vec<Plane>> = (0..3)
        .map(|c| {
            (0..8)
                .map(|t| Plane::from_fn(64, 40, |x, y| ((x * 7 + y * 13 + t * 5 + c * 3) % 29) as f64 * 0.2166))
                .collect()
        })
        .collect();
    let set = HoloSet::new(optics, Colour::ALL.to_vec(), phases.clone()).unwrap();
    save_holo(&dir, &set, Existing::Replace).unwrap();

    // What the window must show: the same quantisation as `rph show`, placed, packed by the hal.
    let mut holo = FrameList::new(64, 40);
    for (ci, &c) in Colour::ALL.iter().enumerate() {
        let levels = cfg.phase_levels((optics.wavelength(c) * 1e9).round() as u32).unwrap();
        for plane in &phases[ci] {
            let q = (0..40)
                .flat_map(|y| (0..64).map(move |x| (x, y)))
                .map(|(x, y)| levels.nearest(plane[(x, y)] as f32) as u8);
            holo.push(FrameTiming { colour: c, exposure_us: 694, dark_us: 0 }, q.collect()).unwrap();
        }
    }
    let p = Placement::centred((cfg.width, cfg.height), (64, 40), 0).unwrap();
    let seq = Placed::new(&holo, p);
    let mut want = vec![0u8; 3 * w as usize * h as usize];
    video::write_rgb(&video::frame(cfg, &seq, 0, 24), &mut vec![0u32; w as usize], &mut want).unwrap();

    let rph = Command::new(env!("CARGO_BIN_EXE_rph"))
        .args(["show", dir.to_str().unwrap(), "--device", "video", "--exposure-us", "694", "--hold-s", "6"])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rph");
    let mut rph = Killed(rph);
    let start = Instant::now();
    let mut got = None;
    let mut last_diff = usize::MAX;
    while start.elapsed() < Duration::from_secs(30) {
        if let Ok(Some(_)) = rph.0.try_wait() {
            break;
        }
        if let Some(shot) = screenshot(&display, w, h) {
            if shot == want {
                got = Some(shot);
                break;
            }
            last_diff = shot.chunks(3).zip(want.chunks(3)).filter(|(a, b)| a != b).count();
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let shot =
        got.unwrap_or_else(|| panic!("the screen never equalled the expected frame ({last_diff} pixels differed)"));
    let out = std::mem::replace(&mut rph.0, Command::new("true").spawn().unwrap()).wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "rph failed: {text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("video output") && text.contains("presents in"), "{text}");
    eprintln!("{text}");

    // The screenshot through the emulated controller in video-pattern mode: the exact levels.
    let mut emu = Emulator::new(cfg);
    emu.set_video_source(Some(VideoSource { width: w, height: h, period_us: 16_666 }));
    let scratch = vec![0u32; Dlpc900::<Emulator, Vec<u32>>::scratch_len(&cfg)];
    let mut d = Dlpc900::new(emu, scratch, cfg, Options::default()).unwrap();
    let timings: Vec<_> = (0..24).map(|j| seq.timing(j)).collect();
    d.start_video_pattern(&timings, 16_666).unwrap();
    let shown = d.transport().present_video_frame(w, h, &shot).unwrap();
    assert_eq!(shown.len(), 24);
    for (j, f) in shown.iter().enumerate() {
        assert_eq!(f.timing, seq.timing(j));
        for y in 0..cfg.height {
            for x in 0..cfg.width {
                assert_eq!(
                    f.levels[y as usize * cfg.width as usize + x as usize],
                    seq.level(j, x, y),
                    "frame {j} ({x}, {y})"
                );
            }
        }
    }
}
