//! The DLPC900 over USB through rusb (feature `usb`): raw interrupt transfers of 64-byte reports
//! on interface 0, with no report ID (that byte exists only through hidapi).
//!
//! Never touches rusb's global context: on machines without a USB subsystem it panics. An
//! explicit [`rusb::Context`] is created instead and its failure means "no device".
//! Endpoints are read from the descriptors, not assumed (community drivers use 0x01 / 0x81).
//! NOT TRIED ON REAL HARDWARE.

use super::Transport;
use crate::dlpc900::packet::{REPORT_LEN, Report};
use crate::error::{Error, ErrorKind};
use core::time::Duration;
use rusb::UsbContext;
use std::vec::Vec;

/// TI's vendor ID.
pub const VID: u16 = 0x0451;
/// DLPC900 product ID.
pub const PID: u16 = 0xC900;
/// The HID interface TI's code opens.
pub const INTERFACE: u8 = 0;

/// A USB failure, with the rusb error when there is one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UsbError {
    /// The kind.
    pub kind: ErrorKind,
    /// What was being done.
    pub what: &'static str,
    /// The rusb error underneath.
    pub source: Option<rusb::Error>,
}

impl Error for UsbError {
    fn kind(&self) -> ErrorKind {
        self.kind
    }
}

impl core::fmt::Display for UsbError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.source {
            Some(e) => write!(f, "{}: {e} ({})", self.what, self.kind),
            None => write!(f, "{} ({})", self.what, self.kind),
        }
    }
}

impl std::error::Error for UsbError {}

/// The [`ErrorKind`] of every rusb error.
pub fn kind_of(e: rusb::Error) -> ErrorKind {
    use rusb::Error as E;
    match e {
        E::Timeout => ErrorKind::Timeout,
        E::NoDevice | E::NotFound => ErrorKind::Disconnected,
        E::Io | E::Pipe | E::Overflow | E::Interrupted => ErrorKind::Protocol,
        E::InvalidParam => ErrorKind::InvalidArgument,
        E::Access | E::Busy => ErrorKind::InvalidState,
        E::NoMem => ErrorKind::BufferTooSmall,
        E::NotSupported => ErrorKind::Unsupported,
        E::BadDescriptor | E::Other => ErrorKind::Other,
    }
}

fn err(what: &'static str) -> impl Fn(rusb::Error) -> UsbError {
    move |e| UsbError { kind: kind_of(e), what, source: Some(e) }
}

/// An explicit context; its failure (as on machines without USB) is "no USB subsystem".
pub fn context() -> Result<rusb::Context, UsbError> {
    rusb::Context::new().map_err(|e| UsbError {
        kind: ErrorKind::Disconnected,
        what: "no USB subsystem",
        source: Some(e),
    })
}

/// A DLPC900 seen on the bus.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Bus number.
    pub bus: u8,
    /// Address on the bus.
    pub address: u8,
    /// The USB serial-number string descriptor (ASCII), or why it could not be read (no
    /// descriptor index, no permission to open the device, ...).
    pub serial: Result<std::string::String, UsbError>,
}

/// Every DLPC900 (VID 0x0451, PID 0xC900) on the bus. No USB subsystem is an error of kind
/// `Disconnected`; no device is an empty list.
pub fn list() -> Result<Vec<DeviceInfo>, UsbError> {
    let ctx = context()?;
    list_in(&ctx)
}

fn list_in(ctx: &rusb::Context) -> Result<Vec<DeviceInfo>, UsbError> {
    let devices = ctx.devices().map_err(err("listing USB devices"))?;
    let mut out = Vec::new();
    for d in devices.iter() {
        if let Ok(desc) = d.device_descriptor()
            && desc.vendor_id() == VID
            && desc.product_id() == PID
        {
            out.push(DeviceInfo { bus: d.bus_number(), address: d.address(), serial: serial_of(&d, &desc) });
        }
    }
    Ok(out)
}

