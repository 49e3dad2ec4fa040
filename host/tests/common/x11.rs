//! An X server for the video-output tests: Xvfb at a given size, and the root window read back.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use rph_hal::board::Placement;
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::dlpc900::video;
use rph_hal::frames::FrameList;
use rph_hal::{FrameTiming, PhaseSequence};
use rph_host::io::holo_dir::HoloSet;

use x11rb::connection::Connection;
use x11rb::protocol::xproto::{ConnectionExt, ImageFormat, ImageOrder};

/// A child process killed and reaped when dropped.
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// An X server of `w x h` at 24-bit depth, and its display name; `None` when Xvfb is not installed.
pub fn xvfb(w: u16, h: u16) -> Option<(Killed, String)> {
    let mut child = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", &format!("{w}x{h}x24"), "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let mut line = String::new();
    BufReader::new(child.stdout.take()?).read_line(&mut line).ok()?;
    let n = line.trim().parse::<u32>().ok()?;
    Some((Killed(child), format!(":{n}")))
}

/// The root window's pixels as R, G, B bytes.
pub fn screenshot(display: &str, w: u16, h: u16) -> Option<Vec<u8>> {
    let (conn, screen) = x11rb::connect(Some(display)).ok()?;
    let root = conn.setup().roots[screen].root;
    let order = conn.setup().image_byte_order;
    let img = conn.get_image(ImageFormat::Z_PIXMAP, root, 0, 0, w, h, !0).ok()?.reply().ok()?;
    if img.data.len() != 4 * w as usize * h as usize {
        return None;
    }
    Some(
        img.data
            .chunks_exact(4)
            .flat_map(|p| if order == ImageOrder::LSB_FIRST { [p[2], p[1], p[0]] } else { [p[1], p[2], p[3]] })
            .collect(),
    )
}

/// The holograms of `set` as `rph show` and `rph stream` hand them to the board: quantised to the PLM's
/// levels at each colour's wavelength, each shown for `exposure_us`; and their placement, centred in the
/// board's frame.
pub fn quantised(cfg: PlmConfig, set: &HoloSet, exposure_us: u32) -> (FrameList, Placement) {
    let (w, h) = (set.optics().width() as u16, set.optics().height() as u16);
    let mut holo = FrameList::new(w, h);
    for &c in set.colours() {
        let levels = cfg.phase_levels((set.optics().wavelength(c) * 1e9).round() as u32).unwrap();
        for plane in set.phases(c).unwrap() {
            let q = (0..h as usize)
                .flat_map(|y| (0..w as usize).map(move |x| (x, y)))
                .map(|(x, y)| levels.nearest(plane[(x, y)] as f32) as u8);
            holo.push(FrameTiming { colour: c, exposure_us, dark_us: 0 }, q.collect()).unwrap();
        }
    }
    (holo, Placement::centred((cfg.width, cfg.height), (w, h), 0).unwrap())
}

/// The screen (R, G, B bytes) that shows the first video frame of `seq`, packed by the hal.
pub fn screen_of(cfg: PlmConfig, seq: &impl PhaseSequence) -> Vec<u8> {
    let (w, h) = (cfg.mirror_width() as usize, cfg.mirror_height() as usize);
    let mut want = vec![0u8; 3 * w * h];
    video::write_rgb(&video::frame(cfg, seq, 0, seq.frame_count()), &mut vec![0u32; w], &mut want).unwrap();
    want
}

/// Runs `rph` (`cmd`, its arguments given) on `display` and reads the `w x h` screen back until it equals
/// `want`, for at most `limit`: that screenshot and the output of the run once it ended; or, when the
/// screen never matched, how many pixels differed the last time (the run is killed).
pub fn run_until_screen(
    cmd: &mut Command,
    display: &str,
    (w, h): (u16, u16),
    want: &[u8],
    limit: Duration,
) -> Result<(Vec<u8>, Output), usize> {
    let child = cmd
        .env("DISPLAY", display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rph");
    let mut child = Killed(child);
    let start = Instant::now();
    let mut last_diff = usize::MAX;
    while start.elapsed() < limit {
        if let Ok(Some(_)) = child.0.try_wait() {
            break;
        }
        if let Some(shot) = screenshot(display, w, h) {
            if shot == want {
                let out = std::mem::replace(&mut child.0, Command::new("true").spawn().unwrap());
                return Ok((shot, out.wait_with_output().unwrap()));
            }
            last_diff = shot.chunks(3).zip(want.chunks(3)).filter(|(a, b)| a != b).count();
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Err(last_diff)
}
