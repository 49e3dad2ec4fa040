//! DLPC900 USB packets (TI DLPC900 Programmer's Guide §1.2).
//!
//! A message is `[flags, sequence, length (u16 LE), command (u16 LE), data…]`, where `length`
//! counts command + data. It travels in 64-byte HID reports: the first report carries the header,
//! the command and 58 data bytes; the rest of the message follows in raw 64-byte slices with no
//! header of their own, zero-padded at the end. The controller has a 512-byte command buffer, so a
//! whole message (header included) is at most 512 bytes: at most 506 data bytes per write.
//!
//! A reply is `[flags, sequence, length (u16 LE), data…]` where `length` counts the data only and
//! the command is not echoed; bit 5 of `flags` is the error bit.

/// Bytes in one HID report (without the report ID that hidapi adds).
pub const REPORT_LEN: usize = 64;
/// The controller's command buffer, shared by requests and replies.
pub const BUFFER_LEN: usize = 512;
/// Header bytes: flags, sequence, length.
pub const HEADER_LEN: usize = 4;
/// Most data bytes in one write message (512 − 4 header − 2 command).
pub const MAX_WRITE_DATA: usize = BUFFER_LEN - HEADER_LEN - 2;
/// Most data bytes in one read request (it must fit the first report).
pub const MAX_READ_DATA: usize = REPORT_LEN - HEADER_LEN - 2;

/// One HID report.
pub type Report = [u8; REPORT_LEN];

/// Flag bit 7: read (1) or write (0).
pub const FLAG_READ: u8 = 0x80;
/// Flag bit 6: the host wants a reply.
pub const FLAG_REPLY: u8 = 0x40;
/// Flag bit 5: set by the device in a reply when the command was not found or failed.
pub const FLAG_ERROR: u8 = 0x20;

/// Why bytes are not a valid message or reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PacketError {
    /// More data than the 512-byte buffer allows.
    TooLong,
    /// A length field below the 2 bytes of the command.
    TooShort,
}

impl crate::Error for PacketError {
    fn kind(&self) -> crate::ErrorKind {
        match self {
            PacketError::TooLong => crate::ErrorKind::InvalidArgument,
            PacketError::TooShort => crate::ErrorKind::Protocol,
        }
    }
}

/// Number of reports a message with `data_len` data bytes takes.
pub const fn report_count(data_len: usize) -> usize {
    (HEADER_LEN + 2 + data_len).div_ceil(REPORT_LEN)
}

/// Split one message into reports and hand each to `emit`, in order.
///
/// Returns the number of reports, or `Err(Ok(PacketError))` when the message does not fit the
/// command buffer (nothing is emitted then), or `Err(Err(e))` with the first error of `emit`.
pub fn encode<E>(
    flags: u8,
    seq: u8,
    command: u16,
    data: &[u8],
    mut emit: impl FnMut(&Report) -> Result<(), E>,
) -> Result<usize, Result<PacketError, E>> {
    if data.len() > MAX_WRITE_DATA {
        return Err(Ok(PacketError::TooLong));
    }
    let mut msg = [0u8; BUFFER_LEN];
    let len = (2 + data.len()) as u16;
    msg[0] = flags;
    msg[1] = seq;
    msg[2..4].copy_from_slice(&len.to_le_bytes());
    msg[4..6].copy_from_slice(&command.to_le_bytes());
    msg[6..6 + data.len()].copy_from_slice(data);
    let n = report_count(data.len());
    for chunk in msg.chunks_exact(REPORT_LEN).take(n) {
        let mut r = [0u8; REPORT_LEN];
        r.copy_from_slice(chunk);
        emit(&r).map_err(Err)?;
    }
    Ok(n)
}

/// A whole message as the device sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Message<'a> {
    /// Flags byte.
    pub flags: u8,
    /// Sequence byte.
    pub seq: u8,
    /// Command code.
    pub command: u16,
    /// Data after the command.
    pub data: &'a [u8],
}

/// Reassembles messages from reports (the device side; also used by tests and the emulator).
///
/// An all-zero report where a message would start is skipped: it is what padding looks like, and
/// the driver sends such reports to push a half-sent message out after a fault.
#[derive(Clone)]
pub struct Reassembler {
    buf: [u8; BUFFER_LEN],
    filled: usize,
    expected: usize,
}

