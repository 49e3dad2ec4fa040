//! An X server for the video-output tests: Xvfb at a given size, and the root window read back.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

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
