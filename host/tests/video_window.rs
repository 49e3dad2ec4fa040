//! `rph show --device video` under Xvfb: the window's pixels, read back from the X server, must equal bit
//! for bit the expected 24-bit frame (the holograms quantised to the PLM's levels, centred in the DLP670S
//! board's frame, packed as 24 bit planes with the video port's channel mapping), and decode back through
//! the emulated controller in video-pattern mode to the exact levels. Needs `Xvfb` on the PATH (Debian:
//! `apt-get install -y xvfb`); without it the test says so and passes.

#[path = "common/x11.rs"]
mod x11;

use std::process::Command;
use std::time::Duration;

use rph_core::optics::{Colour, OpticsParams};
use rph_hal::PhaseSequence;
use rph_hal::board::{DLP670S, Placed};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::transport::emulator::{Emulator, VideoSource};
use rph_host::grid::Plane;
use rph_host::io::atomic::Existing;
use rph_host::io::holo_dir::{HoloSet, save_holo};
use x11::{quantised, run_until_screen, screen_of, xvfb};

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
    let set = HoloSet::new(optics, Colour::ALL.to_vec(), phases).unwrap();
    save_holo(&dir, &set, Existing::Replace).unwrap();

    // What the window must show: the same quantisation as `rph show`, placed, packed by the hal.
    let (holo, p) = quantised(cfg, &set, 694);
    let seq = Placed::new(&holo, p);
    let want = screen_of(cfg, &seq);

    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rph"));
    cmd.args(["show", dir.to_str().unwrap(), "--device", "video", "--exposure-us", "694", "--hold-s", "6"]);
    let (shot, out) = run_until_screen(&mut cmd, &display, (w, h), &want, Duration::from_secs(30))
        .unwrap_or_else(|diff| panic!("the screen never equalled the expected frame ({diff} pixels differed)"));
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