fn serial_of(d: &rusb::Device<rusb::Context>, desc: &rusb::DeviceDescriptor) -> Result<std::string::String, UsbError> {
    if desc.serial_number_string_index().is_none() {
        return Err(UsbError { kind: ErrorKind::Unsupported, what: "no serial-number descriptor", source: None });
    }
    let h = d.open().map_err(err("opening the DLPC900 to read its serial number"))?;
    h.read_serial_number_string_ascii(desc).map_err(err("reading the serial number"))
}

struct Open {
    handle: rusb::DeviceHandle<rusb::Context>,
    ep_in: u8,
    ep_out: u8,
}

/// The transport. It opens the first DLPC900 lazily and again after an unplug (any
/// `Disconnected` error drops the handle; the next call looks for the device again).
pub struct UsbTransport {
    ctx: rusb::Context,
    open: Option<Open>,
    at: Option<(u8, u8)>,
}

impl UsbTransport {
    /// A transport on a new explicit context. Fails with `Disconnected` without USB.
    pub fn new() -> Result<Self, UsbError> {
        Ok(Self { ctx: context()?, open: None, at: None })
    }

    /// A transport to the DLPC900 at `bus` / `address` only (as [`list`] reports them).
    pub fn at(bus: u8, address: u8) -> Result<Self, UsbError> {
        Ok(Self { ctx: context()?, open: None, at: Some((bus, address)) })
    }

    /// Open now (it also happens on the first report).
    pub fn connect(&mut self) -> Result<(), UsbError> {
        if self.open.is_none() {
            self.open = Some(open_first(&self.ctx, self.at)?);
        }
        Ok(())
    }

    /// Drop the handle and open again.
    pub fn reconnect(&mut self) -> Result<(), UsbError> {
        self.open = None;
        self.connect()
    }

    fn with<R>(&mut self, f: impl FnOnce(&mut Open) -> Result<R, UsbError>) -> Result<R, UsbError> {
        self.connect()?;
        let open =
            self.open.as_mut().ok_or(UsbError { kind: ErrorKind::Disconnected, what: "not open", source: None })?;
        let r = f(open);
        if let Err(e) = &r
            && e.kind == ErrorKind::Disconnected
        {
            self.open = None;
        }
        r
    }
}

fn open_first(ctx: &rusb::Context, at: Option<(u8, u8)>) -> Result<Open, UsbError> {
    let devices = ctx.devices().map_err(err("listing USB devices"))?;
    for d in devices.iter() {
        if at.is_some_and(|a| a != (d.bus_number(), d.address())) {
            continue;
        }
        let Ok(desc) = d.device_descriptor() else { continue };
        if desc.vendor_id() != VID || desc.product_id() != PID {
            continue;
        }
        let config = d.active_config_descriptor().map_err(err("reading the configuration descriptor"))?;
        let (mut ep_in, mut ep_out) = (None, None);
        for iface in config.interfaces() {
            for alt in iface.descriptors() {
                if alt.interface_number() != INTERFACE {
                    continue;
                }
                for ep in alt.endpoint_descriptors() {
                    if ep.transfer_type() != rusb::TransferType::Interrupt {
                        continue;
                    }
                    match ep.direction() {
                        rusb::Direction::In => ep_in = ep_in.or(Some(ep.address())),
                        rusb::Direction::Out => ep_out = ep_out.or(Some(ep.address())),
                    }
                }
            }
        }
        let (Some(ep_in), Some(ep_out)) = (ep_in, ep_out) else {
            return Err(UsbError {
                kind: ErrorKind::Unsupported,
                what: "interface 0 has no interrupt IN and OUT endpoints",
                source: None,
            });
        };
        let handle = d.open().map_err(err("opening the DLPC900"))?;
        match handle.set_auto_detach_kernel_driver(true) {
            Ok(()) | Err(rusb::Error::NotSupported) => {}
            Err(e) => return Err(err("detaching the kernel HID driver")(e)),
        }
        handle.claim_interface(INTERFACE).map_err(err("claiming interface 0"))?;
        return Ok(Open { handle, ep_in, ep_out });
    }
    Err(UsbError { kind: ErrorKind::Disconnected, what: "no DLPC900 (0451:c900) found", source: None })
}

