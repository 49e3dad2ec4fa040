//! The seam between the DLPC900 driver and USB: write one 64-byte report, read one, each with a
//! timeout. The driver only ever sees this trait, so the same code runs against real hardware
//! ([`usb`], feature `usb`), the emulator ([`emulator`], feature `std`) and recorders.

use crate::dlpc900::packet::Report;
use core::time::Duration;

#[cfg(feature = "std")]
pub mod emulator;
#[cfg(feature = "std")]
pub mod record;
#[cfg(feature = "usb")]
pub mod usb;

/// A HID-style report pipe.
pub trait Transport {
    /// The implementation's error (see [`crate::Error::kind`]).
    type Error: crate::Error;
    /// Send one report.
    fn write_report(&mut self, report: &Report, timeout: Duration) -> Result<(), Self::Error>;
    /// Receive one report.
    fn read_report(&mut self, timeout: Duration) -> Result<Report, Self::Error>;
}

impl<T: Transport + ?Sized> Transport for &mut T {
    type Error = T::Error;
    fn write_report(&mut self, report: &Report, timeout: Duration) -> Result<(), Self::Error> {
        (**self).write_report(report, timeout)
    }
    fn read_report(&mut self, timeout: Duration) -> Result<Report, Self::Error> {
        (**self).read_report(timeout)
    }
}