impl Default for Reassembler {
    fn default() -> Self {
        Self::new()
    }
}

impl Reassembler {
    /// Empty.
    pub const fn new() -> Self {
        Self { buf: [0; BUFFER_LEN], filled: 0, expected: 0 }
    }

    /// True while a message is partly received.
    pub fn in_progress(&self) -> bool {
        self.filled > 0
    }

    /// Forget a partial message.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.expected = 0;
    }

    /// Add one report. `Ok(Some(_))` when it completed a message; `Ok(None)` when more reports
    /// are needed (or the report was padding). A bad header is an error and is discarded.
    pub fn push(&mut self, report: &Report) -> Result<Option<Message<'_>>, PacketError> {
        if self.filled == 0 {
            let len = u16::from_le_bytes([report[2], report[3]]) as usize;
            if report.iter().all(|&b| b == 0) {
                return Ok(None);
            }
            if len < 2 {
                return Err(PacketError::TooShort);
            }
            if HEADER_LEN + len > BUFFER_LEN {
                return Err(PacketError::TooLong);
            }
            self.expected = HEADER_LEN + len;
        }
        let take = (self.expected - self.filled).min(REPORT_LEN);
        self.buf[self.filled..self.filled + take].copy_from_slice(&report[..take]);
        self.filled += take;
        if self.filled < self.expected {
            return Ok(None);
        }
        let end = self.expected;
        self.filled = 0;
        self.expected = 0;
        let b = &self.buf;
        Ok(Some(Message { flags: b[0], seq: b[1], command: u16::from_le_bytes([b[4], b[5]]), data: &b[6..end] }))
    }
}

/// The header of a reply (first report).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplyHeader {
    /// Flags byte (see [`FLAG_ERROR`]).
    pub flags: u8,
    /// Sequence byte echoed from the request.
    pub seq: u8,
    /// Number of data bytes.
    pub len: u16,
}

impl ReplyHeader {
    /// Read the header from the first report of a reply.
    pub fn parse(report: &Report) -> Self {
        Self { flags: report[0], seq: report[1], len: u16::from_le_bytes([report[2], report[3]]) }
    }
    /// True when the device set the error bit.
    pub fn is_error(&self) -> bool {
        self.flags & FLAG_ERROR != 0
    }
    /// Reports the whole reply takes.
    pub fn report_count(&self) -> usize {
        (HEADER_LEN + self.len as usize).div_ceil(REPORT_LEN)
    }
}