/// rusb blocks forever below 1 ms.
fn at_least_1ms(t: Duration) -> Duration {
    t.max(Duration::from_millis(1))
}

impl Transport for UsbTransport {
    type Error = UsbError;

    fn write_report(&mut self, report: &Report, timeout: Duration) -> Result<(), UsbError> {
        self.with(|o| {
            let n =
                o.handle.write_interrupt(o.ep_out, report, at_least_1ms(timeout)).map_err(err("writing a report"))?;
            if n == REPORT_LEN {
                Ok(())
            } else {
                Err(UsbError { kind: ErrorKind::Protocol, what: "short write", source: None })
            }
        })
    }

    fn read_report(&mut self, timeout: Duration) -> Result<Report, UsbError> {
        self.with(|o| {
            let mut r = [0u8; REPORT_LEN];
            let n = o.handle.read_interrupt(o.ep_in, &mut r, at_least_1ms(timeout)).map_err(err("reading a report"))?;
            if n == REPORT_LEN {
                Ok(r)
            } else {
                Err(UsbError { kind: ErrorKind::Protocol, what: "short report", source: None })
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On this project's machines there is no USB subsystem: listing must fail cleanly (or, on a
    /// workstation, list whatever is there) and never panic.
    #[test]
    fn listing_without_usb_is_a_clean_error() {
        match list() {
            Err(e) => {
                assert_eq!(e.kind(), ErrorKind::Disconnected);
                assert!(std::format!("{e}").contains("no USB subsystem"));
            }
            Ok(devices) => assert!(devices.len() < 128),
        }
        match UsbTransport::new() {
            Err(e) => assert_eq!(e.kind(), ErrorKind::Disconnected),
            Ok(mut t) => {
                if list().map(|l| l.is_empty()).unwrap_or(true) {
                    assert_eq!(t.connect().unwrap_err().kind(), ErrorKind::Disconnected);
                }
            }
        }
    }

    #[test]
    fn every_rusb_error_has_a_kind() {
        use rusb::Error as E;
        let all = [
            E::Io,
            E::InvalidParam,
            E::Access,
            E::NoDevice,
            E::NotFound,
            E::Busy,
            E::Timeout,
            E::Overflow,
            E::Pipe,
            E::Interrupted,
            E::NoMem,
            E::NotSupported,
            E::BadDescriptor,
            E::Other,
        ];
        assert_eq!(kind_of(E::Timeout), ErrorKind::Timeout);
        assert_eq!(kind_of(E::NoDevice), ErrorKind::Disconnected);
        for e in all {
            let _ = kind_of(e);
        }
    }

    /// Real hardware, opt-in only: `DLPC900_HW=1 cargo test -p rph-hal --features usb -- --ignored`.
    /// Reads the error code, main status, version and firmware type. Never run by us: no hardware was available.
    #[test]
    #[ignore = "needs a DLPC900 on USB and DLPC900_HW=1"]
    fn hardware_smoke() {
        if std::env::var("DLPC900_HW").as_deref() != Ok("1") {
            return;
        }
        use crate::dlpc900::driver::{Dlpc900, Options};
        use crate::dlpc900::plm::PlmConfig;
        let cfg = PlmConfig::P67;
        let t = UsbTransport::new().unwrap();
        let mut d = Dlpc900::new(t, std::vec![0u32; 2 * cfg.mirror_width() as usize], cfg, Options::default()).unwrap();
        std::println!("error code {}", d.error_code().unwrap());
        std::println!("main status {:#04x}", d.main_status().unwrap());
        std::println!("versions {:?}", d.version().unwrap());
        std::println!("firmware type {:?}", d.firmware_type().unwrap());
    }
}
