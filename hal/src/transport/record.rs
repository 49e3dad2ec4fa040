//! A transport wrapper that records every report sent and received (feature `std`), in the
//! capture format documented in `docs/HAL.md`:
//!
//! ```text
//! # rph-hal capture v1
//! <µs since start> W <128 hex digits>     a report the host wrote
//! <µs since start> R <128 hex digits>     a report the host read
//! <µs since start> EW <error>             a write that failed
//! <µs since start> ER <error>             a read that failed
//! ```
//! Reports are the 64 bytes without a HID report ID. Lines starting with `#` are comments.

use super::Transport;
use crate::dlpc900::packet::{REPORT_LEN, Report};
use core::time::Duration;
use std::io::Write;
use std::string::String;
use std::time::Instant;

/// First line of every capture.
pub const MAGIC: &str = "# rph-hal capture v1";

/// One parsed capture line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Entry {
    /// Written by the host.
    Write(u64, Report),
    /// Read by the host.
    Read(u64, Report),
    /// A failed write or read (`true` = write) with its message.
    Failed(u64, bool, String),
}

/// Parse one line; `None` for comments, blank lines and anything malformed.
pub fn parse_line(line: &str) -> Option<Entry> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return None;
    }
    let mut it = line.splitn(3, ' ');
    let t: u64 = it.next()?.parse().ok()?;
    let tag = it.next()?;
    let rest = it.next()?;
    let hex = |s: &str| -> Option<Report> {
        if s.len() != 2 * REPORT_LEN {
            return None;
        }
        let mut r = [0u8; REPORT_LEN];
        for (i, b) in r.iter_mut().enumerate() {
            *b = u8::from_str_radix(s.get(2 * i..2 * i + 2)?, 16).ok()?;
        }
        Some(r)
    };
    match tag {
        "W" => Some(Entry::Write(t, hex(rest)?)),
        "R" => Some(Entry::Read(t, hex(rest)?)),
        "EW" => Some(Entry::Failed(t, true, rest.into())),
        "ER" => Some(Entry::Failed(t, false, rest.into())),
        _ => None,
    }
}

/// Records every report through `T` to `W`. Recording errors never fail the transport; the
/// first one is kept in [`Recorder::io_error`].
pub struct Recorder<T, W: Write> {
    inner: T,
    out: W,
    start: Instant,
    /// The first error writing the capture, if any.
    pub io_error: Option<std::io::Error>,
}

impl<T, W: Write> Recorder<T, W> {
    /// Start a capture (writes the magic line).
    pub fn new(inner: T, mut out: W) -> Self {
        let io_error = writeln!(out, "{MAGIC}").err();
        Self { inner, out, start: Instant::now(), io_error }
    }

    /// The wrapped transport.
    pub fn inner(&mut self) -> &mut T {
        &mut self.inner
    }

    /// Flush and give both back.
    pub fn finish(mut self) -> (T, W, Option<std::io::Error>) {
        if let Err(e) = self.out.flush() {
            self.io_error.get_or_insert(e);
        }
        (self.inner, self.out, self.io_error)
    }

    fn line(&mut self, tag: &str, body: &str) {
        let t = self.start.elapsed().as_micros();
        if let Err(e) = writeln!(self.out, "{t} {tag} {body}") {
            self.io_error.get_or_insert(e);
        }
    }
}

fn hex(r: &Report) -> String {
    use core::fmt::Write as _;
    let mut s = String::with_capacity(2 * REPORT_LEN);
    for b in r {
        let _ = write!(s, "{b:02x}");
    }
    s
}

impl<T: Transport, W: Write> Transport for Recorder<T, W>
where
    T::Error: core::fmt::Display,
{
    type Error = T::Error;
    fn write_report(&mut self, report: &Report, timeout: Duration) -> Result<(), T::Error> {
        let r = self.inner.write_report(report, timeout);
        match &r {
            Ok(()) => self.line("W", &hex(report)),
            Err(e) => self.line("EW", &std::format!("{e}")),
        }
        r
    }
    fn read_report(&mut self, timeout: Duration) -> Result<Report, T::Error> {
        let r = self.inner.read_report(timeout);
        match &r {
            Ok(rep) => self.line("R", &hex(rep)),
            Err(e) => self.line("ER", &std::format!("{e}")),
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dlpc900::plm::PlmConfig;
    use crate::transport::emulator::Emulator;

    #[test]
    fn capture_round_trips_through_parse_line() {
        let cfg = PlmConfig { width: 4, height: 2, ..PlmConfig::P67 };
        let mut rec = Recorder::new(Emulator::new(cfg), std::vec::Vec::new());
        let mut r = [0u8; 64];
        r[..7].copy_from_slice(&[0x40, 0x01, 0x03, 0x00, 0x1B, 0x1A, 0x03]);
        rec.write_report(&r, Duration::ZERO).unwrap();
        let reply = rec.read_report(Duration::ZERO).unwrap();
        assert!(rec.read_report(Duration::ZERO).is_err());
        let (_, bytes, err) = rec.finish();
        assert!(err.is_none());
        let text = String::from_utf8(bytes).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(MAGIC));
        let entries: std::vec::Vec<Entry> = lines.filter_map(parse_line).collect();
        assert_eq!(entries.len(), 3);
        assert!(matches!(&entries[0], Entry::Write(_, w) if *w == r));
        assert!(matches!(&entries[1], Entry::Read(_, got) if *got == reply));
        assert!(matches!(&entries[2], Entry::Failed(_, false, m) if m.contains("timeout")));
        assert_eq!(parse_line("# comment"), None);
        assert_eq!(parse_line("1 W 00"), None);
    }
}