/// Split a reply (device side) into reports.
pub fn encode_reply<E>(
    flags: u8,
    seq: u8,
    data: &[u8],
    mut emit: impl FnMut(&Report) -> Result<(), E>,
) -> Result<usize, Result<PacketError, E>> {
    if HEADER_LEN + data.len() > BUFFER_LEN {
        return Err(Ok(PacketError::TooLong));
    }
    let mut msg = [0u8; BUFFER_LEN];
    msg[0] = flags;
    msg[1] = seq;
    msg[2..4].copy_from_slice(&(data.len() as u16).to_le_bytes());
    msg[4..4 + data.len()].copy_from_slice(data);
    let n = (HEADER_LEN + data.len()).div_ceil(REPORT_LEN);
    for chunk in msg.chunks_exact(REPORT_LEN).take(n) {
        let mut r = [0u8; REPORT_LEN];
        r.copy_from_slice(chunk);
        emit(&r).map_err(Err)?;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(flags: u8, seq: u8, cmd: u16, data: &[u8]) -> Report {
        let mut out = [0u8; REPORT_LEN];
        let n = encode::<()>(flags, seq, cmd, data, |r| {
            out = *r;
            Ok(())
        })
        .unwrap();
        assert_eq!(n, 1);
        out
    }

    /// TI guide Table 1-5: read curtain colour `C0 11 02 00 00 11`.
    #[test]
    fn golden_read_curtain_colour() {
        let r = one(FLAG_READ | FLAG_REPLY, 0x11, 0x1100, &[]);
        assert_eq!(&r[..6], &[0xC0, 0x11, 0x02, 0x00, 0x00, 0x11]);
        assert!(r[6..].iter().all(|&b| b == 0));
    }

    /// TI guide Table 1-7: write curtain colour 511 `00 12 08 00 00 11 FF 01 FF 01 FF 01`.
    #[test]
    fn golden_write_curtain_colour() {
        let r = one(0x00, 0x12, 0x1100, &[0xFF, 0x01, 0xFF, 0x01, 0xFF, 0x01]);
        assert_eq!(&r[..12], &[0x00, 0x12, 0x08, 0x00, 0x00, 0x11, 0xFF, 0x01, 0xFF, 0x01, 0xFF, 0x01]);
    }

    /// TI guide Table 1-6: reply `C0 11 06 00 FF 01 FF 01 FF 01`.
    #[test]
    fn golden_reply_curtain_colour() {
        let mut r = [0u8; REPORT_LEN];
        r[..10].copy_from_slice(&[0xC0, 0x11, 0x06, 0x00, 0xFF, 0x01, 0xFF, 0x01, 0xFF, 0x01]);
        let h = ReplyHeader::parse(&r);
        assert_eq!(h, ReplyHeader { flags: 0xC0, seq: 0x11, len: 6 });
        assert!(!h.is_error());
        assert_eq!(h.report_count(), 1);
    }

    /// A full 504-byte image chunk is a 512-byte message = 8 reports, the
    /// continuation reports carry no header.
    #[test]
    fn full_chunk_is_eight_headerless_reports() {
        let mut data = [0u8; 506];
        data[..2].copy_from_slice(&504u16.to_le_bytes());
        for (i, b) in data[2..].iter_mut().enumerate() {
            *b = (i % 251) as u8 + 1;
        }
        let mut reports = std::vec::Vec::new();
        let n = encode::<()>(0x00, 7, 0x1A2B, &data, |r| {
            reports.push(*r);
            Ok(())
        })
        .unwrap();
        assert_eq!(n, 8);
        assert_eq!(&reports[0][..8], &[0x00, 0x07, 0xFC, 0x01, 0x2B, 0x1A, 0xF8, 0x01]);
        assert_eq!(reports[1][0], data[58]);
        let mut re = Reassembler::new();
        for (i, r) in reports.iter().enumerate() {
            let got = re.push(r).unwrap();
            if i < 7 {
                assert!(got.is_none());
            } else {
                let m = got.unwrap();
                assert_eq!((m.flags, m.seq, m.command), (0, 7, 0x1A2B));
                assert_eq!(m.data, &data[..]);
            }
        }
        assert!(encode::<()>(0, 0, 0x1A2B, &[0; 507], |_| Ok(())).is_err());
    }

    #[test]
    fn reassembler_rejects_bad_lengths_and_skips_padding() {
        let mut re = Reassembler::new();
        assert_eq!(re.push(&[0; 64]), Ok(None));
        let mut r = [0u8; 64];
        r[2] = 1;
        r[0] = 0x40;
        assert_eq!(re.push(&r), Err(PacketError::TooShort));
        r[2..4].copy_from_slice(&509u16.to_le_bytes());
        assert_eq!(re.push(&r), Err(PacketError::TooLong));
        assert!(!re.in_progress());
    }

    proptest::proptest! {
        /// Any message that fits the buffer reassembles to itself.
        #[test]
        fn prop_encode_reassemble(flags in 0u8..=255, seq in 0u8..=255, command in 1u16.., data in proptest::collection::vec(0u8..=255, 0..=MAX_WRITE_DATA)) {
            let mut re = Reassembler::new();
            let mut got = None;
            let n = encode::<()>(flags, seq, command, &data, |r| {
                if let Some(m) = re.push(r).unwrap() {
                    got = Some((m.flags, m.seq, m.command, m.data.to_vec()));
                }
                Ok(())
            }).unwrap();
            proptest::prop_assert_eq!(n, report_count(data.len()));
            proptest::prop_assert_eq!(got, Some((flags, seq, command, data)));
        }
    }

    #[test]
    fn reply_round_trip_multi_report() {
        let data: std::vec::Vec<u8> = (0..128u8).collect();
        let mut reports = std::vec::Vec::new();
        encode_reply::<()>(0xC0, 3, &data, |r| {
            reports.push(*r);
            Ok(())
        })
        .unwrap();
        let h = ReplyHeader::parse(&reports[0]);
        assert_eq!(h.report_count(), reports.len());
        let mut flat: std::vec::Vec<u8> = reports.concat();
        flat.drain(..4);
        flat.truncate(128);
        assert_eq!(flat, data);
    }
}
