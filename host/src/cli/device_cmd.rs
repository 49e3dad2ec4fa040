//! `rph device list`: the DLPC900 controllers on USB.

use anyhow::{Result, bail};
use rph_hal::dlpc900::Dlpc900;
use rph_hal::dlpc900::driver::Options;
use rph_hal::dlpc900::info::{FirmwareType, Versions};
use rph_hal::dlpc900::plm::PlmConfig;
use rph_hal::transport::usb::{DeviceInfo, UsbTransport};
use rph_hal::{Error, ErrorKind};

/// Arguments of `rph device`.
#[derive(clap::Args, Debug)]
pub struct DeviceArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: DeviceAction,
}

/// `rph device` subcommands.
#[derive(clap::Subcommand, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceAction {
    /// List TI DLPC900 controllers (USB 0451:c900). Without a USB subsystem (as in CI) it says so and
    /// succeeds: no device is not an error.
    List,
}

/// Runs `rph device`.
pub fn run(args: &DeviceArgs) -> Result<()> {
    match args.action {
        DeviceAction::List => {
            print_out!("{}", list_text()?)?;
            Ok(())
        }
    }
}

/// What `rph device list` prints.
pub fn list_text() -> Result<String> {
    match rph_hal::transport::usb::list() {
        Ok(devices) if devices.is_empty() => Ok("no DLPC900 found (USB 0451:c900)\n".to_string()),
        Ok(devices) => Ok(devices.iter().map(|d| device_line(d, identify(d.bus, d.address))).collect()),
        Err(e) if e.kind() == ErrorKind::Disconnected => Ok(format!("no device: {e}\n")),
        Err(e) => bail!("listing USB devices: {e}"),
    }
}

/// What the controller says about itself: 0x0206 then 0x0205 (each may fail on its own).
pub struct Identity {
    /// Firmware type and tag, or why not.
    pub firmware: Result<FirmwareType, String>,
    /// Versions, or why not.
    pub version: Result<Versions, String>,
}

fn identify(bus: u8, address: u8) -> Identity {
    let t = match UsbTransport::at(bus, address) {
        Ok(t) => t,
        Err(e) => return Identity { firmware: Err(e.to_string()), version: Err(e.to_string()) },
    };
    let cfg = PlmConfig::P67;
    let scratch = vec![0u32; Dlpc900::<UsbTransport, Vec<u32>>::scratch_len(&cfg)];
    let mut d = match Dlpc900::new(t, scratch, cfg, Options::default()) {
        Ok(d) => d,
        Err(e) => return Identity { firmware: Err(e.to_string()), version: Err(e.to_string()) },
    };
    let firmware = d.firmware_type().map_err(|e| e.to_string());
    let version = d.version().map_err(|e| e.to_string());
    Identity { firmware, version }
}

/// One line of `rph device list`.
pub fn device_line(d: &DeviceInfo, id: Identity) -> String {
    let serial = match &d.serial {
        Ok(s) => s.clone(),
        Err(e) => format!("unknown ({e})"),
    };
    let firmware = match id.firmware {
        Ok(f) => match f.tag_text() {
            Some(tag) => format!("{} tag \"{tag}\"", f.dmd.name()),
            None => format!("{} tag (not text) {:02x?}", f.dmd.name(), f.tag),
        },
        Err(e) => format!("unknown ({e})"),
    };
    let version = match id.version {
        Ok(v) => {
            format!("app {} api {} sw-config {} seq-config {}", v.app, v.api, v.software_config, v.sequence_config)
        }
        Err(e) => format!("unknown ({e})"),
    };
    format!(
        "DLPC900 on bus {:03} address {:03}: serial {serial}; firmware type {firmware}; version {version}\n",
        d.bus, d.address
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn listing_here_does_not_panic() {
        let text = super::list_text().unwrap();
        assert!(text.contains("DLPC900") || text.contains("no device"), "{text}");
        if rph_hal::transport::usb::list().is_err() {
            assert!(text.starts_with("no device: no USB subsystem"), "{text}");
        }
    }

    /// The line's format, from the emulator's fake identity (no USB here).
    #[test]
    fn device_line_shows_serial_firmware_and_version() {
        use rph_hal::dlpc900::info::InfoError;
        use rph_hal::transport::emulator::{FAKE_FIRMWARE_TYPE, FAKE_VERSIONS};
        let d = super::DeviceInfo { bus: 1, address: 4, serial: Ok("ABC123".into()) };
        let id = super::Identity { firmware: Ok(FAKE_FIRMWARE_TYPE), version: Ok(FAKE_VERSIONS) };
        assert_eq!(
            super::device_line(&d, id),
            "DLPC900 on bus 001 address 004: serial ABC123; firmware type DLP670S tag \"rph-emulator\"; \
             version app 0.0.1 api 0.0.0 sw-config 0.0.0 seq-config 0.0.0\n"
        );
        let id =
            super::Identity { firmware: Err(InfoError::UnknownType(9).to_string()), version: Err("timeout".into()) };
        let line = super::device_line(&d, id);
        assert!(line.contains("firmware type unknown (unknown firmware type code 9)"), "{line}");
        assert!(line.contains("version unknown (timeout)"), "{line}");
    }
}
